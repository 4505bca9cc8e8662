"""Building a plume field: run the filament simulation through a wind series and store its grids.

:func:`field_arrays` returns the arrays and the metadata of :mod:`quadgsl.plume.fieldfile`;
:func:`quadgsl.plume.field.build_field` wraps them in a :class:`~quadgsl.plume.field.Field`.
Deterministic: the same scenario, seed and parameters give the same arrays. Before anything is
allocated, :func:`estimate_build` sizes the job and :func:`quadgsl.budget.check_budget` refuses
one beyond the memory or time limit.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any

import numpy as np
import numpy.typing as npt
from tqdm import tqdm

from quadgsl import QuadgslError, __version__
from quadgsl.budget import check_budget, estimate_grid_cells
from quadgsl.plume.air3d import AirParams, LayeredWind, solve_layered
from quadgsl.plume.cfd_wind import build_wind
from quadgsl.plume.fieldfile import FORMAT, FORMAT_VERSION, checksum
from quadgsl.plume.filaments import FilamentModel, SimParams, WindLike, obstacle_height_map
from quadgsl.plume.interp import FloatArray, cell_centres
from quadgsl.plume.solver import DEFAULT_WIND_PARAMS
from quadgsl.plume.splat import GridSpec, GridSplatter
from quadgsl.plume.windseries import WindSeries
from quadgsl.scenario import Scenario, parse_scenario
from quadgsl.scenario.gases import gas


@dataclass(frozen=True)
class FieldParams:
    """What a field stores and at which resolution (sizes keep all shipped fields ≤ 30 MB)."""

    #: Concentration grid cell (m): half a navigation cell, so 0.5 m maps are 2x2 block averages.
    conc_cell: float = 0.25
    #: Concentration frame interval (s): the grid environment moves every ~2.5 s; sensors
    #: interpolate between frames.
    conc_dt: float = 1.0
    #: Concentration levels (m) from the floor to 1.5 m: near the ground, the sensor/source
    #: height, a block top, a standing sensor, above (levels at or above the ceiling are dropped).
    z_levels: tuple[float, ...] = (0.1, 0.3, 0.6, 1.0, 1.5)
    #: Stored wind levels (m), as ``z_levels``.
    wind_z_levels: tuple[float, ...] = (0.1, 0.3, 0.6, 1.0, 1.5)
    #: Flow-solver cell (m): 150 x 150 cells for a 15 m arena.
    wind_cell: float = 0.1
    #: Flow-solver output interval (s) seen by the filaments.
    wind_dt: float = 0.5
    #: Stored wind cell (m) = the navigation grid (the wind barely varies within a cell).
    wind_store_cell: float = 0.5
    #: Stored wind frame interval (s): the inlet's signals have periods of 4-60 s and the wakes
    #: shed at ~0.1 Hz, so 2 s frames (linear between them) keep them; the filaments see the
    #: solver's 0.5 s frames.
    wind_store_dt: float = 2.0
    #: Stored wind rounded to this (m/s): 2.5x below the anemometer's noise (0.01 m/s); it
    #: shrinks the compressed size (five levels of three components stay within the field budget).
    wind_quantum: float = 0.004
    #: Filament snapshot interval (s) for drawing.
    snapshot_dt: float = 2.0
    #: Filaments kept per snapshot (a random subset beyond).
    snapshot_max: int = 400
    #: Concentrations below this fraction of ppm_center are stored as 0.
    floor_rel: float = 1e-4
    #: Start (s) of the looped stationary part of the field (capped at half the duration).
    steady_from_s: float = 60.0
    #: Numerics of the filament simulation.
    sim: SimParams = field(default_factory=SimParams)
    #: The layered air of the flow solver (:mod:`quadgsl.plume.air3d`).
    air: AirParams = field(default_factory=AirParams)

    def __post_init__(self) -> None:
        """Reject parameters a build cannot use (the message names the field)."""
        positive = ("conc_cell", "conc_dt", "wind_cell", "wind_dt", "wind_store_cell")
        for name in (*positive, "wind_store_dt", "snapshot_dt"):
            value = getattr(self, name)
            if not value > 0:
                raise QuadgslError(f"field params: {name} must be positive, got {value}")
        for name in ("wind_quantum", "snapshot_max", "floor_rel", "steady_from_s"):
            value = getattr(self, name)
            if value < 0:
                raise QuadgslError(f"field params: {name} must be >= 0, got {value}")
        for name in ("z_levels", "wind_z_levels"):
            zs = getattr(self, name)
            if not zs or zs[0] < 0 or any(b <= a for a, b in pairwise(zs)):
                raise QuadgslError(
                    f"field params: {name} must be a non-empty increasing sequence of heights "
                    f">= 0, got {zs}"
                )


def levels_below(levels: tuple[float, ...], ceiling: float) -> tuple[float, ...]:
    """The ``levels`` (m) under the ``ceiling`` (m); at least the lowest one."""
    kept = tuple(z for z in levels if z < ceiling)
    return kept or (min(levels[0], 0.5 * ceiling),)


#: The default field parameters.
DEFAULT_FIELD_PARAMS = FieldParams()


#: Coarse one-core cost model of a build (s per unit of work); estimates, not measurements.
SECONDS_PER_FILAMENT_STEP = 2e-7
SECONDS_PER_SPLAT = 2e-6  # one filament splatted onto one frame
SECONDS_PER_SOLVER_CELL_STEP = 2e-6
#: Bytes held per live filament (state, age and the step's temporaries).
BYTES_PER_FILAMENT = 200
#: Working copies of one concentration frame (float64) during splatting.
SPLAT_COPIES = 4


def estimate_build(
    sc: Scenario, params: FieldParams, solve_wind: bool = True
) -> tuple[float, float]:
    """``(bytes, seconds)``: the peak memory and run time a build of ``sc`` will need, from the
    arena cells, frames and levels of each grid, the live filaments (release rate × duration,
    capped at ``sim.max_filaments``) and the time steps (duration / dt) of each model."""
    dur = sc.duration_s
    nz = len(levels_below(params.z_levels, sc.height))
    nzw = len(levels_below(params.wind_z_levels, sc.height))
    conc_cells = estimate_grid_cells(sc.size, params.conc_cell) * nz
    conc_frames = math.floor(dur / params.conc_dt) + 1
    live = min(sc.source.release_rate * dur, float(params.sim.max_filaments))
    steps = dur / sc.filaments.dt
    snaps = (math.floor(dur / params.snapshot_dt) + 1) * params.snapshot_max
    store_cells = estimate_grid_cells(sc.size, params.wind_store_cell)
    store_frames = math.floor(dur / params.wind_store_dt) + 1
    mem = (
        conc_cells * conc_frames * 2
        + conc_cells * 8 * SPLAT_COPIES
        + live * BYTES_PER_FILAMENT
        + snaps * 4 * 2
        + store_cells * store_frames * nzw * 3 * 8
    )
    seconds = steps * live * SECONDS_PER_FILAMENT_STEP + conc_frames * live * SECONDS_PER_SPLAT
    solver_cells = estimate_grid_cells(sc.size, params.wind_cell)
    # the wind the filaments see, float32 u and v, then resampled
    mem += solver_cells * (math.floor(dur / params.wind_dt) + 1) * 2 * 4 * 2
    if solve_wind:
        wp = DEFAULT_WIND_PARAMS
        dt = min(wp.max_dt, wp.cfl * params.wind_cell / max(sc.wind.speed, 1e-9))
        solver_steps = (dur + wp.warmup_bounds[1]) / dt
        # the floor layer at wind_cell, the others (at most max_layers - 1) at the layer cell
        upper = max(params.air.layer_cell, params.wind_cell)
        n_up = max(0, min(len(sc.obstacles) + len(sc.meshes), params.air.max_layers - 1))
        upper_work = n_up * (params.wind_cell / upper) ** 3
        seconds += solver_steps * solver_cells * SECONDS_PER_SOLVER_CELL_STEP * (1 + upper_work)
        mem += solver_cells * 8 * 16
        mem += solver_cells * (math.floor(dur / params.wind_dt) + 1) * 2 * 4 * upper_work
    return mem, seconds


def check_build_budget(sc: Scenario, params: FieldParams, solve_wind: bool = True) -> None:
    """Refuse a build of ``sc`` whose :func:`estimate_build` exceeds the budget."""
    mem, seconds = estimate_build(sc, params, solve_wind)
    lx, ly = sc.size
    check_budget(
        f"field build of {sc.name!r} ({lx:g} x {ly:g} m, {sc.duration_s:g} s, "
        f"{sc.source.release_rate:g} filaments/s, dt {sc.filaments.dt:g} s)",
        bytes=mem,
        seconds=seconds,
    )


def default_wind(
    scenario: Scenario, params: FieldParams, seed: int, progress: bool
) -> tuple[WindLike, str]:
    """The scenario's wind: its CFD CSV series when its ``[wind]`` names one
    (:func:`quadgsl.plume.cfd_wind.build_wind`), else the flow solver's layered wind
    (:mod:`quadgsl.plume.air3d`): ``(wind, model)``."""
    given, model, _ = build_wind(scenario, params.wind_cell)
    if given is not None and model is not None:
        return given, model
    res = params.sim.obstacle_resolution
    w = solve_layered(
        scenario,
        obstacle_height_map(scenario, res),
        res,
        resolution=params.wind_cell,
        output_dt=params.wind_dt,
        seed=seed,
        progress=progress,
        params=params.air,
    )
    return w, f"quadgsl.plume.air3d ({len(w.layers)} layers of the 2-D Chorin projection)"


class _Recorder:
    """The filament model's callback: splats a concentration frame at each of ``conc_times`` and
    keeps a (subsampled) filament snapshot at each of ``snap_times``."""

    def __init__(
        self,
        splat: GridSplatter,
        conc_times: FloatArray,
        snap_times: FloatArray,
        floor: float,
        snapshot_max: int,
        snap_rng: np.random.Generator,
    ) -> None:
        self.splat, self.floor = splat, floor
        self.snapshot_max, self.snap_rng = snapshot_max, snap_rng
        self.conc = np.zeros((len(conc_times), *splat.grid.shape), dtype=np.float16)
        self.snaps: list[npt.NDArray[np.float16]] = []
        self.n_conc = 0
        self.events = sorted(set(np.round(np.concatenate([conc_times, snap_times]), 9)))
        self.conc_set = set(np.round(conc_times, 9))
        self.snap_set = set(np.round(snap_times, 9))
        self._events: Iterator[float] = iter(self.events)

    def __call__(self, t: float, pos: FloatArray, sigma: FloatArray) -> None:
        """Record the filaments ``pos (M, 3)``, ``sigma (M,)`` at the next event time."""
        te = next(self._events)
        if te in self.conc_set:
            c = self.splat(pos, sigma)
            c[c < self.floor] = 0.0
            self.conc[self.n_conc] = c.astype(np.float16)
            self.n_conc += 1
        if te in self.snap_set:
            m = len(pos)
            sel = (
                np.arange(m)
                if m <= self.snapshot_max
                else np.sort(self.snap_rng.choice(m, self.snapshot_max, replace=False))
            )
            snap = np.concatenate([pos[sel], sigma[sel, None]], axis=1)
            self.snaps.append(snap.astype(np.float16))


def _simulate(
    sc: Scenario, wind: WindLike, params: FieldParams, seed: int, progress: bool
) -> tuple[_Recorder, GridSpec]:
    """Run the scenario's filaments through ``wind`` for its duration, recording the frames."""
    rng = np.random.default_rng([seed, 0x9A5])  # filaments draw from their own stream of the seed
    model = FilamentModel(sc, wind, rng, params.sim)
    fp = sc.filaments
    dur = sc.duration_s
    grid = GridSpec.make(sc.size, params.conc_cell, levels_below(params.z_levels, sc.height))
    splat = GridSplatter(
        grid,
        model.hmap,
        model.res,
        fp.ppm_center,
        fp.sigma0,
        params.sim.cutoff_sigmas,
        params.sim.los_step,
    )
    rec = _Recorder(
        splat,
        np.arange(0.0, dur + 1e-9, params.conc_dt),
        np.arange(0.0, dur + 1e-9, params.snapshot_dt),
        params.floor_rel * fp.ppm_center,
        params.snapshot_max,
        np.random.default_rng([seed, 0x5A]),
    )
    bar = None
    if progress:
        bar = tqdm(
            total=int(round(dur / fp.dt)), desc=f"filaments {sc.name}", unit="step", leave=False
        )
    model.run(dur, rec.events, rec, progress=(lambda d: bar.update(1)) if bar is not None else None)
    if bar is not None:
        bar.close()
    return rec, grid


def _stored_wind(
    wind: WindLike, params: FieldParams, levels: tuple[float, ...]
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(times, u, v, w)`` of the stored wind, ``(Tw, nz, my, mx)``: frames every
    ``wind_store_dt`` at ``levels`` m, fluid-cell block average onto ``wind_store_cell``, rounded
    to ``wind_quantum``. A plain 2-D wind is the same at every level with w = 0."""
    cell, dt = params.wind_store_cell, params.wind_store_dt
    if isinstance(wind, LayeredWind):
        times, wu, wv, ww = wind.stored(cell, dt, levels)
    else:
        series = (
            wind
            if isinstance(wind, WindSeries)
            else WindSeries(wind.times, wind.u, wind.v, wind.cell)
        )
        st = series.resample(cell=cell, dt=dt)
        times = st.times
        wu = np.repeat(st.u[:, None].astype(np.float64), len(levels), axis=1)
        wv = np.repeat(st.v[:, None].astype(np.float64), len(levels), axis=1)
        ww = np.zeros_like(wu)
    if params.wind_quantum > 0:
        wu, wv, ww = (np.round(a / params.wind_quantum) * params.wind_quantum for a in (wu, wv, ww))
    return times, wu, wv, ww


def _meta(
    sc: Scenario, seed: int, params: FieldParams, wind_model: str, wind: WindLike
) -> dict[str, Any]:
    """The field's metadata, without its checksum."""
    fp = sc.filaments
    dur = sc.duration_s
    return {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "quadgsl_version": __version__,
        "scenario_name": sc.name,
        "scenario_toml": sc.to_toml(),
        "scenario_hash": sc.content_hash(),
        "seed": seed,
        "duration_s": dur,
        "steady_from_s": min(params.steady_from_s, 0.5 * dur),
        "wind_model": wind_model,
        "air": wind.describe() if isinstance(wind, LayeredWind) else None,
        "buoyancy": {
            "on": params.sim.buoyancy,
            "specific_gravity": gas(sc.source.gas).specific_gravity,
            "source_fraction": params.sim.source_fraction,
        },
        "build": {
            "wind_cell": params.wind_cell,
            "wind_dt": params.wind_dt,
            "conc_cell": params.conc_cell,
            "conc_dt": params.conc_dt,
            "wind_store_cell": params.wind_store_cell,
        },
        "units": {
            "conc": "ppm",
            "wind": "m/s",
            "length": "m",
            "time": "s",
            "fil": "[x, y, z, sigma] m",
        },
        "grids": {
            "conc_cell": params.conc_cell,
            "wind_store_cell": params.wind_store_cell,
            "wind_solver_cell": params.wind_cell,
            "z_levels": list(levels_below(params.z_levels, sc.height)),
            "wind_z_levels": list(levels_below(params.wind_z_levels, sc.height)),
            "conc_dt": params.conc_dt,
            "wind_dt": params.wind_store_dt,
            "snapshot_dt": params.snapshot_dt,
        },
        "filaments": {
            "ppm_center": fp.ppm_center,
            "sigma0": fp.sigma0,
            "gamma": fp.gamma,
            "noise": fp.noise,
            "variable_rate": fp.variable_rate,
            "dt": fp.dt,
            "release_rate": sc.source.release_rate,
        },
    }


def field_arrays(
    sc: Scenario,
    seed: int,
    wind: WindLike | None = None,
    params: FieldParams = DEFAULT_FIELD_PARAMS,
    progress: bool = True,
    wind_model: str | None = None,
) -> tuple[dict[str, npt.NDArray[Any]], dict[str, Any]]:
    """Simulate the scenario's plume: the field's ``(arrays, meta)`` (meta with its checksum).

    ``wind``: a WindSeries-like object covering ``[0, duration_s]``; None = solve it with
    :mod:`quadgsl.plume.wind` (``wind_model`` then names the solver). ``progress`` shows tqdm bars
    on stderr.
    """
    # a scenario whose TOML would not load back must not become a field
    parse_scenario(sc.to_toml(), f"scenario {sc.name!r}")
    check_build_budget(sc, params, solve_wind=wind is None)
    if wind is None:
        wind, wind_model = default_wind(sc, params, seed, progress)
    rec, grid = _simulate(sc, wind, params, seed, progress)
    wind_levels = levels_below(params.wind_z_levels, sc.height)
    wind_times, wu, wv, ww = _stored_wind(wind, params, wind_levels)
    my, mx = wu.shape[2:]
    wc = params.wind_store_cell
    snaps = rec.snaps
    offsets = np.zeros(len(snaps) + 1, dtype=np.int64)
    offsets[1:] = np.cumsum([len(s) for s in snaps])
    snap_times = np.arange(0.0, sc.duration_s + 1e-9, params.snapshot_dt)
    arrays: dict[str, npt.NDArray[Any]] = {
        "conc": rec.conc,
        "conc_times": np.arange(0.0, sc.duration_s + 1e-9, params.conc_dt).astype(np.float32),
        "conc_x": grid.xs.astype(np.float32),
        "conc_y": grid.ys.astype(np.float32),
        "conc_z": grid.zs.astype(np.float32),
        "wind_u": wu.astype(np.float16),
        "wind_v": wv.astype(np.float16),
        "wind_w": ww.astype(np.float16),
        "wind_times": wind_times.astype(np.float32),
        "wind_x": cell_centres(mx, wc).astype(np.float32),
        "wind_y": cell_centres(my, wc).astype(np.float32),
        "wind_z": np.asarray(wind_levels, dtype=np.float32),
        "fil": np.concatenate(snaps) if snaps else np.zeros((0, 4), np.float16),
        "fil_offsets": offsets,
        "fil_times": snap_times[: len(snaps)].astype(np.float32),
    }
    meta = _meta(sc, seed, params, wind_model or "given", wind)
    meta["sha256"] = checksum(arrays)
    return arrays, meta


__all__ = [
    "DEFAULT_FIELD_PARAMS",
    "FieldParams",
    "check_build_budget",
    "default_wind",
    "estimate_build",
    "field_arrays",
    "levels_below",
]
