"""Obstacles from STL meshes (loaded and validated with trimesh).

A :class:`MeshObstacle` places a mesh file in the world frame: its own origin goes to
``(x, y, z)`` after scaling by ``scale`` and turning by ``yaw`` about +z. MuJoCo collides with the
convex hull of a mesh, so the occupancy footprint is the convex hull of the placed vertices
projected on the ground — the same shape the robot bumps into.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from quadgsl import QuadgslError


@dataclass(frozen=True)
class MeshObstacle:
    """An STL obstacle: file, placement (m, rad) and uniform scale."""

    path: str
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    yaw: float = 0.0
    #: Uniform scale applied to the file's coordinates (e.g. 0.001 for a file in millimetres).
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not (self.scale > 0 and np.isfinite(self.scale)):
            raise QuadgslError(f"mesh {self.path}: scale must be positive, got {self.scale}")

    def local_geometry(self) -> tuple[np.ndarray, np.ndarray]:
        """``(vertices (V, 3) scaled, faces (F, 3) int)`` in the mesh's own frame."""
        verts, faces = load_stl(self.path)
        return verts * self.scale, faces

    def world_vertices(self) -> np.ndarray:
        """(V, 3) vertices placed in the world frame."""
        verts, _ = self.local_geometry()
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return verts @ rot.T + np.array([self.x, self.y, self.z])

    def footprint(self) -> np.ndarray:
        """(H, 2) counter-clockwise convex hull of the placed mesh on the ground (world x, y)."""
        return _placed(self, _mtime(self.path))[0]

    def top(self) -> float:
        """Highest z (m) of the placed mesh."""
        return _placed(self, _mtime(self.path))[1]


def _mtime(path: str) -> float:
    try:
        return Path(path).stat().st_mtime
    except OSError:
        return -1.0  # load_stl then raises the user-facing error


@lru_cache(maxsize=256)
def _placed(mesh: MeshObstacle, mtime: float) -> tuple[np.ndarray, float]:
    """Footprint hull and top of a placed mesh (cached per placement and file version)."""
    verts = mesh.world_vertices()
    hull = convex_hull_2d(verts[:, :2])
    hull.setflags(write=False)
    return hull, float(verts[:, 2].max())


@lru_cache(maxsize=32)
def _load_stl_cached(path: str, mtime: float) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    p = Path(path)
    try:
        mesh = trimesh.load(p, file_type="stl", force="mesh")
    except Exception as exc:  # trimesh raises many types for corrupt files
        raise QuadgslError(f"{path}: cannot read STL mesh: {exc}") from None
    verts = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=float)
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64)
    if len(faces) == 0 or len(verts) < 4:
        raise QuadgslError(f"{path}: STL mesh has no triangles")
    if not np.isfinite(verts).all():
        raise QuadgslError(f"{path}: STL mesh has non-finite vertices")
    extent = verts.max(axis=0) - verts.min(axis=0)
    if (extent <= 0).any():
        raise QuadgslError(f"{path}: STL mesh is flat (extent {extent.tolist()}), not a solid")
    verts.setflags(write=False)
    faces.setflags(write=False)
    return verts, faces


def load_stl(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read an STL file (ASCII or binary): ``(vertices (V, 3), faces (F, 3))``; a missing or malformed
    file raises :class:`QuadgslError` naming it."""
    p = Path(path)
    if not p.is_file():
        raise QuadgslError(f"{p}: STL mesh file not found")
    return _load_stl_cached(str(p.resolve()), p.stat().st_mtime)


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """(H, 2) counter-clockwise convex hull of ``points (N, 2)``."""
    from scipy.spatial import ConvexHull, QhullError

    pts = np.unique(np.asarray(points, dtype=float).reshape(-1, 2), axis=0)
    if len(pts) < 3:
        return pts
    try:
        hull = ConvexHull(pts)
    except QhullError:  # collinear footprint (a wall seen edge-on): no area
        return pts[[0, -1]]
    return pts[hull.vertices]  # scipy lists 2-D hull vertices counter-clockwise


def inside_convex(poly: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Boolean mask (shape of ``x``): points inside (or on) the counter-clockwise polygon ``poly``."""
    inside = np.ones(np.shape(x), dtype=bool)
    n = len(poly)
    if n < 3:
        return np.zeros(np.shape(x), dtype=bool)
    for i in range(n):
        (ax, ay), (bx, by) = poly[i], poly[(i + 1) % n]
        inside &= (bx - ax) * (y - ay) - (by - ay) * (x - ax) >= -1e-12
    return inside


def rasterize_meshes(
    meshes: tuple[MeshObstacle, ...], shape: tuple[int, int], resolution: float
) -> np.ndarray:
    """Boolean mask ``(ny, nx)`` at ``resolution`` m: True where a cell centre lies in a footprint."""
    ny, nx = shape
    mask = np.zeros((ny, nx), dtype=bool)
    if not meshes:
        return mask
    gx, gy = np.meshgrid((np.arange(nx) + 0.5) * resolution, (np.arange(ny) + 0.5) * resolution)
    for m in meshes:
        mask |= inside_convex(m.footprint(), gx, gy)
    return mask
