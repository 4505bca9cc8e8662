"""A mission's inputs, validated before any physics: scenario, plume field, navigation grid, start,
policy and the terrain the robot walks on (:func:`prepare_mission` → :class:`MissionSetup`).

The navigation grid fits the robot's footprint radius
(:attr:`quadgsl.robot.params.RobotParams.footprint_radius`): with ``MissionConfig.nav_grid =
"clearance"`` a cell is free where the footprint fits somewhere in it, the robot walks to that
point (:meth:`MissionSetup.waypoint`) and moves keep the clearance
(:mod:`quadgsl.terrain.navgrid`); with ``"dilate"`` a cell is blocked where the dilated obstacles
touch it. The mission and the body environment share it (:func:`load_navigation`).
"""

from __future__ import annotations

import hashlib
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from quadgsl import QuadgslError
from quadgsl.plume.field import Field, load_field
from quadgsl.robot.params import RobotParams
from quadgsl.scenario import Scenario, TerrainParams, load_scenario
from quadgsl.search.astar import astar, goal_cells
from quadgsl.search.maps import GridMaps, free_headings, load_maps
from quadgsl.search.policies import make_policy
from quadgsl.search.sensing import check_sensing, gas_sensor_kind, sensed_params
from quadgsl.search.synthetic import SyntheticField, SyntheticScenario
from quadgsl.sim.mission_cells import cell_centre, cell_of
from quadgsl.sim.mission_config import MissionConfig
from quadgsl.terrain import heightfield as hf
from quadgsl.terrain.placed import PlacedMesh
from quadgsl.terrain.spec import TerrainSpec

#: The scenarios a mission accepts: a loaded scenario file or a synthetic test scenario.
MissionScenario = Scenario | SyntheticScenario
#: The plume fields a mission samples: a built field or a synthetic test field.
MissionField = Field | SyntheticField


class HeadingPolicy(Protocol):
    """A deployment policy (:class:`quadgsl.search.policies.RobotPolicy`): ``reset`` with the known
    occupancy ``(ny, nx)`` bool, the cell size (m) and a generator; ``act`` with the reading
    recorded at a cell (its centre ``(2,)`` m, time s since launch, ppm above background, world
    wind ``(2,)`` m/s) returns a heading 0..7."""

    def reset(
        self, occupancy: np.ndarray, cell: float = ..., rng: np.random.Generator | None = ...
    ) -> None: ...

    def act(
        self, position: np.ndarray, t: float, concentration: float, wind: np.ndarray
    ) -> int: ...


@dataclass
class MissionSetup:
    """Validated inputs of a mission (see :func:`prepare_mission`).

    ``occupancy (ny, nx)`` bool: the navigation grid dilated by the footprint; ``source_cell``,
    ``start_cell`` as ``(iy, ix)``; ``start_xy (2,)`` m (the start cell's centre); ``shortest_m``:
    A* length from the start cell to the goal (the overhead-rate denominator)."""

    scenario: MissionScenario
    field: MissionField
    maps: GridMaps
    occupancy: np.ndarray
    source_cell: tuple[int, int]
    start_name: str
    start_cell: tuple[int, int]
    start_xy: np.ndarray
    policy_spec: str
    policy: HeadingPolicy
    shortest_m: float
    cfg: MissionConfig
    robot_params: RobotParams

    def waypoint(self, c: tuple[int, int]) -> np.ndarray:
        """World ``(x, y)`` (m) the robot walks to in cell ``c = (iy, ix)``, shape ``(2,)``: the
        cell centre, or with a clearance grid a point of the cell where the robot fits."""
        return self.maps.waypoint(c)

    def move_allowed(self, c: tuple[int, int], heading: int) -> bool:
        """True when heading ``heading`` from cell ``c`` leads to a free cell on the map by a move
        that keeps the robot's clearance."""
        return bool(free_headings(self.occupancy, c, self.maps.moves)[heading])


def parse_start(
    start: str | tuple[float, float], scenario: MissionScenario
) -> tuple[str, tuple[float, float]]:
    """A start given as ``"X,Y"`` (m) or a scenario's named start → ``(label, (x, y))``."""
    if isinstance(start, str):
        starts = dict(getattr(scenario, "starts", {}) or {})
        if start in starts:
            x, y = starts[start]
            return start, (float(x), float(y))
        parts = start.split(",")
        try:
            if len(parts) != 2:
                raise ValueError
            x, y = float(parts[0]), float(parts[1])
        except ValueError:
            names = ", ".join(sorted(starts)) or "none"
            raise QuadgslError(
                f"--start {start!r}: expected X,Y in metres or a named start of scenario "
                f"{scenario.name!r} (named starts: {names})"
            ) from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise QuadgslError(f"--start {start!r}: coordinates must be finite")
        return f"{x:g},{y:g}", (x, y)
    x, y = (float(v) for v in start)
    return f"{x:g},{y:g}", (x, y)


def check_start_cell(
    xy: tuple[float, float], occupancy: np.ndarray, cell: float, label: str, scenario_name: str
) -> tuple[int, int]:
    """The free grid cell holding ``xy``; a :class:`QuadgslError` when it is off the map or blocked
    (no room for the robot's footprint in it on the navigation grid)."""
    ny, nx = occupancy.shape
    x, y = xy
    if not (0.0 <= x < nx * cell and 0.0 <= y < ny * cell):
        raise QuadgslError(
            f"start {label} = ({x:g}, {y:g}) m is outside the map of scenario {scenario_name!r} "
            f"({nx * cell:g} m x {ny * cell:g} m)"
        )
    c = cell_of(np.array([x, y]), cell)
    if occupancy[c]:
        raise QuadgslError(
            f"start {label} = ({x:g}, {y:g}) m lies in an obstacle of scenario {scenario_name!r} "
            f"(cell (iy, ix) = {c} has no room for the robot's footprint on the navigation grid)"
        )
    return c


def load_scenario_and_field(spec: str) -> tuple[Scenario, Field]:
    """``(scenario, field)`` of a scenario name or TOML/field path; a :class:`QuadgslError` when the
    scenario has no plume field (build one with ``quadgsl fields``)."""
    p = Path(spec)
    if p.suffix == ".npz":  # a field file: it carries its scenario
        fld = _load_field_or_fail(load_field, spec, spec)
        return fld.scenario, fld
    scenario = load_scenario(spec)
    # a scenario file's field is FILE.npz beside it (built from that file)
    target = str(p.with_suffix(".npz")) if p.suffix == ".toml" else scenario.name
    if p.suffix == ".toml" and not Path(target).is_file():
        raise QuadgslError(
            f"scenario {spec!r} has no plume field: no {target}; build it with "
            f"`quadgsl fields build {spec} --out {target}`"
        )
    fld = _load_field_or_fail(load_field, target, spec)
    fld.check_scenario(scenario)
    return scenario, fld


def _load_field_or_fail(load: Callable[[str], Field], target: str, spec: str) -> Field:
    try:
        return load(target)
    except QuadgslError as exc:
        raise QuadgslError(
            f"scenario {spec!r} has no usable plume field ({exc}); build one with `quadgsl fields`"
        ) from None
    except FileNotFoundError as exc:
        raise QuadgslError(
            f"scenario {spec!r} has no plume field ({exc}); build one with `quadgsl fields`"
        ) from None


#: The navigation grids of :attr:`MissionConfig.nav_grid`.
NAV_GRIDS = ("clearance", "dilate")


def check_nav_grid(nav_grid: str) -> bool:
    """True for ``"clearance"``, False for ``"dilate"``; a QuadgslError naming anything else."""
    if nav_grid not in NAV_GRIDS:
        raise QuadgslError(f"nav_grid must be one of {'|'.join(NAV_GRIDS)}, got {nav_grid!r}")
    return nav_grid == "clearance"


def grid_maps(
    fld: MissionField, cell: float, dilate_radius: float, nav_grid: str = "clearance"
) -> GridMaps:
    """:meth:`quadgsl.search.maps.GridMaps.from_field` for a robot of footprint radius
    ``dilate_radius`` (m) on the ``nav_grid`` grid (its loop start is the field's own
    ``steady_from_s``, so the grid maps, the field and the mission fold time alike)."""
    return GridMaps.from_field(
        fld, cell=cell, dilate_radius=dilate_radius, clearance=check_nav_grid(nav_grid)
    )


#: The last scenario loaded by name: ``{(spec, cell, radius, nav_grid): (scenario, field, maps)}``.
_LOADED: dict[tuple[str, float, float, str], tuple[Scenario, Field, GridMaps]] = {}


def load_navigation(
    scenario: str, cell: float, dilate_radius: float, nav_grid: str = "clearance"
) -> tuple[Scenario, Field, GridMaps]:
    """``(scenario, field, GridMaps)`` of a scenario name / path on the ``nav_grid`` grid
    (:data:`NAV_GRIDS`) of a robot of footprint radius ``dilate_radius`` (m); the last one loaded
    is kept in memory (a campaign prepares many episodes of one scenario per process) and the
    gridded maps are cached on disk by the search area."""
    key = (scenario, cell, dilate_radius, nav_grid)
    if key not in _LOADED:
        clearance = check_nav_grid(nav_grid)
        scen, fld = load_scenario_and_field(scenario)
        target = fld.path if getattr(fld, "path", None) else scenario
        _LOADED.clear()
        _LOADED[key] = (scen, fld, load_maps(str(target), cell, dilate_radius, clearance))
    return _LOADED[key]


def make_mission_policy(spec: str, cfg: MissionConfig) -> HeadingPolicy:
    """The deployment policy (``quadgsl.search.policies.make_policy``), its window checked
    against ``cfg.window``."""
    pol = make_policy(spec)
    window = getattr(getattr(pol, "obs_cfg", None), "window", None)
    if cfg.window is not None and window is not None and window != cfg.window:
        raise QuadgslError(
            f"policy {spec!r} was trained on a {window}x{window} observation window; this mission "
            f"expects {cfg.window}x{cfg.window} (MissionConfig.window)"
        )
    return pol


def prepare_mission(
    scenario: str | MissionScenario,
    policy: str,
    start: str | tuple[float, float],
    cfg: MissionConfig | None = None,
    robot_params: RobotParams | None = None,
    field: MissionField | None = None,
) -> MissionSetup:
    """Validate every input of a mission and build what the loop needs; raises
    :class:`QuadgslError` (before any physics) for a start off the map or in an obstacle, a policy
    whose observation window does not fit, or a scenario without a field.

    ``scenario``: a name / path (its field is loaded) or a scenario object together with ``field``
    (e.g. a :class:`quadgsl.search.synthetic.SyntheticField`); ``cfg`` default
    ``MissionConfig()``, ``robot_params`` default ``RobotParams()``."""
    cfg = MissionConfig() if cfg is None else cfg
    params = robot_params or RobotParams()
    pol = make_mission_policy(policy, cfg)  # first: a bad policy fails before the field is read
    scen: MissionScenario
    fld: MissionField
    if isinstance(scenario, str):
        scen, fld, maps = load_navigation(scenario, cfg.cell, params.footprint_radius, cfg.nav_grid)
    else:
        if field is None:
            raise QuadgslError("prepare_mission: a scenario object needs its field")
        scen, fld = scenario, field
        maps = grid_maps(fld, cfg.cell, params.footprint_radius, cfg.nav_grid)
    sense_as_robot(pol, scen, maps, cfg)
    occ = maps.occupancy
    label, xy = parse_start(start, scen)
    start_cell = check_start_cell(xy, occ, cfg.cell, label, scen.name)
    shortest = astar(occ, start_cell, goal_cells(occ, maps.source_cell), maps.moves) * cfg.cell
    if not math.isfinite(shortest):
        raise QuadgslError(
            f"start {label} of scenario {scen.name!r}: the source cannot be reached on the "
            f"navigation grid ({cfg.nav_grid} grid of a {params.footprint_radius:.2f} m footprint)"
        )
    sy, sx = maps.source_cell
    return MissionSetup(
        scenario=scen,
        field=fld,
        maps=maps,
        occupancy=occ,
        source_cell=(sy, sx),
        start_name=label,
        start_cell=start_cell,
        start_xy=maps.waypoint(start_cell),
        policy_spec=policy,
        policy=pol,
        shortest_m=float(shortest),
        cfg=cfg,
        robot_params=params,
    )


def sense_as_robot(
    policy: HeadingPolicy, scenario: MissionScenario, maps: GridMaps, cfg: MissionConfig
) -> None:
    """With ``cfg.sensing == "robot"``, give a baseline policy the constants the grid
    environment gives it under robot sensing (:func:`quadgsl.search.sensing.sensed_params`):
    the detection threshold of the scenario's gas sensor for the grid's move and reading times
    (``cell / speed`` and ``reading_radius / speed``) and infotaxis's plume model from the
    scenario's filaments and the map's wind. A window policy, or ``"ideal"``, is left as is."""
    check_sensing(cfg.sensing, "mission.sensing")
    params = getattr(policy, "baseline_params", None)
    if cfg.sensing != "robot" or params is None:
        return
    source = getattr(scenario, "source", None)
    kind = gas_sensor_kind(str(getattr(source, "gas", "ethanol")))
    move = cfg.cell / cfg.speed
    policy.baseline_params = sensed_params(  # type: ignore[attr-defined]
        params,
        kind,
        (move, move * math.sqrt(2)),
        cfg.reading_radius / cfg.speed,
        maps,
        getattr(scenario, "filaments", None),
    )


#: Height (m) of obstacle blocks of a scenario object that does not say (synthetic test scenarios).
DEFAULT_BLOCK_HEIGHT = 0.6


def terrain_for_scenario(
    scenario: MissionScenario, cache: str | Path | None = None, rough_default: bool = False
) -> TerrainSpec:
    """The :class:`~quadgsl.terrain.spec.TerrainSpec` of a scenario: its size, its obstacle blocks
    (with their heights), its STL meshes (:class:`~quadgsl.terrain.placed.PlacedMesh`: their top
    surface, as the occupancy grid sees them) and its rough ground. A scenario's
    ``terrain.region = (x0, y0, x1, y1)`` restricts the bumps to that rectangle (flat elsewhere,
    with a one-bump-spacing cosine taper at the edges). ``rough_default``: a scenario without
    ``[terrain]`` gets the :class:`quadgsl.scenario.TerrainParams` defaults (bumps everywhere).
    The masked heights are written once to a heightfield file in ``cache`` (default
    ``$QUADGSL_CACHE`` or ``~/.cache/quadgsl``) keyed by the terrain parameters."""
    boxes = np.asarray(scenario.boxes_array(), dtype=float).reshape(-1, 5)
    heights = (
        np.asarray(scenario.box_heights(), dtype=float)
        if isinstance(scenario, Scenario)
        else np.full(len(boxes), DEFAULT_BLOCK_HEIGHT)
    )
    size = (float(scenario.size[0]), float(scenario.size[1]))
    tp: TerrainParams | None = getattr(scenario, "terrain", None)
    if tp is None and rough_default:
        tp = TerrainParams()
    box_rows = tuple(map(tuple, boxes))
    box_heights = tuple(heights)
    meshes = tuple(
        PlacedMesh(m.path, size, m.offset, m.scale) for m in getattr(scenario, "meshes", ())
    )
    if tp is None or tp.kind != "rough":
        return TerrainSpec(
            kind="flat", size=size, boxes=box_rows, box_heights=box_heights, meshes=meshes
        )
    spec = TerrainSpec(
        kind="rough",
        bump_height=tp.bump_height,
        bump_spacing=tp.bump_spacing,
        seed=tp.seed,
        size=size,
        boxes=box_rows,
        box_heights=box_heights,
        meshes=meshes,
    )
    if tp.region is None:
        return spec
    key = hashlib.sha1(
        repr((size, tp.bump_height, tp.bump_spacing, tp.seed, tp.region, spec.resolution)).encode()
    ).hexdigest()[:16]
    root = (
        Path(cache)
        if cache is not None
        else Path(os.environ.get("QUADGSL_CACHE", Path.home() / ".cache" / "quadgsl"))
    )
    path = root / "terrain" / f"{getattr(scenario, 'name', 'scenario')}-{key}.npz"
    if not path.exists():
        _save_regional_heights(path, spec, tp)
    return spec.with_values(heightfield_file=str(path))


def _save_regional_heights(path: Path, spec: TerrainSpec, tp: TerrainParams) -> None:
    """Write ``spec``'s bumps masked to ``tp.region`` (cosine taper of ``tp.bump_spacing`` m at an
    edge inside the map) as a heightfield file."""
    assert tp.region is not None
    x0, y0, x1, y1 = (float(v) for v in tp.region)
    size = spec.size
    h = np.array(spec.heights(), dtype=np.float64)
    rx, ry = spec.sample_spacing()
    xs = np.arange(h.shape[1]) * rx
    ys = np.arange(h.shape[0]) * ry
    taper = tp.bump_spacing

    def ramp(v: np.ndarray, lo: float, hi: float, end: float) -> np.ndarray:
        """0 outside [lo, hi], 1 inside, cosine over ``taper`` m at an edge not on the map's."""
        w_lo = np.ones_like(v) if lo <= 0.0 else np.clip((v - lo) / taper, 0.0, 1.0)
        w_hi = np.ones_like(v) if hi >= end else np.clip((hi - v) / taper, 0.0, 1.0)
        w = np.where((v >= lo) & (v <= hi), np.minimum(w_lo, w_hi), 0.0)
        return 0.5 - 0.5 * np.cos(np.pi * w)

    h = h * ramp(ys, y0, y1, size[1])[:, None] * ramp(xs, x0, x1, size[0])[None, :]
    hf.save_heightfield(path, h.astype(np.float32), spec.resolution)


def reset_policy(policy: HeadingPolicy, rng: np.random.Generator, setup: MissionSetup) -> None:
    """Start an episode: the known occupancy (and the allowed moves of a clearance grid), the cell
    size and the policy's generator."""
    policy.reset(setup.occupancy, setup.cfg.cell, rng)
    set_moves = getattr(policy, "set_moves", None)
    if set_moves is not None and setup.maps.moves is not None:
        set_moves(setup.maps.moves)


def policy_act(
    policy: HeadingPolicy,
    cell: tuple[int, int],
    t: float,
    gas: float,
    wind: np.ndarray,
    setup: MissionSetup,
) -> int:
    """The policy's heading from the reading recorded for ``cell`` (given at the cell centre)."""
    return int(
        policy.act(
            cell_centre(cell, setup.cfg.cell), float(t), float(gas), np.asarray(wind, dtype=float)
        )
    )
