"""A navigation grid that fits the robot: exact clearance on a fine raster, decisions on cells.

The robot is a disc of radius ``radius`` (m; ``RobotParams().footprint_radius``). On a fine raster
of ``fine`` m the clearance of each pixel is its distance to the nearest obstacle pixel's edge (a
Euclidean distance transform, less half a pixel); the robot fits where the clearance is at least
``radius``. On the search grid of ``cell`` m (``(row, col) = (iy, ix)``, centres at
``((ix + 0.5) cell, (iy + 0.5) cell)``, world x east / y north, origin at the map's south-west
corner):

- a cell is free when the robot fits somewhere in it (:attr:`NavGrid.occupancy` False);
- its waypoint is the point the mission walks to: the centre when the robot fits there, else the
  fitting pixel of the cell with the most clearance (up to ``radius + WAYPOINT_SLACK``) nearest
  the centre;
- the move from a free cell to a free 8-neighbour is allowed when the straight segment between
  their waypoints keeps the clearance (:attr:`NavGrid.moves`, headings in the order of
  ``quadgsl.search.maps.HEADING_STEPS``: 0 east, counter-clockwise in 45° steps).

A passage of width ``w`` therefore stays open when ``w >= 2 radius`` (plus the raster's error,
below ``fine / 2``), whatever its alignment to the cells. The map border is not an obstacle, as
in :func:`quadgsl.terrain.occupancy.occupancy_grid`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from quadgsl.terrain.grid import grid_shape
from quadgsl.terrain.mesh import FootprintSource, rasterize_meshes
from quadgsl.terrain.occupancy import DEFAULT_CELL, rasterize_boxes

#: Fine raster (m) of the clearance: 2.5 cm keeps a 0.5 m corridor open to a 0.227 m robot.
NAV_FINE = 0.025
#: Clearance (m) beyond the radius a waypoint seeks when the cell centre does not fit.
WAYPOINT_SLACK = 0.05
#: The 8 cell steps ``(dx, dy)`` in heading order (0 east, counter-clockwise).
STEPS = ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1))


@dataclass(frozen=True)
class NavGrid:
    """The navigation grid of a map for a robot of footprint ``radius`` (module docstring).

    ``occupancy (ny, nx)`` bool (True: the robot fits nowhere in the cell); ``waypoints (ny, nx,
    2)`` world ``(x, y)`` m (the centre of a blocked cell); ``moves (ny, nx, 8)`` bool (heading
    ``k`` from the cell allowed; False off the map and into blocked cells); ``clearance (Ny, Nx)``
    m on the fine raster of ``fine`` m."""

    occupancy: np.ndarray
    waypoints: np.ndarray
    moves: np.ndarray
    clearance: np.ndarray
    cell: float
    fine: float
    radius: float


def clearance_map(
    size: tuple[float, float],
    boxes: np.ndarray,
    fine: float = NAV_FINE,
    meshes: Sequence[FootprintSource] = (),
) -> np.ndarray:
    """Clearance (m) ``(Ny, Nx)`` of each ``fine`` m pixel of a ``size`` m map: distance from the
    pixel centre to the nearest obstacle pixel's edge (``inf`` on a map without obstacles, 0
    inside obstacles). ``boxes (K, 5)`` ``[cx, cy, sx, sy, yaw]``; ``meshes`` rasterise their own
    footprint."""
    mask = rasterize_boxes(size, boxes, fine)
    if meshes:
        mask |= rasterize_meshes(meshes, mask.shape, fine)
    if not mask.any():
        return np.full(mask.shape, np.inf)
    dist = ndimage.distance_transform_edt(~mask) * fine - fine / 2
    return np.asarray(np.where(mask, 0.0, np.maximum(dist, 0.0)))


def navigation_grid(
    size: tuple[float, float],
    boxes: np.ndarray,
    radius: float,
    cell: float = DEFAULT_CELL,
    fine: float = NAV_FINE,
    meshes: Sequence[FootprintSource] = (),
) -> NavGrid:
    """The :class:`NavGrid` of a ``size = (Lx, Ly)`` m map for a robot of footprint ``radius`` m
    on ``cell`` m cells (``fine`` is adjusted to divide ``cell``)."""
    ny, nx = grid_shape(size, cell)
    k = max(1, int(round(cell / fine)))
    fine = cell / k
    clear = clearance_map((nx * cell, ny * cell), boxes, fine, meshes)
    fits = clear >= radius
    occ = np.asarray(~fits.reshape(ny, k, nx, k).any(axis=(1, 3)))
    way = _waypoints(clear, fits, occ, cell, k, radius)
    moves = _moves(clear, occ, way, cell, fine, radius)
    return NavGrid(occ, way, moves, clear, float(cell), float(fine), float(radius))


def _waypoints(
    clear: np.ndarray, fits: np.ndarray, occ: np.ndarray, cell: float, k: int, radius: float
) -> np.ndarray:
    """``(ny, nx, 2)`` waypoints (module docstring)."""
    ny, nx = occ.shape
    fine = cell / k
    iy, ix = np.mgrid[0:ny, 0:nx]
    way = np.stack([(ix + 0.5) * cell, (iy + 0.5) * cell], axis=-1).astype(float)
    centre_fits = _clearance_at(clear, way[..., 0], way[..., 1], fine) >= radius
    off = np.argwhere(~occ & ~centre_fits)
    offs = (np.arange(k) + 0.5) * fine
    for cy, cx in off:
        sub_c = clear[cy * k : (cy + 1) * k, cx * k : (cx + 1) * k]
        sub_f = fits[cy * k : (cy + 1) * k, cx * k : (cx + 1) * k]
        best = min(float(sub_c[sub_f].max()), radius + WAYPOINT_SLACK)
        jy, jx = np.nonzero(sub_f & (sub_c >= best - 1e-9))
        d2 = (offs[jx] - cell / 2) ** 2 + (offs[jy] - cell / 2) ** 2
        j = int(np.argmin(d2))
        way[cy, cx] = (cx * cell + offs[jx[j]], cy * cell + offs[jy[j]])
    return way


def _clearance_at(clear: np.ndarray, x: np.ndarray, y: np.ndarray, fine: float) -> np.ndarray:
    """Clearance (m) of the pixel holding each world point (clamped to the raster)."""
    ny, nx = clear.shape
    ix = np.clip(np.floor(np.asarray(x) / fine).astype(np.int64), 0, nx - 1)
    iy = np.clip(np.floor(np.asarray(y) / fine).astype(np.int64), 0, ny - 1)
    out: np.ndarray = clear[iy, ix]
    return out


def _moves(
    clear: np.ndarray, occ: np.ndarray, way: np.ndarray, cell: float, fine: float, radius: float
) -> np.ndarray:
    """``(ny, nx, 8)`` allowed moves: free neighbour and the waypoint-to-waypoint segment clear
    (sampled at most ``fine / 2`` apart: a segment is at most ``2 √2 cell`` long)."""
    ny, nx = occ.shape
    moves = np.zeros((ny, nx, 8), dtype=bool)
    t = np.linspace(0.0, 1.0, int(np.ceil(2 * np.sqrt(2) * cell / (fine / 2))) + 1)
    for h, (dx, dy) in enumerate(STEPS):
        y0, y1 = max(0, -dy), ny - max(0, dy)
        x0, x1 = max(0, -dx), nx - max(0, dx)
        a = way[y0:y1, x0:x1]
        b = way[y0 + dy : y1 + dy, x0 + dx : x1 + dx]
        ok = ~occ[y0:y1, x0:x1] & ~occ[y0 + dy : y1 + dy, x0 + dx : x1 + dx]
        seg = a[..., None, :] + (b - a)[..., None, :] * t[:, None]
        clear_seg = _clearance_at(clear, seg[..., 0], seg[..., 1], fine) >= radius
        moves[y0:y1, x0:x1, h] = ok & clear_seg.all(axis=-1)
    return moves
