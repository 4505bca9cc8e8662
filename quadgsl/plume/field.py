"""Precomputed plume fields: the stored arrays, the sampling API, loading and building.

A field holds, for one scenario, the wind and gas time series of a filament simulation:

- ``conc (T, nz, ny, nx)`` float16 ppm: the filament sum on a regular grid (cell centres
  ``conc_x (nx,)``, ``conc_y (ny,)`` of ``grids.conc_cell``, levels ``conc_z (nz,)`` m from the
  floor to 1.5 m) every ``conc_dt`` s (``conc_times (T,)``);
- ``wind_u, wind_v, wind_w (Tw, nzw, my, mx)`` float16 m/s at the cell centres ``wind_x, wind_y``
  of ``grids.wind_store_cell`` and the levels ``wind_z (nzw,)`` m, every ``wind_dt`` s
  (``wind_times (Tw,)``): the layered air of :mod:`quadgsl.plume.air3d`, solved at
  ``grids.wind_solver_cell``;
- a subsampled filament snapshot series for drawing: ``fil (S, 4)`` float16 ``[x, y, z, sigma]``
  with ``fil_offsets (Ts + 1,)`` and ``fil_times (Ts,)``;
- ``meta``: the JSON metadata (see :mod:`quadgsl.plume.fieldfile` for the file format).

Sampling (docs/INTERFACES.md): concentration is trilinear in space (clamped at the grid border and
between the extreme levels) and linear in time; so is the wind (u, v, w).

Times beyond the simulated span follow :func:`quadgsl.plume.interp.wrap_time`: ``t < 0`` is
clamped to 0; ``t > duration_s`` loops the stationary part,
``t → steady_from_s + (t − steady_from_s) mod (duration_s − steady_from_s)`` with ``steady_from_s``
stored in the file (after the plume has developed), so arbitrarily long episodes see a live plume.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from quadgsl import QuadgslError
from quadgsl.plume.fieldbuild import DEFAULT_FIELD_PARAMS, FieldParams, default_wind, field_arrays
from quadgsl.plume.fieldfile import (
    ARRAY_NAMES,
    FORMAT,
    FORMAT_VERSION,
    check_scenario_match,
    field_scenario_hash,
    read_field_file,
    resolve_field_path,
    save_field,
)
from quadgsl.plume.filaments import WindLike
from quadgsl.plume.interp import (
    FloatArray,
    bilinear_weights,
    cell_centres,
    level_weights,
    sample_4d,
    time_bracket,
    wrap_time,
)
from quadgsl.scenario import Scenario, load_scenario, parse_scenario
from quadgsl.terrain.occupancy import grid_shape

F32Array = npt.NDArray[np.float32]


@dataclass(frozen=True)
class GridSeries:
    """All frames of a field on a navigation grid: ``concentration (T, ny, nx)`` ppm and
    ``wind (T, ny, nx, 2)`` m/s at the cell centres of ``cell`` m, at ``times (T,)`` s, sampled
    at height ``z`` m; the field's loop rule (``steady_from_s``, ``duration_s``) comes along."""

    times: FloatArray
    concentration: F32Array
    wind: F32Array
    cell: float
    z: float
    steady_from_s: float
    duration_s: float

    def __iter__(self) -> Iterator[npt.NDArray[np.floating]]:
        """Unpacks as ``times, concentration, wind``."""
        return iter((self.times, self.concentration, self.wind))

    def index(self, t: float) -> int:
        """Frame index for time ``t`` (s) under the field's looping rule (nearest frame)."""
        tw = wrap_time(np.asarray([t], float), self.duration_s, self.steady_from_s)[0]
        return int(
            np.clip(
                np.round(np.interp(tw, self.times, np.arange(len(self.times)))),
                0,
                len(self.times) - 1,
            )
        )


class Field:
    """A loaded plume field. See the module docstring for the stored arrays and the sampling
    rules; ``meta`` is the file's metadata, ``path`` where it was read from (None when built)."""

    def __init__(
        self, arrays: Mapping[str, npt.NDArray[Any]], meta: dict[str, Any], path: str | None = None
    ) -> None:
        self.meta = meta
        self.path = path
        where = f"{path or '<field>'} (embedded scenario)"
        self.scenario: Scenario = parse_scenario(meta["scenario_toml"], where)
        self.times = np.asarray(arrays["conc_times"], dtype=np.float64)
        self.zs = np.asarray(arrays["conc_z"], dtype=np.float64)
        self._conc = np.asarray(arrays["conc"], dtype=np.float32)
        self.wind_times = np.asarray(arrays["wind_times"], dtype=np.float64)
        self.wind_zs = np.asarray(arrays["wind_z"], dtype=np.float64)
        self._uvw = np.stack(
            [np.asarray(arrays[n], dtype=np.float32) for n in ("wind_u", "wind_v", "wind_w")]
        )  # (3, Tw, nzw, my, mx)
        self._fil = np.asarray(arrays["fil"], dtype=np.float32)
        self._fil_off = np.asarray(arrays["fil_offsets"], dtype=np.int64)
        self.fil_times = np.asarray(arrays["fil_times"], dtype=np.float64)
        self.conc_cell = float(meta["grids"]["conc_cell"])
        self.wind_cell = float(meta["grids"]["wind_store_cell"])
        self.duration_s = float(meta["duration_s"])
        self.steady_from_s = float(meta["steady_from_s"])
        self.seed = int(meta["seed"])
        s = self.scenario.source
        self.source = np.array([s.x, s.y, s.z], dtype=np.float64)
        self._frame_cache: tuple[float, F32Array] | None = None
        self._series_cache: dict[tuple[float, float], GridSeries] = {}

    # ---- time
    def wrap(self, t: npt.ArrayLike) -> FloatArray:
        """Times ``t`` (s, scalar or array) mapped into the stored span, as a 1-D array."""
        return wrap_time(
            np.atleast_1d(np.asarray(t, dtype=np.float64)), self.duration_s, self.steady_from_s
        )

    # ---- concentration
    def _frame(self, t: float) -> F32Array:
        """Concentration ``(nz, ny, nx)`` float32 at one (already wrapped) time, cached."""
        if self._frame_cache is not None and self._frame_cache[0] == t:
            return self._frame_cache[1]
        i0, i1, w = time_bracket(self.times, t)
        f: F32Array = self._conc[i0] if w == 0 else (1 - w) * self._conc[i0] + w * self._conc[i1]
        self._frame_cache = (t, f)
        return f

    def concentration(self, points: npt.ArrayLike, t: npt.ArrayLike) -> FloatArray:
        """Gas concentration ``(N,)`` float64 ppm at world ``points (N, 3)`` m and time ``t``
        (s, scalar or ``(N,)``)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        ts = np.asarray(t, dtype=np.float64)
        if ts.ndim > 0:
            tw = self.wrap(ts.reshape(-1))
            if len(tw) != len(p):
                raise QuadgslError(f"concentration: {len(tw)} times for {len(p)} points")
            return sample_4d(self._conc, self.times, self.zs, self.conc_cell, p, tw)
        _, _, ny, nx = self._conc.shape
        corners = bilinear_weights(p[:, 0], p[:, 1], self.conc_cell, nx, ny)
        iza, izb, wz = level_weights(self.zs, p[:, 2])
        plane = ny * nx
        f = self._frame(float(self.wrap(ts)[0])).ravel()
        out = np.zeros(len(p))
        for iz, wzz in ((iza, 1 - wz), (izb, wz)):
            out += wzz * corners.gather(f, iz * plane)
        return out

    # ---- wind
    def wind(self, points: npt.ArrayLike, t: npt.ArrayLike) -> FloatArray:
        """Wind ``(N, 3)`` m/s (u, v, w) at ``points (N, 3)`` m and time ``t`` (s, scalar or
        ``(N,)``): trilinear in space between the stored levels, linear in time."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        tw = self.wrap(t)
        if len(tw) == 1:
            tw = np.full(len(p), tw[0])
        elif len(tw) != len(p):
            raise QuadgslError(f"wind: {len(tw)} times for {len(p)} points")
        out = np.empty((len(p), 3))
        for k in range(3):
            out[:, k] = sample_4d(
                self._uvw[k], self.wind_times, self.wind_zs, self.wind_cell, p, tw
            )
        return out

    def mean_wind(self) -> FloatArray:
        """Domain- and time-averaged wind ``(3,)`` m/s over the free (non-obstacle) stored cells
        of every level."""
        u, v, w = (a.mean(axis=0) for a in self._uvw)
        speed = np.hypot(u, v)
        free = speed > 0 if (speed > 0).any() else np.ones_like(speed, bool)
        return np.array([u[free].mean(), v[free].mean(), w[free].mean()])

    # ---- navigation grid
    def nav_points(
        self, cell: float = 0.5, z: float | None = None
    ) -> tuple[tuple[int, int], FloatArray]:
        """``(ny, nx)`` and the ``(ny*nx, 3)`` cell-centre points (m) of the navigation grid of
        ``cell`` m at height ``z`` m (default: the source height)."""
        ny, nx = grid_shape(self.scenario.size, cell)
        gx, gy = np.meshgrid(cell_centres(nx, cell), cell_centres(ny, cell))
        zz = self.source[2] if z is None else float(z)
        return (ny, nx), np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, zz)], axis=1)

    def concentration_map(self, t: float, cell: float = 0.5, z: float | None = None) -> FloatArray:
        """Concentration ``(ny, nx)`` ppm at the navigation cell centres (z default: the source
        height)."""
        shape, pts = self.nav_points(cell, z)
        return self.concentration(pts, float(t)).reshape(shape)

    def wind_map(self, t: float, cell: float = 0.5, z: float | None = None) -> FloatArray:
        """Wind ``(ny, nx, 2)`` m/s (u, v) at the navigation cell centres."""
        shape, pts = self.nav_points(cell, z)
        return self.wind(pts, float(t))[:, :2].reshape(*shape, 2)

    def grid_series(self, cell: float = 0.5, z: float | None = None) -> GridSeries:
        """Every stored concentration frame on the navigation grid, with the wind at the same times
        (cached; one call for a whole training run)."""
        zz = float(self.source[2] if z is None else z)
        key = (float(cell), zz)
        if key in self._series_cache:
            return self._series_cache[key]
        shape, pts = self.nav_points(cell, zz)
        nt = len(self.times)
        conc = np.empty((nt, *shape), dtype=np.float32)
        wind = np.empty((nt, *shape, 2), dtype=np.float32)
        for i, t in enumerate(self.times):
            conc[i] = self.concentration(pts, float(t)).reshape(shape)
            wind[i] = self.wind(pts, float(t))[:, :2].reshape(*shape, 2)
        gs = GridSeries(
            self.times.copy(), conc, wind, float(cell), zz, self.steady_from_s, self.duration_s
        )
        self._series_cache[key] = gs
        return gs

    # ---- filaments
    def filaments(self, t: float) -> F32Array:
        """The stored filament snapshot at or before ``t`` (wrapped): ``(M, 4)``
        ``[x, y, z, sigma]`` m."""
        if len(self.fil_times) == 0:
            return np.zeros((0, 4), dtype=np.float32)
        tw = float(self.wrap(t)[0])
        k = int(
            np.clip(
                np.searchsorted(self.fil_times, tw + 1e-9, side="right") - 1,
                0,
                len(self.fil_times) - 1,
            )
        )
        return self._fil[self._fil_off[k] : self._fil_off[k + 1]]

    def occupancy(self, cell: float = 0.5, dilate_radius: float = 0.0) -> npt.NDArray[np.bool_]:
        """The scenario's navigation occupancy ``(ny, nx)`` bool at ``cell`` m, obstacles grown by
        ``dilate_radius`` m (the terrain layer's occupancy builder, via the scenario)."""
        return self.scenario.occupancy(cell, dilate_radius)

    @property
    def scenario_hash(self) -> str:
        """The content hash of the scenario the field was built from (see
        :func:`quadgsl.plume.fieldfile.field_scenario_hash`)."""
        return field_scenario_hash(self.meta)

    def check_scenario(self, scenario: Scenario) -> None:
        """Refuse ``scenario`` unless this field was built from it (a QuadgslError naming both)."""
        check_scenario_match(scenario, self.meta, self.path or "<field>")

    def info(self) -> dict[str, Any]:
        """Summary used by ``quadgsl fields info``."""
        return {
            "scenario": self.scenario.name,
            "path": self.path,
            "format_version": self.meta["version"],
            "source": self.source.tolist(),
            "size": list(self.scenario.size),
            "height": self.scenario.height,
            "duration_s": self.duration_s,
            "steady_from_s": self.steady_from_s,
            "mean_wind": self.mean_wind().tolist(),
            "gas": self.scenario.source.gas,
            "seed": self.seed,
            "wind_model": self.meta.get("wind_model"),
            "air": self.meta.get("air"),
            "conc_grid": {
                "cell": self.conc_cell,
                "z_levels": self.zs.tolist(),
                "dt": float(np.diff(self.times[:2])[0]) if len(self.times) > 1 else 0.0,
                "frames": len(self.times),
                "shape": list(self._conc.shape[1:]),
            },
            "wind_grid": {
                "cell": self.wind_cell,
                "z_levels": self.wind_zs.tolist(),
                "frames": len(self.wind_times),
                "shape": list(self._uvw.shape[2:]),
                "solver_cell": self.meta.get("grids", {}).get("wind_solver_cell"),
            },
            "max_ppm": float(self._conc.max(initial=0.0)),
            "snapshots": len(self.fil_times),
        }


def load_field(name_or_path: str | Path) -> Field:
    """Load a field: a ``.npz`` path, or a bare shipped scenario name (``fields/NAME.npz``)."""
    path = resolve_field_path(name_or_path)
    arrays, meta = read_field_file(path)
    return Field(arrays, meta, str(path))


def build_field(
    scenario: Scenario | str | Path,
    out_path: str | Path | None = None,
    seed: int | None = None,
    wind: WindLike | None = None,
    params: FieldParams = DEFAULT_FIELD_PARAMS,
    progress: bool = True,
    wind_model: str | None = None,
) -> Field:
    """Simulate the scenario's plume and return (and, with ``out_path``, write) its field.

    ``scenario``: a :class:`Scenario`, a TOML path or a shipped name; ``seed``: default the
    scenario's. ``wind``: a WindSeries-like object covering ``[0, duration_s]``; None = solve it
    with :mod:`quadgsl.plume.wind`. Deterministic: the same scenario, seed and params give the same
    file contents. ``progress`` shows tqdm bars on stderr.
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    seed = sc.seed if seed is None else int(seed)
    arrays, meta = field_arrays(sc, seed, wind, params, progress, wind_model)
    if out_path is not None:
        save_field(out_path, arrays, meta)
    return Field(arrays, meta, str(out_path) if out_path is not None else None)


__all__ = [
    "ARRAY_NAMES",
    "DEFAULT_FIELD_PARAMS",
    "FORMAT",
    "FORMAT_VERSION",
    "Field",
    "FieldParams",
    "GridSeries",
    "build_field",
    "check_scenario_match",
    "default_wind",
    "load_field",
    "resolve_field_path",
    "save_field",
    "wrap_time",
]
