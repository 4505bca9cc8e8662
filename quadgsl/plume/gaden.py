"""Import a GADEN scenario folder as a quadgsl scenario (TOML) and its precomputed field.

A GADEN scenario folder (MAPIRlab/gaden ``test_env/scenarios/NAME``) holds:

- ``cad_models/*.stl``: the walls, the obstacles and the outlets (doors, windows);
- ``params/preproc_params.yaml``: ``models`` (walls + obstacles), ``outlets_models``, ``cell_size``,
  ``empty_point_x/y/z`` (a point in free space), ``wind_files``;
- ``simulations/NAME.yaml``: ``source_x/y/z`` and the filament parameters (``sim_time``,
  ``time_step``, ``num_filaments_sec``, ``variable_rate``, ``ppm_filament_center``,
  ``filament_initial_std`` [cm], ``filament_growth_gamma`` [cm²/s], ``filament_noise_std`` [m],
  ``gas_type``, ``temperature``), possibly nested under ROS parameter tables and possibly given in
  ``params/gaden_params.yaml`` instead (values written as ``$(var ...)`` count as absent);
- ``wind_simulations/.../NAME_i.csv``: ParaView cell-centre exports of the OpenFOAM wind.

How the import maps it (every step in the scenario's own frame, shifted so that the SW corner of
the room is the origin):

1. All meshes are sliced by the horizontal plane at ``slice_height`` (default: the source height;
   a given height outside the walls' vertical extent is refused) and their cross-sections filled
   (cell centres inside, even-odd rule; meshes that are not watertight contribute the cells of
   their outline) on a ``resolution`` grid (default: GADEN's ``cell_size``) over the walls'
   bounding box.
2. Free space is the 4-connected region of non-blocked cells (outlets count as blocked, as in
   GADEN's occupancy grid) containing the empty point (else the source). The arena is that region's
   bounding box; every non-free cell inside it becomes an obstacle, stored in the TOML as
   axis-aligned boxes (a run-length decomposition of the mask, heights from the meshes' tops).
3. Every outlet mesh (door, window) is scanned over its own height and projected on the arena
   wall it is nearest to; the inlet and the outlet are chosen among them
   (:mod:`quadgsl.plume.gaden_openings`: the user's ``--inlet``/``--outlet``, else the CFD
   wind's flow through each opening, else width). Every opening is reported with its heights,
   its measured flow and its role.
4. Wind: the CSV series of the simulation (``wind_sim_path``) or of ``preproc_params.yaml``
   (``wind_files``) regridded at the slice height (:mod:`quadgsl.plume.cfd_wind`); frames are
   ``wind_dt`` apart (``wind_time_step`` from gaden_params.yaml, else 1 s) and looped to cover
   ``sim_time`` as GADEN loops them. The TOML's ``[wind]`` table names that series (``csv``,
   ``csv_dt``, ``csv_height``, ``csv_origin``), so ``quadgsl fields build`` of the TOML rebuilds the
   same flow; an all-zero series is warned about and recorded as ``source = "csv-zero"``. Without
   any CSV file the flow is solved between that inlet (at ``wind_speed``) and outlet, as a
   rebuild of the TOML solves it.
"""

from __future__ import annotations

import dataclasses
import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from quadgsl import QuadgslError
from quadgsl.plume.cfd_wind import CfdCheck, cfd_wind_label, read_scenario_csv
from quadgsl.plume.field import build_field
from quadgsl.plume.fieldbuild import DEFAULT_FIELD_PARAMS, check_build_budget
from quadgsl.plume.gaden_config import (
    GAS_IDS,
    GadenSimulation,
    as_number,
    cell_size,
    find_key,
    load_yaml,
    read_simulation,
)
from quadgsl.plume.gaden_geometry import (
    Arena,
    RoomSlice,
    footprint,
    free_arena,
    model_files,
    obstacle_boxes,
    rectangles,
    slice_room,
)
from quadgsl.plume.gaden_openings import Roles, assign_roles, csv_inflow, scan_openings
from quadgsl.plume.openfoam import series_files
from quadgsl.plume.windseries import WindSeries
from quadgsl.scenario import Box, FilamentParams, Scenario, Source, Wind, save_scenario
from quadgsl.scenario.limits import NAME_MAX

__all__ = [
    "GAS_IDS",
    "GadenImportParams",
    "GadenSimulation",
    "footprint",
    "import_gaden",
    "load_yaml",
    "read_simulation",
    "rectangles",
]


@dataclass(frozen=True)
class GadenImportParams:
    """Choices of the GADEN import (the CLI options of ``quadgsl import gaden``).

    ``inlet`` / ``outlet``: an opening's name (its STL file stem) or a wall side (the whole wall
    for the inlet; the widest opening on it for the outlet); None = from the CFD wind, else by
    width (:mod:`quadgsl.plume.gaden_openings`)."""

    resolution: float | None = None  # m: None = GADEN's cell_size (preproc_params), else 0.1 m
    slice_height: float | None = None  # m, GADEN's frame: cut plane; None = the source height
    inlet: str | None = None  # from the CFD wind, else by width, unless told
    outlet: str | None = None  # from the CFD wind, else by width, unless told
    wind_speed: float = 0.5  # m/s: inlet speed when solved (GADEN's YAML has none; demos ~0.5–1)
    fluctuation: float = 0.1  # relative inlet gustiness when solved (quadgsl's default)
    wind_dt: float | None = None  # s between CSV files; None = wind_time_step, else 1 s
    build_fields: bool = True  # run the plume field builder after writing the scenario


# --------------------------------------------------------------------------------------------------
# wind


def _wind_files(scenario_dir: Path, sim: GadenSimulation, preproc: dict[str, Any]) -> list[Path]:
    """The CSV series of the simulation's ``wind_sim_path``, else of ``wind_files`` in
    preproc_params.yaml, else the first series under ``wind_simulations/``; [] without any."""
    base = scenario_dir / "wind_simulations"
    prefixes = []
    if sim.wind_sim_path:
        prefixes.append(base / sim.wind_sim_path)
    wf = find_key(preproc, "wind_files")
    if isinstance(wf, str):
        wf = re.sub(r"\$\(var wind_sim_path\)", sim.wind_sim_path or "", wf)
        wf = re.sub(r"\$\([^)]*\)", "", wf)
        rel = wf.split("wind_simulations/", 1)[-1] if "wind_simulations/" in wf else wf
        if rel:
            prefixes.append(base / rel)
    for pre in prefixes:
        try:
            return series_files(pre)
        except QuadgslError:
            continue
    if base.is_dir():
        found = sorted(p for p in base.rglob("*_*.csv"))
        if found:
            return series_files(found[0].parent / found[0].name.rsplit("_", 1)[0])
    return []


# --------------------------------------------------------------------------------------------------
# the import


def _check_arguments(scenario_dir: str | Path, params: GadenImportParams) -> Path:
    sdir = Path(scenario_dir)
    if not sdir.is_dir():
        raise QuadgslError(f"{sdir}: GADEN scenario folder not found")
    for name, v in (("--resolution", params.resolution), ("--wind-dt", params.wind_dt)):
        if v is not None and not (v > 0 and math.isfinite(v)):
            raise QuadgslError(f"{name} must be a positive finite number, got {v}")
    if params.slice_height is not None and not math.isfinite(params.slice_height):
        raise QuadgslError(f"--slice-height must be a finite number, got {params.slice_height}")
    return sdir


def _wind_dt(sdir: Path, params: GadenImportParams) -> float:
    """Seconds between CSV files: ``params.wind_dt``, else wind_time_step, else 1 s."""
    if params.wind_dt is not None:
        return float(params.wind_dt)
    gp = sdir / "params" / "gaden_params.yaml"
    v = find_key(load_yaml(gp), "wind_time_step") if gp.is_file() else None
    dt = as_number(gp, "wind_time_step", v) if v is not None else 1.0
    if not dt > 0:
        raise QuadgslError(f"{gp}: wind_time_step: must be positive, got {v!r}")
    return dt


def _free_point(
    preproc: dict[str, Any], preproc_path: Path, sim: GadenSimulation, sdir: Path
) -> tuple[tuple[float, float], Path]:
    """GADEN's flood-fill seed ``empty_point_x/y`` (else the source) and the file that set it."""
    ex, ey = find_key(preproc, "empty_point_x"), find_key(preproc, "empty_point_y")
    if ex is not None and ey is not None:
        return (
            as_number(preproc_path, "empty_point_x", ex),
            as_number(preproc_path, "empty_point_y", ey),
        ), preproc_path
    return (sim.source[0], sim.source[1]), preproc_path if ex is not None else sdir


def _scenario(
    name: str,
    label: str,
    sim: GadenSimulation,
    params: GadenImportParams,
    room: RoomSlice,
    arena: Arena,
    boxes: list[Box],
    roles: Roles,
    wind: Wind,
    seed: int,
) -> Scenario:
    """The quadgsl scenario of the import, in the arena's frame."""
    lx, ly = arena.size
    origin = arena.origin
    source = (sim.source[0] - origin[0], sim.source[1] - origin[1], sim.source[2] - room.floor)
    return Scenario(
        name=name,
        size=(round(lx, 6), round(ly, 6)),
        inlet=roles.inlet,
        outlet=roles.outlet,
        source=Source(
            round(source[0], 6),
            round(source[1], 6),
            round(source[2], 6),
            release_rate=sim.num_filaments_sec,
            gas=sim.gas,
        ),
        height=round(arena.height, 6),
        obstacles=tuple(boxes),
        wind=wind,
        filaments=FilamentParams(
            ppm_center=sim.ppm_filament_center,
            sigma0=sim.filament_initial_std,
            gamma=sim.filament_growth_gamma,
            noise=sim.filament_noise_std,
            variable_rate=sim.variable_rate,
            dt=sim.time_step,
        ),
        duration_s=sim.sim_time,
        seed=int(seed),
        description=(f"imported from GADEN {label} (slice z = {room.z:g} m, cell {room.cell:g} m)"),
    )


def _wind_table(
    files: list[Path], wdt: float, room: RoomSlice, arena: Arena, params: GadenImportParams
) -> Wind:
    """The TOML's ``[wind]``: the CSV series (so a rebuild reads it again), else the solver's."""
    if not files:
        return Wind(params.wind_speed, params.fluctuation)
    prefix = files[0].parent / files[0].name.rsplit("_", 1)[0]
    return Wind(
        params.wind_speed,
        params.fluctuation,
        source="csv",
        csv=str(prefix.resolve()),
        csv_dt=wdt,
        csv_height=round(room.z - room.floor, 6),
        csv_origin=(round(arena.origin[0], 6), round(arena.origin[1], 6), round(room.floor, 6)),
    )


def _summary(
    toml_path: Path,
    scenario: Scenario,
    room: RoomSlice,
    arena: Arena,
    roles: Roles,
    files: list[Path],
    check: CfdCheck | None,
    sim: GadenSimulation,
) -> dict[str, Any]:
    modelled = ("inlet", "outlet")
    return {
        "scenario": str(toml_path),
        "fields": None,
        "name": scenario.name,
        "size": [scenario.size[0], scenario.size[1]],
        "origin_in_gaden": [arena.origin[0], arena.origin[1], room.floor],
        "slice_height": room.z,
        "cell": room.cell,
        "obstacles": len(scenario.obstacles),
        "outlet": dataclasses.asdict(roles.outlet)
        | {"stl": str(roles.outlet_stl) if roles.outlet_stl else None},
        "inlet": dataclasses.asdict(roles.inlet) | {"chosen_by": roles.chosen_by},
        "openings": [go.as_dict() for go in roles.openings],
        "wind": scenario.wind.kind,
        "wind_files": len(files),
        "wind_check": check.as_dict() if check is not None else None,
        "ignored_outlets": [go.name for go in roles.openings if go.role not in modelled],
        "gas": sim.gas,
        "defaulted": list(sim.defaulted),
        "ignored": ["temperature"] if sim.temperature is not None else [],
        "warnings": list(check.warnings) if check is not None else [],
    }


def _write_field(
    scenario: Scenario,
    path: Path,
    ws: WindSeries | None,
    label: str | None,
    cell: float,
    seed: int,
    progress: bool,
) -> None:
    """Build the plume field of ``scenario`` into ``path``: in the CSV wind ``ws``, else in the
    wind the field builder solves between its inlet and outlet (as a rebuild of the TOML does)."""
    fp = dataclasses.replace(DEFAULT_FIELD_PARAMS, wind_cell=float(cell))
    check_build_budget(scenario, fp, solve_wind=ws is None)
    wind: Any = (
        ws  # a WindSeries (read-only members; build_field's WindLike declares them settable)
    )
    build_field(
        scenario, out_path=path, seed=seed, wind=wind, params=fp, progress=progress,
        wind_model=label,
    )  # fmt: skip


def import_gaden(
    scenario_dir: str | Path,
    simulation: str,
    out_dir: str | Path,
    params: GadenImportParams = GadenImportParams(),
    seed: int = 0,
    progress: bool = True,
) -> dict[str, Any]:
    """Convert a GADEN scenario folder and one of its simulations into ``out_dir/NAME.toml`` and
    (with ``params.build_fields``) the field ``out_dir/NAME.npz``. Returns a summary dict
    ``{"scenario", "fields", "name", "size", "obstacles", "outlet", "inlet", "openings", "wind",
    "wind_check", "warnings", ...}``."""
    sdir = _check_arguments(scenario_dir, params)
    sim = read_simulation(sdir, simulation)
    preproc_path = sdir / "params" / "preproc_params.yaml"
    preproc = load_yaml(preproc_path) if preproc_path.is_file() else {}
    gaden_cell = cell_size(preproc, preproc_path)
    cell = params.resolution or gaden_cell or 0.1
    model_paths, outlet_paths = model_files(sdir, preproc, preproc_path)
    z_wanted = params.slice_height if params.slice_height is not None else sim.source[2]
    room = slice_room(
        model_paths, outlet_paths, z_wanted, float(cell), strict=params.slice_height is not None
    )
    arena = free_arena(room, *_free_point(preproc, preproc_path, sim, sdir))
    boxes = obstacle_boxes(arena)
    openings = scan_openings(outlet_paths, room, arena)
    if not openings:
        raise QuadgslError(
            f"{', '.join(str(p) for p in outlet_paths)}: no outlet reaches the walls of the free "
            f"space found at z = {room.z:g} m"
        )
    files = _wind_files(sdir, sim, preproc)
    flows = csv_inflow(files, openings, arena, room.floor)
    openings = [dataclasses.replace(go, inflow=f) for go, f in zip(openings, flows)]
    src = (sim.source[0] - arena.origin[0], sim.source[1] - arena.origin[1])
    roles = assign_roles(openings, params.inlet, params.outlet, arena.size, src)
    name = re.sub(r"[^A-Za-z0-9_.-]+", "_", f"{sdir.name}_{simulation}").lstrip(".")[:NAME_MAX]
    wind = _wind_table(files, _wind_dt(sdir, params) if files else 1.0, room, arena, params)
    label = f"{sdir.name}/{simulation}"
    scenario = _scenario(name, label, sim, params, room, arena, boxes, roles, wind, seed)
    ws, check, model = None, None, None
    if files:
        assert wind.csv_dt is not None and wind.csv_origin is not None
        ws, check = read_scenario_csv(
            files, scenario, float(cell), wind.csv_dt, wind.csv_height, wind.csv_origin
        )
        scenario = dataclasses.replace(
            scenario, wind=dataclasses.replace(wind, source=check.source)
        )
        model = cfd_wind_label(str(wind.csv), len(files), wind.csv_height, check)
    out = Path(out_dir)
    toml_path = save_scenario(scenario, out / f"{name}.toml")
    summary = _summary(toml_path, scenario, room, arena, roles, files, check, sim)
    if not files and summary["ignored_outlets"]:
        msg = (
            f"{sdir}: the solved wind models the inlet and the outlet only; openings "
            f"{', '.join(summary['ignored_outlets'])} stay closed (give a CFD wind, or choose "
            "with --inlet/--outlet)"
        )
        warnings.warn(msg, UserWarning, stacklevel=2)
        summary["warnings"].append(msg)
    if params.build_fields:
        field_path = out / f"{name}.npz"
        _write_field(scenario, field_path, ws, model, float(cell), seed, progress)
        summary["fields"] = str(field_path)
    return summary
