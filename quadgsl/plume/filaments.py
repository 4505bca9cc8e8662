"""Filament gas dispersion (Farrell et al. 2002, as GADEN implements it), vectorised over filaments.

Each filament is a Gaussian puff: centre ``(x, y, z)`` (m, world frame) and width
``σ² = σ0² + γ·age``. Filaments are released at the source (a Poisson count per step with
``variable_rate``, else a steady count), advected by the wind interpolated at their centre
(3-D when the wind is layered, :mod:`quadgsl.plume.air3d`), drifted vertically by their buoyancy
(:mod:`quadgsl.plume.buoyancy`), moved by a Gaussian random walk of ``noise`` metres per axis
per step, and:

- a move that would end inside an obstacle, below the floor or above the ceiling is not taken (the
  filament stays where it was for that step), as in GADEN;
- a filament crossing the arena boundary through an outlet opening is removed; crossing a solid wall
  (or the inlet) is a move not taken.

Concentration at a point is the sum over filaments of
``C = ppm_center · (σ0/σ)³ · exp(−r²/2σ²)`` (GADEN's ``Q/((2π)^{3/2}σ³)`` with ``Q`` fixed by
``ppm_center`` at σ0), counting only filaments within ``cutoff·σ`` that have line of sight to the
point (the segment between them does not pass through an obstacle; ray-marched through the obstacle
height map).

Deviation from GADEN, on purpose: GADEN's ``variable_rate`` draws a uniform count in
``[0, rate·dt]`` (half the nominal mean rate); here a Poisson count of mean ``rate·dt`` keeps the
mean release rate equal to ``release_rate``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from quadgsl import QuadgslError
from quadgsl.plume.buoyancy import buoyant_velocity
from quadgsl.plume.interp import FloatArray, bilinear_weights, clamp_index, time_bracket
from quadgsl.plume.splat import (
    GridSpec,
    GridSplatter,
    cell_average_profile,
    concentration_at,
    line_of_sight,
    peak_ppm,
)
from quadgsl.plume.windseries import WindSeries, inlet_outlet_uniform_wind, uniform_wind
from quadgsl.scenario import Opening, Scenario
from quadgsl.scenario.gases import gas
from quadgsl.terrain.mesh import mesh_height_map
from quadgsl.terrain.occupancy import grid_shape, rasterize_boxes

BoolArray = npt.NDArray[np.bool_]


class WindLike(Protocol):
    """What the filament model needs from a wind series (:class:`WindSeries` fits): frames at
    ``times (T,)`` s of ``u, v (T, ny, nx)`` m/s at the centres of ``cell``-metre cells."""

    @property
    def times(self) -> npt.NDArray[np.float64]: ...

    @property
    def u(self) -> npt.NDArray[np.floating]: ...

    @property
    def v(self) -> npt.NDArray[np.floating]: ...

    @property
    def cell(self) -> float: ...

    def sample_xy(
        self, x: npt.ArrayLike, y: npt.ArrayLike, t: float
    ) -> tuple[FloatArray, FloatArray]:
        """Wind ``(u, v)``, each ``(N,)`` m/s, at world ``x, y (N,)`` m and time ``t`` s."""
        ...


# ---------------------------------------------------------------------------------------------
# obstacles


def obstacle_height_map(scenario: Scenario, resolution: float) -> FloatArray:
    """Obstacle top height (m) per ``resolution`` cell, ``(ny, nx)``; 0 = free ground."""
    ny, nx = grid_shape(scenario.size, resolution)
    hmap = np.zeros((ny, nx))
    for box, row in zip(scenario.obstacles, scenario.boxes_array()):
        m = rasterize_boxes(scenario.size, row[None, :], resolution)
        hmap[m] = np.maximum(hmap[m], box.sz)
    out: FloatArray = np.maximum(hmap, mesh_height_map(scenario, resolution))
    return out


# ---------------------------------------------------------------------------------------------
# the filament simulation


@dataclass(frozen=True)
class SimParams:
    """Numerics of the filament simulation (the physics is in the scenario's FilamentParams)."""

    #: Obstacle height-map cell (m) for collisions and ray marching.
    obstacle_resolution: float = 0.05
    #: New filaments start uniform within ± this (m) of the source per axis (GADEN: ± one cell).
    release_spread: float = 0.05
    #: Filaments kept at most; the oldest are dropped beyond (faint: σ has grown past ~1 m).
    max_filaments: int = 20000
    #: Filaments count within this many σ of a point (GADEN's player sums within 5σ).
    cutoff_sigmas: float = 5.0
    #: Ray-marching step (m) of the line-of-sight test.
    los_step: float = 0.05
    #: Buoyancy from the gas's specific gravity (:mod:`quadgsl.plume.buoyancy`).
    buoyancy: bool = True
    #: Mole fraction of the gas in a fresh filament for its buoyancy, in [0, 1]: 0 = the
    #: filament's own ``ppm_center`` (a dilute release), 1 = a pure-gas release (dry ice).
    source_fraction: float = 0.0

    def __post_init__(self) -> None:
        """Reject parameters the simulation cannot run with (the message names the field)."""
        for name in ("obstacle_resolution", "cutoff_sigmas", "los_step"):
            value = getattr(self, name)
            if not value > 0:
                raise QuadgslError(f"filament sim params: {name} must be positive, got {value}")
        if not 0.0 <= self.source_fraction <= 1.0:
            raise QuadgslError(
                "filament sim params: source_fraction must be in [0, 1], got "
                f"{self.source_fraction}"
            )
        if self.release_spread < 0 or self.max_filaments < 1:
            raise QuadgslError(
                "filament sim params: release_spread must be >= 0 and max_filaments >= 1, got "
                f"{self.release_spread}, {self.max_filaments}"
            )


@dataclass
class FilamentState:
    """Live filaments: ``pos (M, 3)`` m (world) and ``age (M,)`` s."""

    pos: FloatArray
    age: FloatArray

    def sigma(self, sigma0: float, gamma: float) -> FloatArray:
        """Widths ``(M,)`` m: ``σ = sqrt(σ0² + γ·age)``."""
        return np.sqrt(sigma0**2 + gamma * self.age)


def _outlet_mask(
    x: FloatArray, y: FloatArray, size: tuple[float, float], outlet: Opening
) -> BoolArray:
    """True where the point ``(x, y)`` has left the arena through the outlet opening."""
    lx, ly = size
    if outlet.side == "west":
        return (x < 0) & (y >= outlet.start) & (y <= outlet.end)
    if outlet.side == "east":
        return (x > lx) & (y >= outlet.start) & (y <= outlet.end)
    if outlet.side == "south":
        return (y < 0) & (x >= outlet.start) & (x <= outlet.end)
    return (y > ly) & (x >= outlet.start) & (x <= outlet.end)


#: ``callback(t, pos (M, 3), sigma (M,))`` of :meth:`FilamentModel.run`.
FilamentCallback = Callable[[float, FloatArray, FloatArray], None]


class FilamentModel:
    """Steps the filaments of one scenario through a wind series.

    ``hmap``: obstacle height map ``(ny, nx)`` at ``params.obstacle_resolution`` (computed from the
    scenario when None). All randomness comes from ``rng``.
    """

    def __init__(
        self,
        scenario: Scenario,
        wind: WindLike,
        rng: np.random.Generator,
        params: SimParams = SimParams(),
        hmap: FloatArray | None = None,
    ) -> None:
        self.sc = scenario
        self.fp = scenario.filaments
        self.wind = wind
        self.rng = rng
        self.params = params
        self.res = params.obstacle_resolution
        self.hmap = obstacle_height_map(scenario, self.res) if hmap is None else hmap
        self.state = FilamentState(np.zeros((0, 3)), np.zeros(0))
        self.t = 0.0
        self._carry = 0.0  # fractional filament count carried between steps (steady release)
        self.releasing = True  # False: no new filaments (for puff experiments)
        self._sg = gas(scenario.source.gas).specific_gravity
        x0 = params.source_fraction or self.fp.ppm_center * 1e-6
        self._x0 = x0 if params.buoyancy and self._sg != 1.0 else 0.0

    def height_at(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """Obstacle height (m) under the points ``x, y (N,)`` (the border cell outside the map)."""
        ny, nx = self.hmap.shape
        return self.hmap[clamp_index(y / self.res, ny), clamp_index(x / self.res, nx)]

    def add_filaments(self, pos: npt.ArrayLike, age: float = 0.0) -> None:
        """Add filaments at ``pos (n, 3)`` (m) with the given age (s)."""
        p = np.asarray(pos, dtype=float).reshape(-1, 3)
        self.state.pos = np.concatenate([self.state.pos, p])
        self.state.age = np.concatenate([self.state.age, np.full(len(p), float(age))])

    def _release(self, dt: float) -> None:
        """Release this step's new filaments at the source."""
        if not self.releasing:
            return
        mean = self.sc.source.release_rate * dt
        if self.fp.variable_rate:
            n = int(self.rng.poisson(mean))
        else:
            self._carry += mean
            n = int(self._carry)
            self._carry -= n
        if n == 0:
            return
        s = self.sc.source
        spread = self.params.release_spread
        self.add_filaments(
            np.array([s.x, s.y, s.z]) + self.rng.uniform(-spread, spread, size=(n, 3))
        )

    def step(self, dt: float | None = None) -> None:
        """Advance all filaments by one step of ``dt`` s (default: the scenario's filament dt)."""
        dt = self.fp.dt if dt is None else dt
        self._release(dt)
        pos, age = self.state.pos, self.state.age
        if len(pos):
            new = pos.copy()
            new += self._velocity(pos) * dt
            if self.fp.noise > 0:
                new += self.rng.normal(0.0, self.fp.noise, size=new.shape)
            gone = _outlet_mask(new[:, 0], new[:, 1], self.sc.size, self.sc.outlet)
            blocked = self._blocked(new)
            new[blocked] = pos[blocked]
            if self._x0 > 0:
                self._settle(new, dt)
            keep = ~gone
            age = age + dt
            pos, age = new[keep], age[keep]
            if len(pos) > self.params.max_filaments:
                pos, age = pos[-self.params.max_filaments :], age[-self.params.max_filaments :]
            self.state.pos, self.state.age = pos, age
        self.t += dt

    def _velocity(self, pos: FloatArray) -> FloatArray:
        """Wind ``(M, 3)`` m/s at the filaments: 3-D when the wind has ``sample_xyz`` (a layered
        wind), else its horizontal wind with w = 0."""
        out = np.zeros_like(pos)
        sample_xyz = getattr(self.wind, "sample_xyz", None)
        if sample_xyz is not None:
            u, v, w = sample_xyz(pos[:, 0], pos[:, 1], pos[:, 2], self.t)
            out[:, 2] = w
        else:
            u, v = self.wind.sample_xy(pos[:, 0], pos[:, 1], self.t)
        out[:, 0], out[:, 1] = u, v
        return out

    def _settle(self, pos: FloatArray, dt: float) -> None:
        """The buoyant drift of one step, in place: sinking filaments come to rest on the floor or
        an obstacle top, rising ones under the ceiling."""
        wb = buoyant_velocity(self.sigma(), self._x0, self.fp.sigma0, self._sg)
        floor = self.height_at(pos[:, 0], pos[:, 1])
        z = pos[:, 2] + wb * dt
        pos[:, 2] = np.where(
            wb < 0, np.maximum(z, np.minimum(floor, pos[:, 2])), np.minimum(z, self.sc.height)
        )

    def _blocked(self, new: FloatArray) -> BoolArray:
        """True for moves to ``new (M, 3)`` that are not taken: outside the arena's walls, below
        the floor, above the ceiling or inside an obstacle."""
        lx, ly = self.sc.size
        outside = (new[:, 0] < 0) | (new[:, 0] > lx) | (new[:, 1] < 0) | (new[:, 1] > ly)
        blocked = outside | (new[:, 2] < 0) | (new[:, 2] > self.sc.height)
        inside = ~blocked
        blocked[inside] = new[inside, 2] < self.height_at(new[inside, 0], new[inside, 1])
        return blocked

    def run(
        self,
        until: float,
        callback_times: Sequence[float] = (),
        callback: FilamentCallback | None = None,
        progress: Callable[[float], None] | None = None,
    ) -> None:
        """Step until ``until`` s, calling ``callback(t, pos (M,3), sigma (M,))`` when the clock
        reaches each of ``callback_times`` (sorted, s) and ``progress(dt)`` after every step."""
        dt = self.fp.dt
        pending = list(callback_times)
        if pending and callback is None:
            raise QuadgslError("filament run: callback_times given without a callback")
        k = self._fire(pending, 0, callback)
        n_steps = int(round((until - self.t) / dt))
        for _ in range(n_steps):
            self.step(dt)
            k = self._fire(pending, k, callback)
            if progress is not None:
                progress(dt)

    def _fire(self, pending: list[float], k: int, callback: FilamentCallback | None) -> int:
        """Call ``callback`` for the pending times from index ``k`` that the clock has reached;
        return the index of the first one still ahead."""
        eps = 1e-9
        while k < len(pending) and pending[k] <= self.t + eps:
            if callback is not None:
                callback(self.t, self.state.pos, self.sigma())
            k += 1
        return k

    def sigma(self) -> FloatArray:
        """Widths ``(M,)`` m of the live filaments."""
        return self.state.sigma(self.fp.sigma0, self.fp.gamma)


__all__ = [
    "FilamentCallback",
    "FilamentModel",
    "FilamentState",
    "GridSpec",
    "GridSplatter",
    "SimParams",
    "WindLike",
    "WindSeries",
    "bilinear_weights",
    "cell_average_profile",
    "concentration_at",
    "inlet_outlet_uniform_wind",
    "line_of_sight",
    "mesh_height_map",
    "obstacle_height_map",
    "peak_ppm",
    "time_bracket",
    "uniform_wind",
]
