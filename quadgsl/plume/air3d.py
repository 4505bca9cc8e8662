"""Height-aware air: the 2-D flow solver run in layers, a floor boundary layer and a vertical wind.

The room's air is a stack of horizontal **layers** (:func:`plan_layers`). The obstacle tops, sorted
and merged within :attr:`AirParams.merge` m, split the height into bands: band 0 from the floor to
the lowest top sees every obstacle; band ``k`` above the ``k``-th group of tops sees only the
obstacles taller than that group; the band above every top is unobstructed. Each band's flow is one
2-D solve (:func:`quadgsl.plume.wind.solve_wind`, the same inlet signals in every band) with the
obstacles present at its height, represented at the band's middle height; the floor band runs at
the field's solver cell, the bands above at :attr:`AirParams.layer_cell`. Between the bands'
representative heights the horizontal wind is linear in z (clamped below the lowest and above the
highest).

The horizontal wind is multiplied by the floor boundary layer (:func:`boundary_factor`): a log law
``ln(1 + z/z0) / ln(1 + δ/z0)`` below the depth ``δ`` (1 above), normalised so that its mean over
the room's height is 1 (the solver's inlet flux is kept). With ``z0 = 1 mm`` and ``δ = 2 m`` the
speed at 1.0 m is 1.50 × the speed at 0.1 m (and 1.06 × at 1.5 m).

The layers are independent 2-D solutions, so their horizontal divergence is zero and continuity
gives no vertical wind. The vertical wind is instead the kinematic condition of flow over the
obstacles' smoothed envelope ``h_s`` (the obstacle height map smoothed with a Gaussian of
:attr:`AirParams.uplift_smooth` m): streamlines are lifted by ``η = h_s·φ(z)``, so
``w = φ(z)·(u·∂h_s/∂x + v·∂h_s/∂y)`` with ``φ(z) = min(z/h_s, 1)·exp(−max(z − h_s, 0)/ℓ)``
(``ℓ`` = :attr:`AirParams.uplift_decay`): upwash on the windward side of a block, downwash in its
lee, zero over open floor (``∇h_s = 0``), at the floor and far above the tops. Inside an obstacle
(below its top) the wind is 0.

World frame: x east, y north, z up from the floor; m, s, m/s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from quadgsl import QuadgslError
from quadgsl.plume.interp import FloatArray, bilinear_weights, clamp_index, level_weights
from quadgsl.plume.solver import DEFAULT_WIND_PARAMS, WindParams
from quadgsl.plume.wind import scenario_obstacle_mask, solve_wind
from quadgsl.plume.windseries import WindSeries
from quadgsl.scenario import Scenario
from quadgsl.terrain.mesh import mesh_height_map
from quadgsl.terrain.occupancy import rasterize_boxes


@dataclass(frozen=True)
class AirParams:
    """Parameters of the layered air (module docstring); SI units."""

    #: Floor roughness length z0 (m), in (0, 0.1]: 1 mm, a smooth indoor floor with small clutter.
    roughness: float = 1e-3
    #: Boundary-layer depth δ (m), in (0, 10]: above it the profile is flat.
    bl_depth: float = 2.0
    #: Obstacle tops within this (m), in [0, 5], share one layer boundary.
    merge: float = 0.25
    #: Most layer solves per field (the unobstructed layer included), in [1, 8].
    max_layers: int = 4
    #: Solver cell (m) of the layers above the floor band, in (0, 1]; never finer than the field's.
    layer_cell: float = 0.25
    #: Smoothing (Gaussian σ, m) of the obstacle height map for the vertical wind, in (0, 5].
    uplift_smooth: float = 0.3
    #: Decay height ℓ (m) of the uplift above the smoothed envelope, in (0, 10].
    uplift_decay: float = 0.5

    def __post_init__(self) -> None:
        """Reject parameters outside their documented range (the message names the field)."""
        ranges = {
            "roughness": (0.0, 0.1),
            "bl_depth": (0.0, 10.0),
            "layer_cell": (0.0, 1.0),
            "uplift_smooth": (0.0, 5.0),
            "uplift_decay": (0.0, 10.0),
        }
        for name, (lo, hi) in ranges.items():
            v = getattr(self, name)
            if not lo < v <= hi:
                raise QuadgslError(f"air params: {name} = {v} is not in ({lo:g}, {hi:g}]")
        if not 0.0 <= self.merge <= 5.0:
            raise QuadgslError(f"air params: merge = {self.merge} is not in [0, 5]")
        if not 1 <= self.max_layers <= 8:
            raise QuadgslError(f"air params: max_layers = {self.max_layers} is not in [1, 8]")


DEFAULT_AIR = AirParams()


@dataclass(frozen=True)
class Layer:
    """One band ``[z_lo, z_hi)`` m of the room: its flow is solved with the obstacles taller than
    ``cut`` m; ``z`` is its representative height (m) for the interpolation in z."""

    z_lo: float
    z_hi: float
    z: float
    cut: float


def _group_tops(tops: Sequence[float], merge: float, groups_max: int) -> list[float]:
    """The upper end of each group of sorted ``tops`` (merged within ``merge`` m, then the closest
    neighbours merged until at most ``groups_max`` groups remain)."""
    if groups_max <= 0:
        return []
    groups: list[list[float]] = []
    for t in sorted(tops):
        if groups and t - groups[-1][0] <= merge:
            groups[-1].append(t)
        else:
            groups.append([t])
    while len(groups) > groups_max:
        gaps = [groups[i + 1][0] - groups[i][-1] for i in range(len(groups) - 1)]
        i = int(np.argmin(gaps))
        groups[i : i + 2] = [groups[i] + groups[i + 1]]
    return [g[-1] for g in groups]


def plan_layers(hmap: FloatArray, ceiling: float, params: AirParams = DEFAULT_AIR) -> list[Layer]:
    """The bands of a room with the obstacle height map ``hmap (ny, nx)`` m (0 = free floor) under
    a ``ceiling`` m (module docstring). No obstacle: one unobstructed band."""
    tops = np.unique(np.round(hmap[(hmap > 0) & (hmap < ceiling)], 3)).tolist()
    uppers = _group_tops(tops, params.merge, params.max_layers - 1)
    bounds = [0.0, *uppers, ceiling]
    cuts = [0.0, *uppers]
    layers = []
    for k in range(len(bounds) - 1):
        lo, hi = bounds[k], bounds[k + 1]
        layers.append(Layer(lo, hi, 0.5 * (lo + hi), float(cuts[k])))
    return layers


def boundary_factor(
    z: npt.ArrayLike, ceiling: float, params: AirParams = DEFAULT_AIR
) -> FloatArray:
    """The floor boundary layer's speed factor at heights ``z`` m (module docstring), normalised
    to a mean of 1 over ``[0, ceiling]``."""
    z0, depth = params.roughness, params.bl_depth

    def g(zz: FloatArray) -> FloatArray:
        out: FloatArray = np.minimum(
            np.log1p(np.maximum(zz, 0.0) / z0) / math.log1p(depth / z0), 1.0
        )
        return out

    zs = np.linspace(0.0, ceiling, 2001)
    gz = g(zs)
    mean = float(np.sum(0.5 * (gz[1:] + gz[:-1])) * (zs[1] - zs[0]) / ceiling)
    return g(np.asarray(z, dtype=np.float64)) / mean


def layer_masks(
    scenario: Scenario, layers: Sequence[Layer], cells: Sequence[float]
) -> list[npt.NDArray[np.bool_]]:
    """The solid cells ``(ny, nx)`` of each layer on its solver grid of ``cells[k]`` m: the boxes
    taller than the layer's cut, rasterised, and the mesh cells whose top exceeds it. The floor
    layer (cut 0) is :func:`quadgsl.plume.wind.scenario_obstacle_mask`."""
    out = []
    boxes = scenario.boxes_array().reshape(-1, 5)
    tops = np.array([b.sz for b in scenario.obstacles], dtype=np.float64)
    for layer, cell in zip(layers, cells):
        if layer.cut <= 0:
            out.append(scenario_obstacle_mask(scenario, cell))
            continue
        mask = rasterize_boxes(scenario.size, boxes[tops > layer.cut], cell)
        if scenario.meshes:
            mask |= mesh_height_map(scenario, cell) > layer.cut
        out.append(mask)
    return out


class LayeredWind:
    """The 3-D wind of a room: one :class:`WindSeries` per :class:`Layer`, the boundary layer and
    the kinematic vertical wind (module docstring).

    ``hmap (ny, nx)`` m is the obstacle height map at ``hres`` m; ``ceiling`` m the room height.
    ``times``, ``u``, ``v`` and ``cell`` are the floor layer's (the WindLike protocol);
    :meth:`sample_xyz` is the 3-D sampler."""

    def __init__(
        self,
        layers: Sequence[Layer],
        series: Sequence[WindSeries],
        hmap: FloatArray,
        hres: float,
        ceiling: float,
        params: AirParams = DEFAULT_AIR,
    ) -> None:
        if len(layers) != len(series) or not layers:
            raise QuadgslError(f"layered wind: {len(layers)} layers for {len(series)} series")
        self.layers = tuple(layers)
        self.series = tuple(series)
        self.params = params
        self.ceiling = float(ceiling)
        self.hmap, self.hres = hmap, float(hres)
        self.zk = np.array([la.z for la in layers], dtype=np.float64)
        sig = params.uplift_smooth / hres
        self.hs = ndimage.gaussian_filter(hmap.astype(np.float64), sig, mode="nearest")
        gy, gx = np.gradient(self.hs, hres)
        self.gx, self.gy = gx, gy

    # -- the WindLike protocol (the floor layer)
    @property
    def times(self) -> FloatArray:
        return self.series[0].times

    @property
    def u(self) -> npt.NDArray[np.float32]:
        return self.series[0].u

    @property
    def v(self) -> npt.NDArray[np.float32]:
        return self.series[0].v

    @property
    def cell(self) -> float:
        return self.series[0].cell

    def sample_xy(
        self, x: npt.ArrayLike, y: npt.ArrayLike, t: float
    ) -> tuple[FloatArray, FloatArray]:
        """Horizontal wind ``(u, v)`` at the floor layer's representative height."""
        xa = np.asarray(x, dtype=np.float64)
        u, v, _ = self.sample_xyz(xa, np.asarray(y, float), np.full(xa.shape, self.zk[0]), t)
        return u, v

    # -- 3-D
    def _map_at(self, grid: FloatArray, x: FloatArray, y: FloatArray) -> FloatArray:
        """Bilinear sample of a height-map-sized grid (cell ``hres``) at ``x, y``."""
        ny, nx = grid.shape
        return bilinear_weights(x, y, self.hres, nx, ny).gather(grid.ravel())

    def horizontal(self, x: FloatArray, y: FloatArray, z: FloatArray, t: float) -> tuple[
        FloatArray, FloatArray]:  # fmt: skip
        """The layers' horizontal wind interpolated in z (no boundary layer), ``(u, v)``."""
        if len(self.series) == 1:
            return self.series[0].sample_xy(x, y, t)
        i0, i1, wz = level_weights(self.zk, z)
        u = np.zeros(len(x))
        v = np.zeros(len(x))
        for k, ws in enumerate(self.series):
            wk = np.where(i0 == k, 1.0 - wz, 0.0) + np.where(i1 == k, wz, 0.0)
            sel = wk > 0
            if sel.any():
                uk, vk = ws.sample_xy(x[sel], y[sel], t)
                u[sel] += wk[sel] * uk
                v[sel] += wk[sel] * vk
        return u, v

    def sample_xyz(
        self, x: npt.ArrayLike, y: npt.ArrayLike, z: npt.ArrayLike, t: float
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Wind ``(u, v, w)``, each ``(N,)`` m/s, at world ``x, y, z (N,)`` m and time ``t`` s."""
        xa = np.asarray(x, dtype=np.float64).reshape(-1)
        ya = np.asarray(y, dtype=np.float64).reshape(-1)
        za = np.asarray(z, dtype=np.float64).reshape(-1)
        u, v = self.horizontal(xa, ya, za, t)
        f, ax, ay, inside = self._factors(xa, ya, za)
        keep = (1.0 - inside) * f
        u, v = u * keep, v * keep
        return u, v, u * ax + v * ay

    def sample(self, points: npt.ArrayLike, t: float) -> FloatArray:
        """Wind ``(N, 3)`` m/s at world ``points (N, 3)`` m."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return np.stack(self.sample_xyz(p[:, 0], p[:, 1], p[:, 2], t), axis=1)

    def _factors(self, x: FloatArray, y: FloatArray, z: FloatArray) -> tuple[FloatArray, ...]:
        """Time-independent parts at points: boundary factor, uplift weights on u and v, and the
        inside-an-obstacle flag (as 0/1)."""
        f = boundary_factor(z, self.ceiling, self.params)
        hs = np.maximum(self._map_at(self.hs, x, y), 0.0)
        phi = np.minimum(z / np.maximum(hs, 1e-3), 1.0) * np.exp(
            -np.maximum(z - hs, 0.0) / self.params.uplift_decay
        )
        ny, nx = self.hmap.shape
        inside = z < self.hmap[clamp_index(y / self.hres, ny), clamp_index(x / self.hres, nx)]
        gx = phi * self._map_at(self.gx, x, y)
        gy = phi * self._map_at(self.gy, x, y)
        return f, gx, gy, inside.astype(np.float64)

    def stored(
        self, cell: float, dt: float, levels: Sequence[float]
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(times (Tw,), u, v, w (Tw, nz, my, mx))``: the wind every ``dt`` s at the centres of
        ``cell``-m cells and at ``levels`` m (each layer resampled with
        :meth:`WindSeries.resample`, then combined as :meth:`sample_xyz` does)."""
        coarse = [ws.resample(cell=cell, dt=dt) for ws in self.series]
        times = coarse[0].times
        nt, my, mx = coarse[0].u.shape
        zl = np.asarray(levels, dtype=np.float64)
        gxx, gyy = np.meshgrid((np.arange(mx) + 0.5) * cell, (np.arange(my) + 0.5) * cell)
        xs, ys = gxx.ravel(), gyy.ravel()
        out = np.zeros((3, nt, len(zl), my, mx))
        i0, i1, wz = level_weights(self.zk, zl)
        for j, z in enumerate(zl):
            f, ax, ay, inside = self._factors(xs, ys, np.full(len(xs), z))
            keep = ((1.0 - inside) * f).reshape(my, mx)
            for k, wk in ((int(i0[j]), 1.0 - wz[j]), (int(i1[j]), wz[j])):
                if wk > 0:
                    out[0, :, j] += wk * coarse[k].u
                    out[1, :, j] += wk * coarse[k].v
            out[0, :, j] *= keep
            out[1, :, j] *= keep
            out[2, :, j] = out[0, :, j] * ax.reshape(my, mx) + out[1, :, j] * ay.reshape(my, mx)
        return times, out[0], out[1], out[2]

    def describe(self) -> dict[str, object]:
        """The layers and parameters, for a field's metadata."""
        p = self.params
        return {
            "layers": [
                {"z_lo": la.z_lo, "z_hi": la.z_hi, "z": la.z, "cut": la.cut, "cell": ws.cell}
                for la, ws in zip(self.layers, self.series)
            ],
            "roughness": p.roughness,
            "bl_depth": p.bl_depth,
            "uplift_smooth": p.uplift_smooth,
            "uplift_decay": p.uplift_decay,
        }


def solve_layered(
    scenario: Scenario,
    hmap: FloatArray,
    hres: float,
    resolution: float = 0.1,
    output_dt: float = 0.5,
    seed: int | None = None,
    progress: bool = True,
    params: AirParams = DEFAULT_AIR,
    wind_params: WindParams = DEFAULT_WIND_PARAMS,
) -> LayeredWind:
    """Solve every layer of ``scenario`` (obstacle height map ``hmap`` at ``hres`` m): the floor
    band at ``resolution`` m, the others at ``max(resolution, params.layer_cell)``."""
    layers = plan_layers(hmap, scenario.height, params)
    cells = [resolution] + [max(resolution, params.layer_cell)] * (len(layers) - 1)
    masks = layer_masks(scenario, layers, cells)
    series = [
        solve_wind(
            mask,
            cell,
            scenario.inlet,
            scenario.outlet,
            speed=float(scenario.wind.speed),
            fluctuation=float(scenario.wind.fluctuation),
            duration_s=float(scenario.duration_s),
            output_dt=output_dt,
            seed=int(scenario.seed if seed is None else seed),
            progress=progress,
            params=wind_params,
        )
        for mask, cell in zip(masks, cells)
    ]
    return LayeredWind(layers, series, hmap, hres, scenario.height, params)


__all__ = [
    "DEFAULT_AIR",
    "AirParams",
    "Layer",
    "LayeredWind",
    "boundary_factor",
    "layer_masks",
    "plan_layers",
    "solve_layered",
]
