"""``state = ideal | estimated``: what the controller and the mission logic read."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.search.synthetic import SyntheticField
from quadgsl.sim import mission as M
from quadgsl.sim.walk import run_walk
from tests.sim.test_mission import TINY


def _setup(cfg: M.MissionConfig) -> M.MissionSetup:
    return M.prepare_mission(TINY, "random", "a", cfg, field=SyntheticField(TINY))


def test_ideal_state_reads_the_truth():
    m = M.Mission(_setup(M.MissionConfig(state="ideal", max_steps=1)))
    m.reset(seed=0)
    assert m.pose_error is None and m.body.estimator is None
    assert m.body.state.velocity is m.body._vel  # the velocimeter itself


def test_estimated_state_walks_to_the_believed_cell_centre():
    """A fixed 0.2 m / -0.1 m believed-pose error: the robot stops where it *believes* the cell
    centre is, so its true position is off by the error; success is judged on the truth."""
    cfg = M.MissionConfig(pose_sigma_xy=0.2, pose_tau_s=3600.0, max_steps=2)
    m = M.Mission(_setup(cfg))
    m.reset(seed=1)
    assert m.body.estimator is not None and m.pose_error is not None
    m.pose_error.error[:] = (0.2, -0.1, 0.0)
    m.step(4)  # west
    centre = M.cell_centre(m.cell, cfg.cell)
    true_xy = m.world.data.xpos[m.world.trunk_body_id][:2]
    believed = true_xy + m.pose_error.error[:2]
    assert math.dist(believed, centre) < 2 * cfg.arrive_tolerance
    assert math.dist(true_xy, centre) > 0.15
    assert m.true_cell() == M.cell_of(true_xy, cfg.cell)


def test_walk_state_is_checked_and_changes_what_the_controller_reads():
    with pytest.raises(QuadgslError, match="state='perfect'"):
        run_walk("flat", (0.2, 0.0, 0.0), 1.0, state="perfect")
    a = run_walk("flat", (0.2, 0.0, 0.0), 1.0, seed=2, state="ideal").logs
    b = run_walk("flat", (0.2, 0.0, 0.0), 1.0, seed=2, state="estimated").logs
    c = run_walk("flat", (0.2, 0.0, 0.0), 1.0, seed=2, state="estimated").logs
    assert np.array_equal(a["t"], b["t"])
    assert not np.array_equal(a["x"], b["x"])  # the controller read other numbers
    assert np.array_equal(b["x"], c["x"])  # same seed, same noise


@pytest.mark.slow
def test_estimated_walk_tracks_the_command_without_falling():
    m = run_walk("rough", (0.2, 0.0, 0.0), 12.0, seed=0, state="estimated").metrics
    assert not m["fell"]
    assert abs(m["speed_ratio"] - 1.0) <= 0.15
