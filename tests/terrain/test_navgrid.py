"""The navigation grid that fits the robot: exact clearance against the footprint radius, decisions
on 0.5 m cells (corridors, an unaligned passage, a GADEN-like maze)."""

from __future__ import annotations

import numpy as np
import pytest

from quadgsl.search.astar import astar, reachable_mask
from quadgsl.terrain.navgrid import STEPS, clearance_map, navigation_grid
from quadgsl.terrain.occupancy import ROBOT_FOOTPRINT_RADIUS, occupancy_grid

R = ROBOT_FOOTPRINT_RADIUS


def corridor(width: float, centre_y: float = 3.0, length: float = 6.0) -> np.ndarray:
    """Two 0.3 m walls along x leaving a ``width`` m corridor centred on ``y = centre_y``."""
    wall = 0.3
    return np.array(
        [
            [length / 2, centre_y + width / 2 + wall / 2, length, wall, 0.0],
            [length / 2, centre_y - width / 2 - wall / 2, length, wall, 0.0],
        ]
    )


def maze_boxes() -> np.ndarray:
    """A GADEN-like 10 m x 6 m maze: 0.1 m walls round the map and eight inner walls leaving nine
    1 m corridors along y, joined by 1 m gaps alternately at the north and south ends."""
    t, lx, ly, gap = 0.1, 10.0, 6.0, 1.0
    boxes = [
        [lx / 2, t / 2, lx, t, 0.0],
        [lx / 2, ly - t / 2, lx, t, 0.0],
        [t / 2, ly / 2, t, ly, 0.0],
        [lx - t / 2, ly / 2, t, ly, 0.0],
    ]
    length = ly - 2 * t - gap
    for k in range(8):
        x = t + (k + 1) * 1.0 + k * t + t / 2  # wall k right of corridor k
        y = t + length / 2 if k % 2 == 0 else ly - t - length / 2  # gap north, then south
        boxes.append([x, y, t, length, 0.0])
    return np.array(boxes)


def test_a_half_metre_corridor_is_open_and_a_quarter_metre_one_is_not():
    for centre in (3.0, 3.1, 3.25):  # on a cell edge, off it, on a cell centre
        nav = navigation_grid((6.0, 6.0), corridor(0.5, centre), R)
        iy = int(np.floor(centre / 0.5))
        rows = [r for r in (iy - 1, iy, iy + 1) if not nav.occupancy[r, 1:11].any()]
        assert rows, centre
        row = rows[0]
        assert nav.moves[row, 1:10, 0].all() and nav.moves[row, 2:11, 4].all()
        for ix in range(1, 11):  # the robot walks to points with clearance
            y = nav.waypoints[row, ix, 1]
            assert abs(y - centre) <= 0.5 / 2 - R + 1e-9
    closed = navigation_grid((6.0, 6.0), corridor(0.25), R)
    assert closed.occupancy[5:7, 1:11].all()  # the two rows inside the walls
    # the dilation grid closes the 0.5 m corridor too
    assert occupancy_grid((6.0, 6.0), corridor(0.5), 0.5, R)[5:7, 1:11].all()


def test_clearance_is_the_distance_to_the_nearest_obstacle():
    boxes = np.array([[1.0, 1.0, 0.2, 0.2, 0.0]])
    clear = clearance_map((2.0, 2.0), boxes, 0.025)
    # a pixel centre 0.4125 m east of the box face
    iy, ix = 40, int((1.1 + 0.4125) / 0.025)
    assert clear[iy, ix] == pytest.approx(0.4125, abs=0.0125)
    assert clear[40, 40] == 0.0
    assert np.isinf(clearance_map((2.0, 2.0), np.zeros((0, 5)))).all()


def test_waypoints_are_centres_where_the_robot_fits_there():
    nav = navigation_grid((4.0, 4.0), np.array([[2.0, 2.0, 0.3, 0.3, 0.3]]), R)
    iy, ix = np.mgrid[0:8, 0:8]
    centres = np.stack([(ix + 0.5) * 0.5, (iy + 0.5) * 0.5], axis=-1)
    far = np.hypot(centres[..., 0] - 2.0, centres[..., 1] - 2.0) > 0.6
    np.testing.assert_array_equal(nav.waypoints[far], centres[far])
    assert not nav.occupancy.any()  # a 0.3 m block leaves room in every cell it touches


def test_moves_are_symmetric_and_only_between_free_cells():
    nav = navigation_grid((10.0, 6.0), maze_boxes(), R)
    ny, nx = nav.occupancy.shape
    for h, (dx, dy) in enumerate(STEPS):
        back = STEPS.index((-dx, -dy))
        for iy, ix in np.argwhere(nav.moves[..., h]):
            n = (iy + dy, ix + dx)
            assert 0 <= n[0] < ny and 0 <= n[1] < nx and not nav.occupancy[n]
            assert nav.moves[n[0], n[1], back]


def test_every_free_cell_of_a_gaden_like_maze_is_reachable():
    nav = navigation_grid((10.0, 6.0), maze_boxes(), R)
    free = ~nav.occupancy
    assert free.sum() >= 9 * 10  # every corridor keeps its 0.5 m cells
    start, corner = (0, 0), (11, 19)  # south-west and north-east corner cells
    assert free[start] and free[corner]
    reach = reachable_mask(nav.occupancy, start, nav.moves)
    np.testing.assert_array_equal(reach, free)
    path = astar(nav.occupancy, start, [corner], nav.moves)
    assert np.isfinite(path) and path * 0.5 > 9 * 4.5  # the serpentine, not a short cut
    # the dilation grid closes most of the maze's cells
    old = occupancy_grid((10.0, 6.0), maze_boxes(), 0.5, R)
    assert old[start] and old[corner] and (~old).sum() < free.sum() / 4
