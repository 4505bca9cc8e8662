"""Bring-your-own CFD wind: a scenario's wind read from ParaView cell-centre CSVs, and its checks.

A scenario whose ``[wind]`` table names a CSV series (``csv``, ``csv_dt``, ``csv_height``,
``csv_origin``; see :class:`quadgsl.scenario.Wind`) is built in that wind instead of a solved
one: :func:`scenario_csv_wind` regrids the series on the arena (``cell`` m cells, the arena's SW
corner at ``csv_origin`` of the CSV frame), zeroes it inside the obstacles standing above the cut
height and loops it to cover the scenario's duration (GADEN loops its wind the same way).

Two checks come with it (:func:`check_cfd_wind`):

- **still air**: a series whose every value is zero gives a plume that only grows around the
  source; it is reported (``source = "csv-zero"``) and warned about;
- **flow in obstacles**: the CFD case and the scenario should agree on where the obstacles are.
  :func:`obstacle_flux` is the share of the wind's speed (summed over cells and frames) that falls
  in the scenario's obstacle cells before they are zeroed; above :data:`OBSTACLE_FLUX_WARN`
  (5 %) the two geometries disagree (a shifted origin, a missing or extra obstacle) and a warning
  names the figure.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl import QuadgslError
from quadgsl.plume.openfoam import read_openfoam_series, series_files
from quadgsl.plume.wind import scenario_obstacle_mask
from quadgsl.plume.windseries import WindSeries
from quadgsl.scenario import Scenario

#: Share of the CFD wind's speed inside the scenario's obstacle cells above which a warning is
#: given. A CFD mesh that matches the scenario has no cells in its obstacles, so only regridding
#: spills speed into them: about one cell's width of the obstacles' edges, a few per cent.
OBSTACLE_FLUX_WARN = 0.05

#: Below this speed (m/s) everywhere and at all times a CSV series counts as still air.
STILL_SPEED = 1e-6


def loop_to(ws: WindSeries, duration: float) -> WindSeries:
    """Repeat the frames cyclically so that the series covers ``[0, duration]`` s (GADEN loops
    its wind); a single frame becomes a steady wind."""
    T = len(ws.times)
    if ws.times[-1] >= duration:
        return ws
    if T == 1:
        return WindSeries(
            np.array([0.0, duration]),
            np.repeat(ws.u, 2, 0),
            np.repeat(ws.v, 2, 0),
            ws.cell,
            ws.origin,
            ws.mask,
        )
    dt = float(ws.times[1] - ws.times[0])
    n = int(math.ceil(duration / dt)) + 1
    idx = np.arange(n) % T
    return WindSeries(dt * np.arange(n), ws.u[idx], ws.v[idx], ws.cell, ws.origin, ws.mask)


def is_still(ws: WindSeries) -> bool:
    """True when every wind value of the series is below :data:`STILL_SPEED`."""
    return bool(np.abs(ws.u).max(initial=0.0) < STILL_SPEED) and bool(
        np.abs(ws.v).max(initial=0.0) < STILL_SPEED
    )


def obstacle_flux(ws: WindSeries, solid: np.ndarray) -> float:
    """Share (0..1) of the series' speed, summed over cells and frames, that lies in the ``solid``
    cells ``(ny, nx)`` (0 for still air)."""
    speed = np.hypot(ws.u.astype(np.float64), ws.v.astype(np.float64)).sum(axis=0)
    total = float(speed.sum())
    return float(speed[solid].sum()) / total if total > 0 else 0.0


def blocking_mask(sc: Scenario, cell: float, height: float | None) -> np.ndarray:
    """Obstacle cells ``(ny, nx)`` at ``cell`` m of the obstacles standing above ``height`` m
    (every obstacle when None)."""
    if height is not None:
        sc = dataclasses.replace(sc, obstacles=tuple(b for b in sc.obstacles if b.sz > height))
    return scenario_obstacle_mask(sc, cell)


@dataclasses.dataclass(frozen=True)
class CfdCheck:
    """What :func:`check_cfd_wind` found: ``source`` "csv" or "csv-zero"; ``obstacle_flux``
    (0..1, see :func:`obstacle_flux`); ``warnings`` the messages given."""

    source: str
    obstacle_flux: float
    warnings: tuple[str, ...]

    def as_dict(self) -> dict[str, Any]:
        return {
            "source": self.source,
            "obstacle_flux": round(self.obstacle_flux, 4),
            "warnings": list(self.warnings),
        }


def check_cfd_wind(ws: WindSeries, solid: np.ndarray, where: str) -> CfdCheck:
    """Check a CFD series against the scenario's obstacle cells ``solid``; each problem is also a
    :class:`UserWarning` naming ``where``."""
    msgs = []
    still = is_still(ws)
    if still:
        msgs.append(
            f"{where}: every wind value is zero: the gas will only spread around the source "
            "(recorded as wind source 'csv-zero')"
        )
    flux = obstacle_flux(ws, solid)
    if flux > OBSTACLE_FLUX_WARN:
        msgs.append(
            f"{where}: {100 * flux:.1f} % of the CFD wind lies inside the scenario's obstacles "
            f"(above {100 * OBSTACLE_FLUX_WARN:g} %): do the CFD geometry and origin match?"
        )
    for m in msgs:
        warnings.warn(m, UserWarning, stacklevel=3)
    return CfdCheck("csv-zero" if still else "csv", flux, tuple(msgs))


def read_scenario_csv(
    files: list[Path],
    sc: Scenario,
    cell: float,
    dt: float,
    height: float | None,
    origin: tuple[float, float, float],
) -> tuple[WindSeries, CfdCheck]:
    """The CSV series ``files`` regridded on ``sc``'s arena (``cell`` m; ``origin``: the CSV-frame
    point of the arena's SW corner on the floor) cut at ``height`` m above the floor, zero in the
    obstacles above ``height`` and in the cells without CFD data, looped to ``sc.duration_s``; and
    its :class:`CfdCheck`."""
    z = None if height is None else height + origin[2]
    ws = read_openfoam_series(
        files, cell=cell, dt=dt, height=z, origin=(origin[0], origin[1]), size=sc.size
    )
    solid = blocking_mask(sc, cell, height)
    if solid.shape != ws.shape:
        raise QuadgslError(
            f"{files[0]}: wind grid {ws.shape} does not match the arena's {solid.shape} "
            f"at cell {cell:g} m"
        )
    check = check_cfd_wind(ws, solid, str(files[0].parent / files[0].name.rsplit("_", 1)[0]))
    mask = ws.mask | solid
    ws = WindSeries(
        ws.times, np.where(mask, 0, ws.u), np.where(mask, 0, ws.v), cell, (0.0, 0.0), mask
    )
    return loop_to(ws, sc.duration_s), check


def scenario_csv_wind(sc: Scenario, cell: float) -> tuple[WindSeries, CfdCheck]:
    """The wind of a scenario whose ``[wind]`` names a CSV series (a QuadgslError otherwise)."""
    w = sc.wind
    if w.csv is None or w.csv_dt is None:
        raise QuadgslError(f"scenario {sc.name}: wind.csv is not set (the wind is solved)")
    files = series_files(w.csv)
    origin = w.csv_origin if w.csv_origin is not None else (0.0, 0.0, 0.0)
    return read_scenario_csv(files, sc, cell, w.csv_dt, w.csv_height, origin)


def cfd_wind_label(prefix: str, n_files: int, height: float | None, check: CfdCheck) -> str:
    """The field's ``wind_model`` text of a CSV wind: what was given, not solved."""
    z = "all points" if height is None else f"cut at {height:g} m above the floor"
    still = ", all zero: still air" if check.source == "csv-zero" else ""
    return f"given: CFD CSV series {Path(prefix).name} ({n_files} files, {z}{still})"


@dataclasses.dataclass(frozen=True)
class CsvSpec:
    """A CSV series given to ``quadgsl fields build``: ``pattern`` (prefix, folder or file),
    ``dt`` s between files, ``height`` m above the floor (None: all points), ``origin`` the
    CSV-frame point of the arena's SW corner on the floor."""

    pattern: str
    dt: float
    height: float | None = None
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)


def build_wind(
    sc: Scenario, cell: float, spec: CsvSpec | None = None
) -> tuple[WindSeries | None, str | None, CfdCheck | None]:
    """``(wind, wind_model, check)`` for building ``sc``'s field at ``cell`` m: the series
    ``spec`` when given, else the scenario's own ``wind.csv``, else ``(None, None, None)`` (the
    builder solves the wind)."""
    if spec is None and sc.wind.csv is None:
        return None, None, None
    if spec is None:
        ws, check = scenario_csv_wind(sc, cell)
        n = len(series_files(str(sc.wind.csv)))
        return ws, cfd_wind_label(str(sc.wind.csv), n, sc.wind.csv_height, check), check
    if spec.height is not None and not 0.0 <= spec.height <= sc.height:
        raise QuadgslError(
            f"--slice-height {spec.height:g} m is outside the scenario's 0..{sc.height:g} m"
        )
    files = series_files(spec.pattern)
    ws, check = read_scenario_csv(files, sc, cell, spec.dt, spec.height, spec.origin)
    return ws, cfd_wind_label(spec.pattern, len(files), spec.height, check), check


__all__ = [
    "OBSTACLE_FLUX_WARN",
    "STILL_SPEED",
    "CfdCheck",
    "CsvSpec",
    "blocking_mask",
    "build_wind",
    "cfd_wind_label",
    "check_cfd_wind",
    "is_still",
    "loop_to",
    "obstacle_flux",
    "read_scenario_csv",
    "scenario_csv_wind",
]
