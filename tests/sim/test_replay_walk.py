"""Replayable walks: the recorder leaves the walk unchanged, a re-simulation from the logged
initial state and servo targets reproduces the logged trunk trajectory, logs without replay data
give a clear error, and the CLI writes, re-simulates and re-renders a log."""

from __future__ import annotations

import json

import mediapy
import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.cli import main
from quadgsl.sim.replay import (
    KEYS,
    PREFIX,
    load_run,
    resimulate,
    run_from_arrays,
    terrain_from_dict,
    terrain_to_dict,
)
from quadgsl.sim.replay_video import frame_indices
from quadgsl.sim.walk import run_walk
from quadgsl.terrain import TerrainSpec
from quadgsl.terrain.mesh import MeshObstacle


@pytest.fixture(scope="module")
def rough_walk():
    return run_walk("rough", (0.1, 0.05, 0.2), 2.0, 3, replay=True)


def test_resimulation_reproduces_the_logged_trunk_trajectory(rough_walk):
    run = run_from_arrays(rough_walk.logs)
    qpos, trunk = resimulate(run)
    logged = np.column_stack([rough_walk.logs[k] for k in ("x", "y", "z")])
    assert qpos.shape == run.qpos.shape == (200, 19)
    assert np.abs(trunk - logged).max() <= 1e-9
    assert np.abs(qpos - run.qpos).max() <= 1e-9
    assert run.ctrl.shape == (200, 12) and run.force.shape == (200, 12)
    assert run.contacts.any() and not run.contacts.all()


def test_recording_leaves_the_walk_unchanged(rough_walk):
    plain = run_walk("rough", (0.1, 0.05, 0.2), 2.0, 3)
    for k, v in plain.logs.items():
        np.testing.assert_array_equal(v, rough_walk.logs[k], err_msg=k)
    assert not any(k.startswith(PREFIX) for k in plain.logs)


def test_the_meta_identifies_the_model(rough_walk):
    run = run_from_arrays(rough_walk.logs)
    assert run.meta["kind"] == "walk" and run.meta["seed"] == 3
    assert run.meta["dt"] == 0.01 and run.meta["timestep"] == 0.002
    world = run.build_world()
    assert run.same_model(world)
    run.meta["model_sha256"] = "0" * 64
    with pytest.raises(QuadgslError, match="differs from the recorded one"):
        resimulate(run)


def test_terrain_round_trip():
    spec = TerrainSpec(
        size=(5.0, 4.0),
        kind="rough",
        seed=7,
        boxes=((1.0, 1.0, 0.3, 0.4, 0.2),),
        box_heights=(0.5,),
        meshes=(MeshObstacle("rock.stl", 3.0, 2.0, 0.0, 0.5, 1.0),),
    )
    again = terrain_from_dict(json.loads(json.dumps(terrain_to_dict(spec))))
    assert again == spec


def test_a_log_without_replay_data_is_refused(tmp_path):
    old = tmp_path / "old.npz"
    np.savez(old, t=np.zeros(3), x=np.zeros(3))
    with pytest.raises(QuadgslError, match="no replay data"):
        load_run(old)
    with pytest.raises(QuadgslError, match="does not exist"):
        load_run(tmp_path / "missing.npz")


def test_a_newer_format_is_refused(rough_walk):
    arrays = dict(rough_walk.logs)
    meta = json.loads(str(arrays[PREFIX + "meta_json"][()]))
    meta["format"] = 99
    arrays[PREFIX + "meta_json"] = np.array(json.dumps(meta))
    with pytest.raises(QuadgslError, match="newer"):
        run_from_arrays(arrays)
    assert all(PREFIX + k in arrays for k in KEYS)


def test_frame_indices_pick_the_tick_at_or_before_each_frame():
    t = np.arange(1, 101) * 0.01  # 100 Hz log from 0.01 s
    idx = frame_indices(t, 30.0, 1.0)
    assert len(idx) == 30 and idx[0] == 0
    assert np.all(t[idx] <= t[0] + np.arange(30) / 30.0 + 1e-9)
    assert len(frame_indices(t, 30.0, 2.0)) == 15


def test_view_without_a_display_exits_non_zero(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert main(["view", "flat"]) != 0
    err = capsys.readouterr().err
    assert "needs a display" in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_cli_walk_log_replay_check_and_video(tmp_path, capsys):
    log = tmp_path / "walk.npz"
    assert main(["walk", "--terrain", "rough", "--seconds", "1", "--log", str(log), "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    contacts = tmp_path / "walk_contacts.png"
    assert out["files"]["contacts"] == str(contacts) and contacts.stat().st_size > 1000
    video = tmp_path / "r.mp4"
    assert main(["replay", str(log), "--check", "--video", str(video), "--json"]) == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert res["resim_max_trunk_error_m"] <= 1e-9 and res["model_matches"]
    frames = mediapy.read_video(str(video))
    assert len(frames) == res["frames"] == 30
    assert frames.shape[1:] == (480, 640, 3)


def test_cli_replay_of_an_old_log_is_one_line(tmp_path, capsys):
    old = tmp_path / "old.npz"
    np.savez(old, t=np.zeros(3))
    assert main(["replay", str(old)]) != 0
    err = capsys.readouterr().err.strip()
    assert "no replay data" in err and len(err.splitlines()) == 1
