"""End to end through a GADEN-like maze: the full-body robot walks the A* path of the clearance
navigation grid from the south-west corner to the far (north-east) corner."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.search.astar import astar_path, goal_cells
from quadgsl.search.synthetic import SyntheticField, SyntheticScenario
from quadgsl.sim import mission as M

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "terrain"))
from test_navgrid import maze_boxes

MAZE = SyntheticScenario(
    name="maze10x6",
    size=(10.0, 6.0),
    boxes=tuple(tuple(float(v) for v in b) for b in maze_boxes()),
    source_xyz=(9.55, 5.55, 0.3),
    starts={"sw": (0.4, 0.4)},
)


def maze_setup(cfg: M.MissionConfig | None = None) -> M.MissionSetup:
    return M.prepare_mission(MAZE, "random", "sw", cfg, field=SyntheticField(MAZE))


def test_the_maze_far_corner_is_reachable_on_the_mission_grid():
    setup = maze_setup()
    assert np.isfinite(setup.shortest_m) and setup.shortest_m > 40.0
    with pytest.raises(QuadgslError, match=r"no room|cannot be reached"):
        maze_setup(M.MissionConfig(nav_grid="dilate"))


@pytest.mark.slow
def test_the_robot_walks_the_maze_to_its_far_corner():
    setup = maze_setup(M.MissionConfig(max_steps=200, cell_timeout_s=30.0))
    goals = goal_cells(setup.occupancy, setup.source_cell)
    headings = astar_path(setup.occupancy, setup.start_cell, goals, setup.maps.moves)
    mission = M.Mission(setup)
    _, info = mission.reset(seed=0)
    for a in headings:
        assert info["action_mask"][a]
        _, _, terminated, truncated, info = mission.step(a)
        if terminated or truncated:
            break
    res = mission.result()
    assert res.reason == "success", (res.reason, res.steps, len(headings))
    assert res.steps == len(headings)
    assert res.path_length_m > 40.0
