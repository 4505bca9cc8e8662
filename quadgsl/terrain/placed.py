"""Scenario STL obstacles in the physics: a mesh placed as scenarios place it, and its solid form.

A :class:`PlacedMesh` scales an STL file's coordinates by ``scale`` and translates them by
``offset`` (m), like a scenario's ``[[meshes]]`` entry. Its obstacle is its top surface above the
ground (:func:`quadgsl.terrain.mesh.top_height_map` on a ``resolution`` m raster): the same
footprint the occupancy grid, the plume and the navigation grid use, concave shapes (rooms, maze
walls) kept. MuJoCo collides with the convex hull of a mesh, which would fill a room, so the
physics gets the top surface as boxes instead (:func:`height_map_boxes`): every raster cell of the
mesh becomes part of an axis-aligned box standing on z = 0, its top rounded up to ``height_step``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from itertools import pairwise

import numpy as np

from quadgsl import QuadgslError
from quadgsl.terrain.grid import grid_shape
from quadgsl.terrain.mesh import _mtime, top_height_map

#: Raster (m) of a placed mesh's top surface in the physics and in ground heights.
MESH_RESOLUTION = 0.05
#: Box tops of a placed mesh's solid form are rounded up to this step (m).
HEIGHT_STEP = 0.01


@dataclass(frozen=True)
class PlacedMesh:
    """An STL obstacle placed by ``scale`` then ``offset`` (m); ``size`` is the map it lies on."""

    path: str
    size: tuple[float, float]
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not (self.scale > 0 and np.isfinite(self.scale)):
            raise QuadgslError(f"mesh {self.path}: scale must be positive, got {self.scale}")
        object.__setattr__(self, "size", (float(self.size[0]), float(self.size[1])))
        object.__setattr__(self, "offset", tuple(float(v) for v in self.offset))

    def height_map(self, resolution: float = MESH_RESOLUTION) -> np.ndarray:
        """Top height (m) ``(ny, nx)`` over the map's ``resolution`` cells (0 where no mesh)."""
        return _height_map(self, resolution, _mtime(self.path))

    def footprint_mask(self, shape: tuple[int, int], resolution: float) -> np.ndarray:
        """Boolean ``shape = (ny, nx)`` mask: True where the top surface stands above the ground."""
        return top_height_map((self,), shape, resolution) > 0

    def top_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Top height (m) of the mesh over world points ``x, y`` (its raster cell; 0 off it)."""
        h = self.height_map()
        ny, nx = h.shape
        ix = np.floor(np.asarray(x, dtype=float) / MESH_RESOLUTION).astype(np.int64)
        iy = np.floor(np.asarray(y, dtype=float) / MESH_RESOLUTION).astype(np.int64)
        inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        out = np.zeros(np.shape(ix))
        out[inside] = h[iy[inside], ix[inside]]
        return out

    def top(self) -> float:
        """Highest z (m) of the mesh's top surface."""
        return float(self.height_map().max(initial=0.0))

    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """The solid form: boxes ``(K, 5)`` ``[cx, cy, sx, sy, 0]`` and heights ``(K,)`` (m)."""
        return height_map_boxes(self.height_map(), MESH_RESOLUTION, HEIGHT_STEP)


@lru_cache(maxsize=64)
def _height_map(mesh: PlacedMesh, resolution: float, mtime: float) -> np.ndarray:
    h = top_height_map((mesh,), grid_shape(mesh.size, resolution), resolution)
    h.setflags(write=False)
    return h


def height_map_boxes(
    heights: np.ndarray, resolution: float, height_step: float = HEIGHT_STEP
) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned boxes covering the cells of ``heights (ny, nx)`` (m, cell ``(iy, ix)`` spanning
    ``[ix, ix + 1] × [iy, iy + 1] · resolution``) that stand above the ground.

    Heights are rounded up to ``height_step``; runs of equal height along a row become one box, and
    equal runs on consecutive rows merge. Returns ``(boxes (K, 5) [cx, cy, sx, sy, 0], heights
    (K,))``."""
    q = np.ceil(np.asarray(heights, dtype=float) / height_step - 1e-9).astype(np.int64)
    q[np.asarray(heights) <= 0] = 0
    done: list[tuple[int, int, int, int, int]] = []  # (row0, row1, col0, col1, level)
    open_runs: dict[tuple[int, int, int], int] = {}  # (col0, col1, level) -> row0
    for iy in range(q.shape[0] + 1):
        runs = set(_row_runs(q[iy]) if iy < q.shape[0] else [])
        for key in list(open_runs):
            if key not in runs:
                done.append((open_runs.pop(key), iy, *key))
        for key in runs:
            open_runs.setdefault(key, iy)
    rows = [
        ((c0 + c1) / 2 * resolution, (r0 + r1) / 2 * resolution, (c1 - c0) * resolution,
         (r1 - r0) * resolution, 0.0, level * height_step)
        for r0, r1, c0, c1, level in sorted(done)
    ]  # fmt: skip
    arr = np.array(rows, dtype=float).reshape(-1, 6)
    return arr[:, :5], arr[:, 5]


def _row_runs(row: np.ndarray) -> list[tuple[int, int, int]]:
    """``(col0, col1, level)`` of the runs of equal non-zero ``row`` values (col1 exclusive)."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], row, [0]])) != 0)
    out = []
    for a, b in pairwise(edges):
        if row[a] > 0:
            out.append((int(a), int(b), int(row[a])))
    return out
