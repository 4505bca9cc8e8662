"""A physics fault reached through the CLI (an impossible start velocity, the
``QUADGSL_TEST_INITIAL_VELOCITY`` hook): one clear error, exit status 2, nothing written."""

from __future__ import annotations

from pathlib import Path

import pytest

from quadgsl import QuadgslError
from quadgsl.cli import main
from quadgsl.robot.world import build_world
from quadgsl.sim.faults import INITIAL_VELOCITY_ENV, MAX_TRUNK_SPEED, trunk_speed_fault
from quadgsl.sim.walk import run_walk

#: MuJoCo resets the state by itself; far beyond any robot with no MuJoCo warning.
VELOCITIES = ("0,0,1e12", "0,0,1e3")


def one_error_line(err: str, command: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.startswith(f"quadgsl {command}:")]
    assert len(lines) == 1 and "error: simulation diverged" in lines[0], err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("velocity", VELOCITIES)
def test_walk_with_an_impossible_start_velocity_is_one_error_and_writes_nothing(
    velocity: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setenv(INITIAL_VELOCITY_ENV, velocity)
    log = tmp_path / "walk.npz"
    rc = main(["walk", "--seconds", "2", "--no-progress", "--log", str(log), "--json"])
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    line = one_error_line(err, "walk")
    assert ("mjWARN_BADQ" in line) == (velocity == "0,0,1e12")
    assert list(tmp_path.iterdir()) == []


def test_run_with_an_impossible_start_velocity_writes_no_video_and_no_run_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv(INITIAL_VELOCITY_ENV, "0,0,1e3")
    argv = ["run", "--scenario", "test_00", "--policy", "random", "--start", "1,1"]
    argv += ["--max-steps", "2", "--no-progress", "--json"]
    argv += ["--video", str(tmp_path / "v.mp4"), "--out", str(tmp_path / "run")]
    rc = main(argv)
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    assert "above the physical limit" in one_error_line(err, "run")
    assert list(tmp_path.iterdir()) == []


def test_the_hook_is_checked_and_does_nothing_unset(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(INITIAL_VELOCITY_ENV, "1,2")
    with pytest.raises(QuadgslError, match="VX,VY,VZ"):
        run_walk(seconds=0.1)
    monkeypatch.delenv(INITIAL_VELOCITY_ENV)
    res = run_walk(seconds=0.2)
    assert not res.metrics["fell"]


def test_trunk_speed_fault_names_the_speed_and_the_limit() -> None:
    world = build_world()
    world.reset()
    assert trunk_speed_fault(world) == ""
    a = world.root_qvel_adr
    world.data.qvel[a : a + 3] = (0.0, 3.0 * MAX_TRUNK_SPEED, 0.0)
    assert trunk_speed_fault(world) == (
        f"the trunk moves at 60 m/s, above the physical limit {MAX_TRUNK_SPEED} m/s"
    )
    world.data.qvel[a] = float("nan")
    assert trunk_speed_fault(world) == ""  # NaN: the walker's finiteness check reports it


def test_mujoco_warning_is_not_printed_beside_the_error(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    caplog: pytest.LogCaptureFixture,
) -> None:
    """MuJoCo's own warning (dm_control logs it through absl) is named in the one error line,
    so the CLI does not also print it as a ``WARNING:absl:`` line."""
    monkeypatch.setenv(INITIAL_VELOCITY_ENV, "0,0,1e12")
    with caplog.at_level("WARNING"):
        rc = main(["walk", "--seconds", "1", "--no-progress"])
    _, err = capsys.readouterr()
    assert rc == 2 and "mjWARN_BADQ" in one_error_line(err, "walk")
    assert not [r for r in caplog.records if "simulation is unstable" in r.getMessage()]
