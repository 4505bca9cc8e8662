"""The scenario's parts as frozen dataclasses: arena, openings, wind, source, filaments, obstacles.

Frames (docs/design.md): world x east, y north, z up, origin at the arena's south-west corner;
lengths in metres. Wall openings (:class:`Opening`) are intervals along one wall measured from the
wall's south end (west/east walls, coordinate y) or west end (south/north walls, coordinate x).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl.scenario.gases import GAS_TABLE
from quadgsl.scenario.toml_writer import dump_toml
from quadgsl.terrain.mesh import top_surface_mask
from quadgsl.terrain.occupancy import DEFAULT_FINE, occupancy_grid

SIDES = ("west", "east", "south", "north")
#: Every gas a scenario may release (:data:`quadgsl.scenario.gases.GAS_TABLE`).
GASES: tuple[str, ...] = tuple(GAS_TABLE)
TERRAIN_KINDS = ("flat", "rough")


@dataclass(frozen=True)
class Box:
    """An axis-aligned (then yawed) box obstacle standing on the ground.

    ``cx, cy``: centre (m, world); ``sx, sy, sz``: full side lengths (m; ``sz`` is the height);
    ``yaw``: rotation about +z (rad).
    """

    cx: float
    cy: float
    sx: float
    sy: float
    sz: float = 1.0  # a wooden block about as tall as the paper's cubes; taller than the sensor
    yaw: float = 0.0  # axis-aligned unless told

    def contains_xy(self, x: float, y: float, margin: float = 0.0) -> bool:
        """True when the ground point ``(x, y)`` lies inside the footprint grown by ``margin`` m."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = x - self.cx, y - self.cy
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        return abs(lx) <= self.sx / 2 + margin and abs(ly) <= self.sy / 2 + margin


@dataclass(frozen=True)
class Mesh:
    """An STL obstacle: ``path`` (absolute after loading), scaled by ``scale`` and then translated
    by ``offset`` (m)."""

    path: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # meshes are usually drawn in world coords
    scale: float = 1.0  # STL files in metres unless told (use 0.001 for millimetres)

    def footprint_mask(self, shape: tuple[int, int], resolution: float) -> np.ndarray:
        """Boolean ``(ny, nx)`` mask at ``resolution`` m: True where the mesh's top surface stands
        above the ground (the footprint :func:`quadgsl.terrain.occupancy.occupancy_grid` uses)."""
        return top_surface_mask(self, shape, resolution)


@dataclass(frozen=True)
class Opening:
    """Where air enters or leaves: the interval ``[start, end]`` (m) along wall ``side``.

    Along west/east walls the coordinate is y; along south/north walls it is x.
    """

    side: str
    start: float
    end: float

    @property
    def width(self) -> float:
        return self.end - self.start

    @property
    def normal(self) -> tuple[float, float]:
        """Inward unit normal of the wall (the direction inflow through this opening moves)."""
        return {"west": (1.0, 0.0), "east": (-1.0, 0.0), "south": (0.0, 1.0), "north": (0.0, -1.0)}[
            self.side
        ]

    def centre(self, size: tuple[float, float]) -> tuple[float, float]:
        """World ``(x, y)`` of the opening's midpoint on its wall."""
        lx, ly = size
        m = 0.5 * (self.start + self.end)
        return {"west": (0.0, m), "east": (lx, m), "south": (m, 0.0), "north": (m, ly)}[self.side]


@dataclass(frozen=True)
class Wind:
    """Inlet airflow: mean speed (m/s) and relative fluctuation (std / mean of the inlet speed)."""

    speed: float = 0.5  # a gentle indoor draught; GADEN's examples run 0.3–1 m/s
    fluctuation: float = 0.1  # 10 % inlet gustiness makes the plume meander without tearing it


@dataclass(frozen=True)
class Source:
    """The gas source: position (m), release rate (filaments/s) and gas name."""

    x: float
    y: float
    z: float = 0.3  # near the sensor height of a small quadruped (~0.25 m)
    release_rate: float = 10.0  # GADEN's default num_filaments_sec
    gas: str = "ethanol"  # GADEN's gas 0; the paper's lab uses co2


@dataclass(frozen=True)
class FilamentParams:
    """Filament model parameters (Farrell et al. 2002 as GADEN implements it), SI units."""

    ppm_center: float = 10.0  # GADEN default: 10 ppm at a fresh filament's centre
    sigma0: float = 0.10  # GADEN default initial std 10 cm
    gamma: float = 1.0e-3  # GADEN default growth 10 cm²/s = 1e-3 m²/s (σ² = σ0² + γ·age)
    noise: float = 0.02  # GADEN default filament_noise_std: displacement std (m) per axis per step
    variable_rate: bool = True  # GADEN default: a random count (up to the rate) released per step
    dt: float = 0.1  # GADEN's time step; ≈ cell / max wind speed for 0.1 m cells at ~1 m/s


@dataclass(frozen=True)
class TerrainParams:
    """Rough ground for the full-body maps (the plume ignores it: bumps are a few cm high)."""

    kind: str = "rough"  # a [terrain] table usually means uneven ground
    bump_height: float = 0.04  # peak height (m): the paper's "prominences" a quadruped steps over
    bump_spacing: float = 0.3  # typical distance between bumps (m), about one stride
    region: tuple[float, float, float, float] | None = None  # (x0, y0, x1, y1); None = whole arena
    seed: int = 0  # bump layout seed (independent of the plume seed)


@dataclass(frozen=True)
class Scenario:
    """A complete scenario. ``size = (Lx, Ly)`` (m); ``starts`` maps names to world ``(x, y)``."""

    name: str
    size: tuple[float, float]
    inlet: Opening
    outlet: Opening
    source: Source
    height: float = 3.0  # a room's ceiling (m): the 3-D domain of the filaments
    obstacles: tuple[Box, ...] = ()
    meshes: tuple[Mesh, ...] = ()
    wind: Wind = field(default_factory=Wind)
    filaments: FilamentParams = field(default_factory=FilamentParams)
    duration_s: float = 300.0  # GADEN's typical simulated time
    starts: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    seed: int = 0
    terrain: TerrainParams | None = None
    description: str = ""
    path: str | None = None  # the file it was loaded from (not saved)

    def boxes_array(self) -> np.ndarray:
        """``(K, 5)`` float array ``[cx, cy, sx, sy, yaw]`` of the obstacle boxes."""
        return np.array(
            [[b.cx, b.cy, b.sx, b.sy, b.yaw] for b in self.obstacles], dtype=float
        ).reshape(-1, 5)

    def box_heights(self) -> np.ndarray:
        """``(K,)`` heights ``sz`` (m) of the boxes, in the order of :meth:`boxes_array`."""
        return np.array([b.sz for b in self.obstacles], dtype=float)

    def occupancy(self, cell: float = 0.5, dilate_radius: float = 0.0) -> np.ndarray:
        """Navigation occupancy ``(ny, nx)`` bool (boxes and meshes) at ``cell`` m, obstacles
        dilated by ``dilate_radius`` m (:func:`quadgsl.terrain.occupancy.occupancy_grid`)."""
        return occupancy_grid(
            self.size, self.boxes_array(), cell, dilate_radius, DEFAULT_FINE, self.meshes
        )

    def is_free(self, x: float, y: float, z: float = 0.0, margin: float = 0.0) -> bool:
        """True when ``(x, y, z)`` is in the arena and outside every box (grown by ``margin``)."""
        lx, ly = self.size
        if not (margin <= x <= lx - margin and margin <= y <= ly - margin):
            return False
        return not any(b.contains_xy(x, y, margin) and z < b.sz + margin for b in self.obstacles)

    def to_toml(self) -> str:
        """The scenario as TOML text (what :func:`quadgsl.scenario.save_scenario` writes)."""
        return dump_toml(self)

    def content_hash(self) -> str:
        """SHA-256 (hex) of the scenario's content: every field except ``description`` and
        ``path``, numbers canonical (a float field given as an int hashes alike), a mesh by the
        SHA-256 of its file's bytes (not its path). A field file stores it as ``scenario_hash``."""
        text = json.dumps(_canonical(self), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode("utf-8")).hexdigest()


#: Fields that do not enter :meth:`Scenario.content_hash`.
_UNHASHED = ("description", "path")


def _file_digest(path: str) -> str:
    """SHA-256 of the bytes of the file at ``path`` (the path itself when it cannot be read)."""
    try:
        return "sha256:" + hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return "path:" + path


def _canonical(obj: Any) -> Any:
    """``obj`` as plain JSON values for :meth:`Scenario.content_hash`."""
    if isinstance(obj, Mesh):
        return {"file": _file_digest(obj.path), "offset": _canonical(obj.offset),
                "scale": float(obj.scale)}  # fmt: skip
    if is_dataclass(obj) and not isinstance(obj, type):
        return {
            f.name: int(getattr(obj, f.name))
            if f.type == "int"
            else _canonical(getattr(obj, f.name))
            for f in fields(obj)
            if f.name not in _UNHASHED or not isinstance(obj, Scenario)
        }
    if isinstance(obj, Mapping):
        return {str(k): _canonical(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_canonical(v) for v in obj]
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    return float(obj)
