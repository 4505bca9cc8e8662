"""Replayable missions: mission.npz holds the replay data, a re-simulation from it reproduces the
logged states, and quadgsl replay renders it."""

from __future__ import annotations

import numpy as np
import pytest

from quadgsl.sim import mission as M
from quadgsl.sim.replay import load_run, resimulate


@pytest.fixture(scope="module")
def mission_npz(tiny_field, tmp_path_factory):
    setup = M.prepare_mission(str(tiny_field), "random", "a", M.MissionConfig(max_steps=2))
    res = M.run_mission(setup, seed=0)
    path = tmp_path_factory.mktemp("mission") / "mission.npz"
    res.save_npz(path)
    return res, path


def test_mission_npz_resimulates_exactly(mission_npz):
    res, path = mission_npz
    run = load_run(path)
    assert run.meta["kind"] == "mission" and run.meta["scenario"] == "tiny"
    every = run.meta["state_every"]
    assert every == 5  # 20 Hz states, 100 Hz servo targets
    assert len(run.ctrl) == res.physics_steps // 5
    qpos, trunk = resimulate(run)
    assert np.abs(qpos - run.qpos).max() <= 1e-9
    # the mission's own trunk log (20 Hz from the launch) lies on the re-simulated path
    mission_t = run.t - run.meta["launch_t"]
    idx = [int(np.argmin(np.abs(mission_t - t))) for t in res.log_t]
    assert np.abs(mission_t[idx] - res.log_t).max() <= 1e-9
    assert np.abs(trunk[idx] - res.log_xyz).max() <= 1e-9


def test_mission_metrics_do_not_hold_the_replay(mission_npz):
    res, _ = mission_npz
    m = res.metrics()
    assert "replay" not in m and not any(k.startswith("replay_") for k in m)
