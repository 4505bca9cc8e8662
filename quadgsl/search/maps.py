"""Navigation-grid maps of a plume field, and the 8 dihedral transforms of a square grid.

A :class:`GridMaps` holds one scenario on the navigation grid (``(row, col) = (iy, ix)``, cell
centres at ``((ix + 0.5) cell, (iy + 0.5) cell)``, world x east / y north):
occupancy ``(ny, nx)`` bool, concentration ``(T, ny, nx)`` ppm and wind ``(T, ny, nx, 2)`` m/s at
evenly spaced ``times (T,)`` s, and the source cell.

Time beyond the field: episodes last longer than most fields (450 steps × 2.5–3.5 s), so the
field time of an episode time ``t`` is ``t0 + t`` folded into the stationary part
``[steady_from_s, duration]`` (the plume field's ``steady_from_s``), on whole frames: the frame
index ``i`` of a time past the last frame becomes ``first + (i − first) mod count`` with
``(first, count) = GridMaps.loop_frames``. Frames are taken at the nearest earlier frame (no
interpolation: the env is about speed). This is the rule of :func:`quadgsl.plume.field.wrap_time`
applied to whole frames (``first`` is ``steady_from_s`` rounded to a frame); it is kept on frame
indices rather than calling ``wrap_time`` on seconds, whose floating-point fold can pick a
different frame at the loop boundary.

Dihedral transforms act on cell offsets from the map centre ``(u, v) = (ix − c, iy − c)``
(``c = (S − 1)/2`` on an ``S × S`` grid) and on wind vectors alike: ``p' = M_k p``, with
``M_k = R^(k mod 4) · F^(k // 4)``, ``R`` the 90° counter-clockwise rotation and ``F`` the swap of
x and y (the transpose). ``k = 0`` is the identity.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl import FIELDS, SCENARIOS, QuadgslError
from quadgsl.io import atomic_path, cache_root
from quadgsl.plume.field import build_field, load_field
from quadgsl.plume.fieldfile import check_scenario_match, read_field_meta
from quadgsl.scenario import load_scenario
from quadgsl.search.astar import reachable_mask
from quadgsl.search.synthetic import synthetic_field
from quadgsl.terrain.navgrid import navigation_grid
from quadgsl.terrain.occupancy import DEFAULT_CELL, occupancy_grid

_R = np.array([[0, -1], [1, 0]], dtype=np.int64)  # 90° CCW on (x, y)
_F = np.array([[0, 1], [1, 0]], dtype=np.int64)  # swap x and y


def dihedral_matrices() -> np.ndarray:
    """The 8 integer matrices ``(8, 2, 2)`` acting on ``(x, y)`` column vectors (k = 0 identity)."""
    out = []
    for k in range(8):
        m = np.linalg.matrix_power(_R, k % 4)
        if k >= 4:
            m = m @ _F
        out.append(m)
    return np.stack(out)


DIHEDRAL = dihedral_matrices()

#: The heading table ``(8, 2)`` int64: heading ``k`` ↔ the cell step ``(dx, dy)`` in the world
#: frame (x east, y north): ``k = 0`` east, then counter-clockwise in 45° steps
#: (``(dx, dy) = (round(cos(k·45°)), round(sin(k·45°)))``). Every heading of the package
#: (policies, environment, mission) is an index into this table.
HEADING_STEPS = np.array(
    [[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1]], dtype=np.int64
)
HEADING_STEPS.setflags(write=False)
#: The same table in grid-index order ``(d_iy, d_ix) = (dy, dx)`` (``(8, 2)`` int64): add it to a
#: ``(row, col)`` cell.
HEADING_OFFSETS_RC = np.ascontiguousarray(HEADING_STEPS[:, ::-1])
HEADING_OFFSETS_RC.setflags(write=False)


def free_headings(
    occupancy: np.ndarray, cell: tuple[int, int] | np.ndarray, moves: np.ndarray | None = None
) -> np.ndarray:
    """``(8,)`` bool: the headings whose next cell from ``cell (iy, ix)`` is inside the map and
    free (and, given ``moves (ny, nx, 8)`` bool, an allowed move)."""
    ny, nx = occupancy.shape
    n = np.asarray(cell, dtype=np.int64)[None, :] + HEADING_OFFSETS_RC
    inside = (n[:, 0] >= 0) & (n[:, 0] < ny) & (n[:, 1] >= 0) & (n[:, 1] < nx)
    ok: np.ndarray = inside.copy()
    ok[inside] = ~occupancy[n[inside, 0], n[inside, 1]]
    if moves is not None:
        ok &= moves[int(cell[0]), int(cell[1])]
    return ok


def heading_of_step(dx: int, dy: int) -> int:
    """Heading index of a unit cell step ``(dx, dy)``."""
    hit = np.flatnonzero((HEADING_STEPS[:, 0] == dx) & (HEADING_STEPS[:, 1] == dy))
    if len(hit) != 1:
        raise QuadgslError(f"({dx}, {dy}) is not a unit grid step")
    return int(hit[0])


def heading_permutation(k: int) -> np.ndarray:
    """``perm (8,)`` with ``perm[h]`` = the heading that heading ``h`` becomes under transform k."""
    steps = HEADING_STEPS @ DIHEDRAL[k].T
    return np.array([heading_of_step(*s) for s in steps], dtype=np.int64)


def transform_grid(a: np.ndarray, k: int) -> np.ndarray:
    """Apply transform ``k`` to a square grid ``a (S, S, ...)`` indexed ``(iy, ix, ...)``.

    Cell ``p`` of the input lands at ``M_k p`` of the output (offsets from the centre). Vector
    data (wind) must be rotated separately with :func:`transform_vectors`."""
    s = a.shape[0]
    if a.shape[1] != s:
        raise QuadgslError(f"dihedral transforms need a square grid, got {a.shape[:2]}")
    iy, ix = np.mgrid[0:s, 0:s]
    # output cell (iy', ix') takes the input cell M^-1 (ix', iy') (M orthogonal: M^-1 = M^T)
    src = np.stack([ix.ravel(), iy.ravel()]) * 2 - (s - 1)  # doubled centre offsets (ints)
    back = DIHEDRAL[k].T @ src
    bx, by = (back + (s - 1)) // 2
    out: np.ndarray = a[by, bx].reshape(a.shape)
    return out


def transform_vectors(v: np.ndarray, k: int) -> np.ndarray:
    """Apply transform ``k`` to vectors ``v (..., 2)`` ``(x, y)``."""
    out: np.ndarray = v @ DIHEDRAL[k].T.astype(v.dtype)
    return out


@dataclass(frozen=True)
class GridMaps:
    """One scenario on the navigation grid (shapes in the module docstring)."""

    name: str
    occupancy: np.ndarray  # (ny, nx) bool, True = blocked
    concentration: np.ndarray  # (T, ny, nx) float32 ppm
    wind: np.ndarray  # (T, ny, nx, 2) float32 m/s
    times: np.ndarray  # (T,) s, evenly spaced
    source_cell: tuple[int, int]  # (iy, ix)
    cell: float = DEFAULT_CELL
    #: start of the stationary part of the field (s) that episodes loop over.
    steady_from_s: float = 0.0
    #: With a clearance grid (:func:`quadgsl.terrain.navgrid.navigation_grid`): the point of each
    #: cell the robot walks to ``(ny, nx, 2)`` m and the allowed moves ``(ny, nx, 8)`` bool
    #: (heading order); None: cell centres, and every move between free cells.
    waypoints: np.ndarray | None = None
    moves: np.ndarray | None = None
    #: the scenario's gas (``ethanol`` | ``co2`` ...): it picks the robot's gas sensor.
    gas: str = "ethanol"
    #: height (m) the field was sampled at; None: the field's default (the source height).
    z: float | None = None

    @property
    def warmup_s(self) -> float:
        """Alias of :attr:`steady_from_s` for callers that use the older name."""
        return self.steady_from_s

    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)`` of the grid."""
        ny, nx = self.occupancy.shape
        return int(ny), int(nx)

    @property
    def frame_dt(self) -> float:
        return float(self.times[1] - self.times[0]) if len(self.times) > 1 else 1.0

    @property
    def loop_frames(self) -> tuple[int, int]:
        """``(first, count)``: the frames an episode loops over once past the field's end."""
        n = len(self.times)
        first = int(
            np.clip(round((self.steady_from_s - self.times[0]) / self.frame_dt), 0, max(0, n - 2))
        )
        # period = duration − steady_from_s: the last frame is the same instant as the loop's first
        return first, max(1, n - 1 - first)

    def mean_wind(self) -> np.ndarray:
        """Mean wind ``(2,)`` m/s over the looped frames and the free cells (the flow direction)."""
        first, _ = self.loop_frames
        free = ~self.occupancy
        out: np.ndarray = self.wind[first:, free].mean(axis=(0, 1))
        return out

    def frame_index(self, t_field: np.ndarray) -> np.ndarray:
        """Frame indices for field times (s), looping the stationary part past the end."""
        first, count = self.loop_frames
        idx = np.floor((np.asarray(t_field) - self.times[0]) / self.frame_dt + 1e-9).astype(
            np.int64
        )
        idx = np.where(idx >= len(self.times), first + (idx - first) % count, idx)
        out: np.ndarray = np.clip(idx, 0, len(self.times) - 1)
        return out

    def free_starts(self) -> np.ndarray:
        """``(K, 2)`` ``(iy, ix)`` free cells not at/adjacent to the source, reachable from it."""
        sy, sx = self.source_cell
        iy, ix = np.nonzero(~self.occupancy)
        far = np.maximum(np.abs(iy - sy), np.abs(ix - sx)) > 1
        reach = reachable_mask(self.occupancy, self.source_cell, self.moves)
        keep = far & reach[iy, ix]
        out: np.ndarray = np.stack([iy[keep], ix[keep]], axis=1)
        return out

    @classmethod
    def from_field(
        cls,
        field: Any,
        cell: float = DEFAULT_CELL,
        dilate_radius: float = 0.0,
        steady_from_s: float | None = None,
        name: str | None = None,
        clearance: bool = False,
        z: float | None = None,
    ) -> GridMaps:
        """Grid the field's ``scenario`` and sample its frames on the navigation grid.

        ``field``: a :class:`quadgsl.plume.field.Field` or an object with its sampling interface
        (``scenario`` with ``size``, ``boxes_array()`` and optional ``meshes``, ``source``,
        ``times`` with ``concentration_map``/``wind_map``, or ``grid_series``), such as the
        synthetic fields. Occupancy: a cell blocked where obstacles dilated by ``dilate_radius``
        m touch it (:func:`quadgsl.terrain.occupancy.occupancy_grid`), or with ``clearance`` where
        a robot of that footprint radius fits nowhere in it, with waypoints and allowed moves
        (:func:`quadgsl.terrain.navgrid.navigation_grid`).

        ``steady_from_s`` default: the field's own ``steady_from_s``, else a third of the field
        duration capped at 60 s. ``z``: the sampling height (m; default: the field's, the source
        height)."""
        scen = field.scenario
        size, boxes = tuple(scen.size), scen.boxes_array()
        meshes = tuple(getattr(scen, "meshes", ()))
        waypoints = moves = None
        if clearance:
            nav = navigation_grid(size, boxes, dilate_radius, cell, meshes=meshes)
            occ, waypoints, moves = nav.occupancy, nav.waypoints, nav.moves
        else:
            occ = occupancy_grid(size, boxes, cell, dilate_radius, meshes=meshes)
        at_z: dict[str, float] = {} if z is None else {"z": float(z)}
        if hasattr(field, "grid_series"):
            times, conc, wind = field.grid_series(cell, **at_z)
        else:
            times = np.asarray(field.times, dtype=float)
            conc = np.stack([field.concentration_map(float(t), cell, **at_z) for t in times])
            wind = np.stack([field.wind_map(float(t), cell, **at_z) for t in times])
        times = np.asarray(times, dtype=float)
        conc = np.asarray(conc, dtype=np.float32)
        wind = np.asarray(wind, dtype=np.float32)[..., :2]
        if conc.shape[1:] != occ.shape or wind.shape[1:3] != occ.shape:
            raise QuadgslError(
                f"field {getattr(scen, 'name', '?')}: grid {conc.shape[1:]} does not match "
                f"the occupancy {occ.shape}"
            )
        if len(times) > 2 and np.ptp(np.diff(times)) > 1e-6 * max(1.0, abs(times[-1])):
            # resample onto an even grid at the median spacing (nearest earlier frame)
            dt = float(np.median(np.diff(times)))
            even = np.arange(times[0], times[-1] + 1e-9, dt)
            pick = np.clip(np.searchsorted(times, even + 1e-9) - 1, 0, len(times) - 1)
            times, conc, wind = even, conc[pick], wind[pick]
        src = np.asarray(field.source, dtype=float)
        sx = int(np.clip(np.floor(src[0] / cell), 0, occ.shape[1] - 1))
        sy = int(np.clip(np.floor(src[1] / cell), 0, occ.shape[0] - 1))
        occ = occ.copy()
        occ[sy, sx] = False  # the source cell itself is the goal, never blocked
        duration = float(times[-1] - times[0])
        if steady_from_s is None:  # the field's own stationary start when it has one
            steady_from_s = getattr(field, "steady_from_s", None)
            if steady_from_s is None:
                steady_from_s = times[0] + min(60.0, duration / 3)
        return cls(
            name=str(name or getattr(scen, "name", "field")),
            occupancy=occ,
            concentration=conc,
            wind=wind,
            times=times,
            source_cell=(sy, sx),
            cell=float(cell),
            steady_from_s=float(steady_from_s),
            waypoints=waypoints,
            moves=moves,
            gas=str(getattr(getattr(scen, "source", None), "gas", "ethanol")),
            z=None if z is None else float(z),
        )

    def waypoint(self, c: tuple[int, int]) -> np.ndarray:
        """World ``(x, y)`` (m) the robot walks to in cell ``c = (iy, ix)``, shape ``(2,)``."""
        if self.waypoints is not None:
            return np.array(self.waypoints[c[0], c[1]], dtype=float)
        return np.array([(c[1] + 0.5) * self.cell, (c[0] + 0.5) * self.cell])

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write an npz cache (atomic)."""
        arrays: dict[str, np.ndarray] = {
            "name": np.array(self.name),
            "occupancy": self.occupancy,
            "concentration": self.concentration,
            "wind": self.wind,
            "times": self.times,
            "source_cell": np.array(self.source_cell),
            "cell": np.array(self.cell),
            "steady_from_s": np.array(self.steady_from_s),
            "gas": np.array(self.gas),
            "z": np.array(np.nan if self.z is None else self.z),
        }
        if self.waypoints is not None and self.moves is not None:
            arrays.update(waypoints=self.waypoints, moves=self.moves)
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez_compressed(tmp, **arrays)  # type: ignore[arg-type]

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> GridMaps:
        """Read an npz cache written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as z:
            return cls(
                name=str(z["name"]),
                occupancy=z["occupancy"].astype(bool),
                concentration=z["concentration"].astype(np.float32),
                wind=z["wind"].astype(np.float32),
                times=z["times"].astype(float),
                source_cell=(int(z["source_cell"][0]), int(z["source_cell"][1])),
                cell=float(z["cell"]),
                # a cache may store the steady start under the name ``warmup_s``
                steady_from_s=float(z["steady_from_s" if "steady_from_s" in z else "warmup_s"]),
                waypoints=z["waypoints"].astype(float) if "waypoints" in z else None,
                moves=z["moves"].astype(bool) if "moves" in z else None,
                gas=str(z["gas"]) if "gas" in z else "ethanol",
                z=float(z["z"]) if "z" in z and np.isfinite(z["z"]) else None,
            )


def cache_dir() -> Path:
    """Where gridded fields are cached: ``gridmaps/`` under :func:`quadgsl.io.cache_root`."""
    return cache_root() / "gridmaps"


def load_maps(
    spec: str,
    cell: float = DEFAULT_CELL,
    dilate_radius: float = 0.0,
    clearance: bool = False,
    z: float | None = None,
) -> GridMaps:
    """Grid maps of a scenario given by name, scenario/field file path, or ``synthetic:KIND``,
    sampled at height ``z`` m (default: the source height; a synthetic field is 2-D;
    ``clearance``: see :meth:`GridMaps.from_field`).

    Real fields come from ``quadgsl.plume.field.load_field`` (the shipped fields/ or a built
    one); the gridded result is cached as npz keyed by the field file's path and mtime."""
    grid = _GridArgs(cell, dilate_radius, clearance, z)
    if spec.startswith("synthetic:"):
        # a synthetic field is 2-D: sampled without a height
        return _GridArgs(cell, dilate_radius, clearance).maps(
            synthetic_field(spec.split(":", 1)[1])
        )
    field_path = _field_file(spec)
    key = None
    scenario_file = _scenario_file(spec)
    if field_path is not None and scenario_file is not None:
        # a field found by the scenario's name must have been built from that scenario
        check_scenario_match(
            load_scenario(scenario_file), read_field_meta(field_path), str(field_path)
        )
    if field_path is not None:
        st = field_path.stat()
        key = hashlib.sha1(
            f"{field_path.resolve()}|{st.st_mtime_ns}|{grid.key}".encode()
        ).hexdigest()[:16]
        cached = cache_dir() / f"{field_path.stem}-{key}.npz"
        if cached.exists():
            try:
                return GridMaps.load(cached)
            except Exception:  # a corrupt cache entry: rebuild
                pass
    if field_path is None and scenario_file is not None:
        # a scenario without a shipped field: build it with the plume field builder, cache it
        return _built_maps(scenario_file, grid)
    try:
        field = load_field(spec)
    except QuadgslError:
        raise
    except FileNotFoundError as exc:
        raise QuadgslError(f"scenario {spec!r} has no field: {exc}") from None
    maps = grid.maps(field)
    if field_path is not None and key is not None:
        with contextlib.suppress(OSError):
            maps.save(cache_dir() / f"{field_path.stem}-{key}.npz")
    return maps


def family_group(spec: str) -> str:
    """A validation map's family group: its file stem without the trailing ``_NN``
    (``runs/val/wide_val_03.toml`` → ``wide_val``)."""
    return re.sub(r"_\d+$", "", Path(spec).stem)


def grouped_maps(specs: list[str], z: float) -> tuple[list[GridMaps], dict[str, str]]:
    """The grid maps of ``specs`` sampled at height ``z``, and each map's family group by name
    (:func:`family_group`): the validation set of a model selection."""
    maps, group_of = [], {}
    for s in specs:
        m = load_maps(s, z=z)
        group_of[m.name] = family_group(s)
        maps.append(m)
    return maps, group_of


def _field_file(spec: str) -> Path | None:
    """The field file behind a spec when it can be found cheaply (for the cache key)."""
    p = Path(spec)
    if p.suffix in (".npz", ".h5") and p.exists():
        return p
    for cand in (FIELDS / f"{spec}.npz", FIELDS / spec / "field.npz"):
        if cand.exists():
            return cand
    return None


def _scenario_file(spec: str) -> Path | None:
    """The scenario file of a spec: a ``.toml`` path, or a shipped scenario name."""
    p = Path(spec)
    if p.suffix == ".toml":
        if not p.exists():
            raise QuadgslError(f"scenario file {p} does not exist")
        return p
    cand = SCENARIOS / f"{spec}.toml"
    return cand if cand.exists() else None


@dataclass(frozen=True)
class _GridArgs:
    """How a field is gridded (:meth:`GridMaps.from_field`'s arguments) and its cache-key part."""

    cell: float
    dilate_radius: float
    clearance: bool
    z: float | None = None

    @property
    def key(self) -> str:
        """Cache-key part; the cached maps record the gas (``|gas``) and the sampling height."""
        return (
            f"{self.cell}|{self.dilate_radius}"
            + ("|clearance" if self.clearance else "")
            + "|gas"
            + ("" if self.z is None else f"|z={float(self.z)!r}")
        )

    def maps(self, field: Any) -> GridMaps:
        return GridMaps.from_field(
            field, self.cell, self.dilate_radius, clearance=self.clearance, z=self.z
        )


def _built_maps(scenario_file: Path, grid: _GridArgs) -> GridMaps:
    """Grid maps of a scenario file whose field is built (once) into the cache."""
    text = scenario_file.read_bytes()
    key = hashlib.sha1(text + f"|{grid.key}".encode()).hexdigest()[:16]
    grid_cache = cache_dir() / f"{scenario_file.stem}-scn-{key}.npz"
    if grid_cache.exists():
        try:
            return GridMaps.load(grid_cache)
        except Exception:
            pass
    field_cache = (
        cache_root() / "fields" / f"{scenario_file.stem}-{hashlib.sha1(text).hexdigest()[:16]}.npz"
    )
    if field_cache.exists():
        field = load_field(field_cache)
    else:
        field = build_field(scenario_file, out_path=field_cache)
    maps = grid.maps(field)
    with contextlib.suppress(OSError):
        maps.save(grid_cache)
    return maps
