"""GADEN geometry: the STL models sliced at one height, the free space, box obstacles, openings.

Every array here is a grid of ``cell`` m cells, row ``iy`` = y, column ``ix`` = x. The slice grid
covers the walls' bounding box in GADEN's frame (its SW corner :attr:`RoomSlice.origin`); the arena
is the bounding box of the free space inside it (:class:`Arena`), in quadgsl's frame whose origin
is the arena's SW corner.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from scipy import ndimage

from quadgsl import QuadgslError
from quadgsl.budget import check_budget, estimate_array_bytes
from quadgsl.plume.gaden_config import find_key
from quadgsl.scenario import Box
from quadgsl.terrain.mesh import load_stl

#: Coarse cost of slicing: seconds per grid cell and mesh; working arrays per cell and mesh.
SECONDS_PER_SLICE_CELL = 2e-8
SLICE_BYTES_PER_CELL = 8 + 1 + 8  # obstacle top (float64), blocked, the flood fill's labels


def check_slice_budget(
    lo: np.ndarray, hi: np.ndarray, cell: float, n_meshes: int, where: str
) -> tuple[int, int]:
    """``(ny, nx)`` of the slice grid over the box ``lo..hi`` (m) at ``cell`` m, refused (a
    QuadgslError naming the estimate) when it needs more memory or time than the budget."""
    fy, fx = (float(hi[1] - lo[1]) / cell, float(hi[0] - lo[0]) / cell)
    cells = estimate_array_bytes((max(1.0, math.ceil(fy)), max(1.0, math.ceil(fx))), 1)
    check_budget(
        f"{where}: slicing {fx:.0f} x {fy:.0f} cells at --resolution {cell:g} m",
        bytes=cells * (SLICE_BYTES_PER_CELL + 2 * n_meshes),
        seconds=cells * n_meshes * SECONDS_PER_SLICE_CELL,
    )
    return (
        max(1, int(math.ceil((hi[1] - lo[1]) / cell - 1e-6))),
        max(1, int(math.ceil((hi[0] - lo[0]) / cell - 1e-6))),
    )


def read_mesh(path: Path) -> trimesh.Trimesh:
    """The STL file as a trimesh mesh (open surfaces accepted); a malformed or empty file →
    ``QuadgslError`` naming it."""
    verts, faces = load_stl(path, solid=False)
    return trimesh.Trimesh(vertices=np.array(verts), faces=np.array(faces), process=False)


def footprint(
    mesh: trimesh.Trimesh,
    z: float,
    origin: tuple[float, float],
    shape: tuple[int, int],
    cell: float,
) -> np.ndarray:
    """Cells ``(ny, nx)`` of the grid (SW corner ``origin``, ``cell`` m) covered by the mesh's
    cross-section at height ``z``: the cells whose centre lies inside the section (even-odd rule);
    when that is empty for a mesh that is not watertight (walls drawn as single surfaces), the
    cells its outline passes through."""
    ny, nx = shape
    out = np.zeros(shape, bool)
    lo, hi = mesh.bounds
    if not lo[2] <= z <= hi[2]:
        return out
    segs = trimesh.intersections.mesh_plane(mesh, [0, 0, 1], [0, 0, z])  # type: ignore[no-untyped-call]
    if len(segs) == 0:
        return out
    seg = (np.asarray(segs)[:, :, :2] - np.asarray(origin)) / cell  # grid units
    # even-odd fill of the closed loops of the section, row by row through the cell centres
    y0, y1 = seg[:, 0, 1], seg[:, 1, 1]
    x0, x1 = seg[:, 0, 0], seg[:, 1, 0]
    xc = np.arange(nx) + 0.5
    for iy in range(ny):
        yc = iy + 0.5
        cross = (y0 <= yc) != (y1 <= yc)
        if not cross.any():
            continue
        t = (yc - y0[cross]) / (y1[cross] - y0[cross])
        xs = np.sort(x0[cross] + t * (x1[cross] - x0[cross]))
        out[iy] = (np.searchsorted(xs, xc) % 2) == 1
    if out.any() or mesh.is_watertight:
        return out
    return _outline_cells(seg, shape)


def _outline_cells(seg: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Cells ``shape`` that the segments ``seg (S, 2, 2)`` (grid units) pass through, sampled every
    ~¼ cell: the footprint of an open surface, which encloses no area."""
    ny, nx = shape
    out = np.zeros(shape, bool)
    length = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1)
    n = np.maximum(2, np.ceil(length * 4).astype(int) + 1)
    total = int(n.sum())
    rep = np.repeat(np.arange(len(seg)), n)
    frac = np.arange(total) - np.repeat(np.cumsum(n) - n, n)
    frac = frac / np.repeat(n - 1, n)
    p = seg[rep, 0] + frac[:, None] * (seg[rep, 1] - seg[rep, 0])
    ix = np.floor(p[:, 0]).astype(int)
    iy = np.floor(p[:, 1]).astype(int)
    ok = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    out[iy[ok], ix[ok]] = True
    return out


def rectangles(mask: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Decompose a boolean mask into axis-aligned rectangles ``(iy0, ix0, iy1, ix1)`` (inclusive):
    horizontal runs per row, merged with identical runs of the rows above."""
    ny = mask.shape[0]
    open_runs: dict[tuple[int, int], int] = {}  # (ix0, ix1) → first row
    rects: list[tuple[int, int, int, int]] = []
    for iy in range(ny + 1):
        runs: set[tuple[int, int]] = set()
        if iy < ny:
            row = np.concatenate([[False], mask[iy], [False]]).astype(np.int8)
            d = np.diff(row)
            starts, ends = np.nonzero(d == 1)[0], np.nonzero(d == -1)[0] - 1
            runs = set(zip(starts.tolist(), ends.tolist()))
        for r in list(open_runs):
            if r not in runs:
                rects.append((open_runs.pop(r), r[0], iy - 1, r[1]))
        for r in runs:
            open_runs.setdefault(r, iy)
    return rects


def _resolve_stls(entries: Any, key: str, scenario_dir: Path, preproc_path: Path) -> list[Path]:
    """STL paths of a preproc_params.yaml list (``$(var ...)`` prefixes dropped; a file is looked
    for as written, then by name inside ``cad_models/``)."""
    cad = scenario_dir / "cad_models"
    if entries is None:
        return []
    if isinstance(entries, str):
        entries = [entries]
    if not isinstance(entries, list):
        raise QuadgslError(f"{preproc_path}: {key}: expected a list of STL paths")
    out = []
    for e in entries:
        p = Path(re.sub(r"\$\([^)]*\)", "", str(e)))
        cand = [p if p.is_absolute() else scenario_dir / p, cad / p.name]
        hit = next((c for c in cand if c.is_file()), None)
        if hit is None:
            raise QuadgslError(f"{preproc_path}: {key}: STL file {p.name} not found in {cad}")
        out.append(hit)
    return out


def model_files(
    scenario_dir: Path, preproc: dict[str, Any], preproc_path: Path
) -> tuple[list[Path], list[Path]]:
    """``(models, outlets)`` STL paths: from preproc_params.yaml (``$(var ...)`` prefixes resolved
    by file name inside ``cad_models/``), else every ``cad_models/*.stl`` whose name says "outlet"
    (outlets) or not (models)."""
    cad = scenario_dir / "cad_models"
    models = _resolve_stls(find_key(preproc, "models"), "models", scenario_dir, preproc_path)
    outlets = _resolve_stls(
        find_key(preproc, "outlets_models"), "outlets_models", scenario_dir, preproc_path
    )
    if not models and not outlets:
        stls = sorted(cad.glob("*.stl"))
        outlets = [p for p in stls if "outlet" in p.stem.lower()]
        models = [p for p in stls if p not in outlets]
    if not models:
        raise QuadgslError(f"{cad}: no STL models (walls/obstacles) found")
    if not outlets:
        raise QuadgslError(
            f"{scenario_dir}: no outlet STL (outlets_models in {preproc_path.name} "
            "or cad_models/*outlet*.stl)"
        )
    return models, outlets


@dataclass(frozen=True)
class RoomSlice:
    """The models cut at height ``z`` on a ``cell`` m grid over the walls' bounding box."""

    z: float  # m, GADEN's frame
    floor: float  # m: lowest z of the walls
    ceiling: float  # m: highest z of the walls
    cell: float  # m
    origin: tuple[float, float]  # SW corner of the grid in GADEN's frame (m)
    blocked: np.ndarray  # (ny, nx) bool: models and outlets
    top: np.ndarray  # (ny, nx) m above the floor: the highest model over each blocked cell
    outlets: tuple[tuple[Path, np.ndarray], ...]  # each outlet STL and its (ny, nx) footprint


def slice_room(
    model_paths: list[Path],
    outlet_paths: list[Path],
    z_wanted: float,
    cell: float,
    strict: bool = False,
) -> RoomSlice:
    """Cut the models and outlets at ``z_wanted`` (GADEN's frame, m): clamped into the walls'
    vertical extent, or with ``strict`` (a height the user gave) refused outside it.

    The walls are the models whose file name says "wall" (else every model)."""
    models = [(p, read_mesh(p)) for p in model_paths]
    outlets = [(p, read_mesh(p)) for p in outlet_paths]
    walls = [m for p, m in models if "wall" in p.stem.lower()] or [m for _, m in models]
    lo = np.min([m.bounds[0] for m in walls], axis=0)
    hi = np.max([m.bounds[1] for m in walls], axis=0)
    floor, ceiling = float(lo[2]), float(hi[2])
    if strict and not floor < z_wanted < ceiling:
        raise QuadgslError(
            f"--slice-height {z_wanted:g} m is outside the walls' vertical extent "
            f"{floor:g}..{ceiling:g} m (GADEN's frame)"
        )
    z = float(np.clip(z_wanted, floor + 1e-3, ceiling - 1e-3)) if ceiling > floor else floor
    origin = (float(lo[0]), float(lo[1]))
    where = str(model_paths[0].parent) if model_paths else "GADEN models"
    shape = check_slice_budget(lo, hi, cell, len(models) + len(outlets), where)
    top = np.zeros(shape)
    blocked = np.zeros(shape, bool)
    for _, m in models:
        fp = footprint(m, z, origin, shape, cell)
        blocked |= fp
        top[fp] = np.maximum(top[fp], float(m.bounds[1][2]) - floor)
    out_fps = []
    for p, m in outlets:
        fp = footprint(m, z, origin, shape, cell)
        out_fps.append((p, fp))
        blocked |= fp
    return RoomSlice(z, floor, ceiling, cell, origin, blocked, top, tuple(out_fps))


@dataclass(frozen=True)
class Arena:
    """The free space's bounding box inside a :class:`RoomSlice`."""

    iy0: int  # first slice row of the arena
    ix0: int  # first slice column of the arena
    shape: tuple[int, int]  # (ny, nx) cells
    origin: tuple[float, float]  # the arena's SW corner in GADEN's frame (m)
    solid: np.ndarray  # (ny, nx) bool: cells that are not free space (outlet cells stay open)
    top: np.ndarray  # (ny, nx) m: obstacle height of each solid cell
    height: float  # m: the room's height (walls' vertical extent, else 3 m)
    cell: float  # m

    @property
    def size(self) -> tuple[float, float]:
        """``(Lx, Ly)`` m."""
        ny, nx = self.shape
        return nx * self.cell, ny * self.cell


def free_arena(room: RoomSlice, seed_pt: tuple[float, float], where: Path) -> Arena:
    """The 4-connected free region holding ``seed_pt`` (GADEN's flood-fill seed, GADEN's frame)
    and its bounding box; a seed outside the walls or in an obstacle raises naming ``where``."""
    cell, origin0 = room.cell, room.origin
    six = int(math.floor((seed_pt[0] - origin0[0]) / cell))
    siy = int(math.floor((seed_pt[1] - origin0[1]) / cell))
    ny0, nx0 = room.blocked.shape
    if not (0 <= six < nx0 and 0 <= siy < ny0) or room.blocked[siy, six]:
        raise QuadgslError(
            f"{where}: the free-space point ({seed_pt[0]:g}, {seed_pt[1]:g}) "
            f"is outside the walls or inside an obstacle at z = {room.z:g} m"
        )
    labels, _ = ndimage.label(~room.blocked)
    free0 = labels == labels[siy, six]
    rows, cols = np.nonzero(free0)
    iy0, iy1, ix0, ix1 = rows.min(), rows.max(), cols.min(), cols.max()
    free = free0[iy0 : iy1 + 1, ix0 : ix1 + 1]
    outlet_any = np.zeros(room.blocked.shape, bool)
    for _, fp in room.outlets:
        outlet_any |= fp
    # outlet cells inside the arena stay open (they carry the outflow); all else not free blocks
    solid = ~(free | outlet_any[iy0 : iy1 + 1, ix0 : ix1 + 1])
    height = room.ceiling - room.floor if room.ceiling > room.floor else 3.0
    sub_top = room.top[iy0 : iy1 + 1, ix0 : ix1 + 1]
    sub_top = np.where(solid & (sub_top <= 0), height, sub_top)  # enclosed pockets: full height
    return Arena(
        iy0=int(iy0),
        ix0=int(ix0),
        shape=free.shape,
        origin=(origin0[0] + ix0 * cell, origin0[1] + iy0 * cell),
        solid=solid,
        top=sub_top,
        height=height,
        cell=cell,
    )


def obstacle_boxes(arena: Arena) -> list[Box]:
    """The solid cells as axis-aligned boxes (a run-length decomposition per obstacle height)."""
    cell, solid, top = arena.cell, arena.solid, arena.top
    boxes = []
    for hval in np.unique(np.round(top[solid], 3)):
        sel = solid & (np.round(top, 3) == hval)
        for ry0, rx0, ry1, rx1 in rectangles(sel):
            boxes.append(
                Box(
                    cx=round((rx0 + rx1 + 1) * cell / 2, 6),
                    cy=round((ry0 + ry1 + 1) * cell / 2, 6),
                    sx=round((rx1 - rx0 + 1) * cell, 6),
                    sy=round((ry1 - ry0 + 1) * cell, 6),
                    sz=float(max(hval, cell)),
                    yaw=0.0,
                )
            )
    return boxes
