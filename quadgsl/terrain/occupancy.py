"""2-D occupancy grids of a map, obstacles optionally dilated by the robot's footprint.

:func:`occupancy_grid` is the one occupancy builder and :func:`rasterize_boxes` (with
:func:`quadgsl.terrain.mesh.rasterize_meshes`) the one rasteriser: scenarios, terrain maps,
fields, the search grids and the clearance navigation grid (:mod:`quadgsl.terrain.navgrid`) all
reduce to them. Conventions (docs/design.md): grid index ``(row, col) = (iy, ix)``; cell
centres at ``((ix + 0.5) * cell, (iy + 0.5) * cell)`` in the world frame whose origin is the map's
south-west corner (x east, y north).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import ndimage

from quadgsl.terrain.grid import cell_centres, grid_shape
from quadgsl.terrain.mesh import FootprintSource, rasterize_meshes

__all__ = [
    "DEFAULT_CELL",
    "DEFAULT_FINE",
    "ROBOT_FOOTPRINT_RADIUS",
    "grid_shape",
    "occupancy_grid",
    "rasterize_boxes",
]

#: Default navigation cell (m): the reference paper grids its 15 m arenas into 0.5 m cells.
DEFAULT_CELL = 0.5

#: Target cell (m) of the fine raster obstacles are drawn on before the coarse cells are taken.
DEFAULT_FINE = 0.05

#: Footprint radius (m) of the default robot: ``RobotParams().footprint_radius`` of
#: :mod:`quadgsl.robot.params`, a layer above terrain; tests/terrain/test_terrain.py checks that
#: the two agree.
ROBOT_FOOTPRINT_RADIUS = 0.22666297918595368


def rasterize_boxes(size: tuple[float, float], boxes: np.ndarray, resolution: float) -> np.ndarray:
    """Boolean mask ``(ny, nx)`` at ``resolution`` m: True where a cell centre lies inside a box.

    ``boxes``: array ``(K, 5)`` of ``[cx, cy, sx, sy, yaw]`` — centre (m), full side lengths (m) and
    yaw (rad) in the world frame.
    """
    shape = grid_shape(size, resolution)
    mask = np.zeros(shape, dtype=bool)
    boxes = np.asarray(boxes, dtype=float).reshape(-1, 5)
    if len(boxes) == 0:
        return mask
    gx, gy = cell_centres(shape, resolution)
    for cx, cy, sx, sy, yaw in boxes:
        c, s = np.cos(yaw), np.sin(yaw)
        dx, dy = gx - cx, gy - cy
        lx = c * dx + s * dy
        ly = -s * dx + c * dy
        mask |= (np.abs(lx) <= sx / 2) & (np.abs(ly) <= sy / 2)
    return mask


def occupancy_grid(
    size: tuple[float, float],
    boxes: np.ndarray,
    cell: float = DEFAULT_CELL,
    dilate_radius: float = 0.0,
    fine: float = DEFAULT_FINE,
    meshes: Sequence[FootprintSource] = (),
) -> np.ndarray:
    """Navigation occupancy ``(ny, nx)`` bool of a ``size = (Lx, Ly)`` m map: True where blocked.

    ``boxes``: ``(K, 5)`` rows ``[cx, cy, sx, sy, yaw]`` (m, rad); ``meshes``: STL obstacles that
    rasterise their own footprint (:class:`quadgsl.terrain.mesh.MeshObstacle`,
    :class:`quadgsl.scenario.Mesh`). Obstacles are rasterised on a fine grid of ``cell / k`` m
    (``k = round(cell / fine)``), dilated by ``dilate_radius`` (the robot's footprint radius, m)
    with a Euclidean distance transform, and a coarse cell is blocked when any fine cell inside it
    is. The map border is not marked: leaving the map is handled by the environment.
    """
    ny, nx = grid_shape(size, cell)
    k = max(1, int(round(cell / fine)))
    fine = cell / k
    mask = rasterize_boxes((nx * cell, ny * cell), boxes, fine)
    if meshes:
        mask |= rasterize_meshes(meshes, mask.shape, fine)
    if dilate_radius > 0 and mask.any():
        dist = ndimage.distance_transform_edt(~mask) * fine
        mask = dist <= dilate_radius
    return np.asarray(mask.reshape(ny, k, nx, k).any(axis=(1, 3)))
