"""Scenarios: the arena, its obstacles, airflow, gas source and start positions (TOML on disk).

A scenario file (``scenarios/NAME.toml``) is read with :mod:`tomllib` and validated strictly: an
unknown key, a negative size, a source or start inside an obstacle or outside the arena, an inlet
equal to the outlet... each raises :class:`quadgsl.QuadgslError` naming the file and the key.

Frames (docs/design.md): world x east, y north, z up, origin at the arena's south-west corner;
lengths in metres. Wall openings (:class:`Opening`) are intervals along one wall measured from the
wall's south end (west/east walls, coordinate y) or west end (south/north walls, coordinate x).

The TOML layout (every table optional except ``size``, ``inlet``, ``outlet`` and ``source``)::

    name = "empty15"            # defaults to the file stem
    description = "..."
    size = [15.0, 15.0]         # Lx, Ly (m)
    height = 3.0                # ceiling (m)
    duration_s = 300.0
    seed = 1
    [inlet]   side = "west", start = 0.0, end = 15.0
    [outlet]  side = "east", start = 0.0, end = 15.0
    [wind]    speed = 0.5, fluctuation = 0.1   # or a CFD series instead of the solver:
              csv = "wind/NAME", csv_dt = 1.0, csv_height = 0.5, csv_origin = [x, y, z],
              source = "csv"                   # "csv-zero" when the series is all zero
    [source]  x = 3.0, y = 7.5, z = 0.3, release_rate = 10.0, gas = "ethanol"
    [filaments] ppm_center = 10.0, sigma0 = 0.1, gamma = 0.001, noise = 0.02,
                variable_rate = true, dt = 0.1
    [[obstacles]] cx = 7.0, cy = 5.0, sx = 1.0, sy = 2.0, sz = 1.0, yaw = 0.0
    [[meshes]] path = "block.stl", offset = [0.0, 0.0, 0.0], scale = 1.0
    [starts]  exp1 = [14.0, 1.0]
    [terrain] kind = "rough", bump_height = 0.04, bump_spacing = 0.3,
              region = [x0, y0, x1, y1], seed = 0

Names (the scenario's and every start's) are restricted to ``[A-Za-z0-9_.-]``, no leading dot,
at most 64 characters; free text holds no control characters; physical values have upper limits
(wind speed, release rate, filament time step...), all in :mod:`~quadgsl.scenario.limits`.
:meth:`Scenario.content_hash` identifies a scenario's content (a field file stores it).

Modules: :mod:`~quadgsl.scenario.model` (the dataclasses), :mod:`~quadgsl.scenario.loading`
(validation, load / save), :mod:`~quadgsl.scenario.limits` (names and value limits),
:mod:`~quadgsl.scenario.toml_writer` (TOML text) and :mod:`~quadgsl.scenario.families` (random
scenario families); every public name is importable from ``quadgsl.scenario``.
"""

from quadgsl.scenario.families import (
    HELD_OUT_TERRAIN,
    FamilyParams,
    generate_family,
    generate_scenario,
)
from quadgsl.scenario.loading import (
    load_scenario,
    parse_scenario,
    resolve_named_file,
    resolve_scenario_path,
    save_scenario,
    scenario_from_dict,
)
from quadgsl.scenario.model import (
    GASES,
    SIDES,
    TERRAIN_KINDS,
    Box,
    FilamentParams,
    Mesh,
    Opening,
    Scenario,
    Source,
    TerrainParams,
    Wind,
)

__all__ = [
    "GASES",
    "HELD_OUT_TERRAIN",
    "SIDES",
    "TERRAIN_KINDS",
    "Box",
    "FamilyParams",
    "FilamentParams",
    "Mesh",
    "Opening",
    "Scenario",
    "Source",
    "TerrainParams",
    "Wind",
    "generate_family",
    "generate_scenario",
    "load_scenario",
    "parse_scenario",
    "resolve_named_file",
    "resolve_scenario_path",
    "save_scenario",
    "scenario_from_dict",
]
