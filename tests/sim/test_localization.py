"""The believed pose: an Ornstein-Uhlenbeck error of the stated σ, and its modelled range."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.cli import main
from quadgsl.sim.localization import MAX_SIGMA_XY, PoseError, check_pose_noise, check_state
from quadgsl.sim.mission_config import MissionConfig
from quadgsl.sim.report import mission_config


@pytest.mark.parametrize(
    "sigma_xy, yaw_deg, tau, match",
    [
        (0.6, 2.0, 5.0, r"pose_sigma_xy=0.6 m .*\[0, 0.5\]"),
        (-0.01, 2.0, 5.0, "pose_sigma_xy"),
        (float("nan"), 2.0, 5.0, "pose_sigma_xy"),
        (0.05, 31.0, 5.0, r"pose_sigma_yaw_deg=31.0 deg .*\[0, 30.0\]"),
        (0.05, 2.0, 0.0, "pose_tau_s"),
    ],
)
def test_pose_noise_outside_the_modelled_range_is_refused(sigma_xy, yaw_deg, tau, match):
    with pytest.raises(QuadgslError, match=match):
        check_pose_noise(sigma_xy, yaw_deg, tau)
    with pytest.raises(QuadgslError, match=r"mission\.pose_"):
        MissionConfig(pose_sigma_xy=sigma_xy, pose_sigma_yaw_deg=yaw_deg, pose_tau_s=tau)


def test_state_names():
    assert check_state("ideal") == "ideal"
    with pytest.raises(QuadgslError, match=r"mission\.state='exact'.*ideal, estimated"):
        MissionConfig(state="exact")
    assert MissionConfig().state == "estimated"
    cfg = mission_config({"state": "ideal", "pose_sigma_xy": "0.2"})
    assert cfg.state == "ideal" and cfg.pose_sigma_xy == 0.2
    with pytest.raises(QuadgslError, match=str(MAX_SIGMA_XY)):
        mission_config({"pose_sigma_xy": "0.7"})


def test_cli_reports_a_pose_noise_level_out_of_range_in_one_line(capsys):
    args = ["run", "--scenario", "lab", "--start", "exp1", "--set", "mission.pose_sigma_xy=-1"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pose_sigma_xy" in err[0] and "[0, 0.5]" in err[0]


def test_pose_error_has_the_stated_sigma_and_correlation():
    sigma, yaw, tau, dt = 0.1, math.radians(2.0), 0.5, 0.01
    pe = PoseError(sigma, yaw, tau, dt, np.random.default_rng(0))
    e = np.empty((40_000, 3))
    for k in range(len(e)):
        pe.step()
        e[k] = pe.error
    assert e[:, :2].std(axis=0) == pytest.approx([sigma, sigma], rel=0.1)
    assert e[:, 2].std() == pytest.approx(yaw, rel=0.1)
    lag = int(tau / dt)  # the autocorrelation at one correlation time is 1/e
    r = np.corrcoef(e[:-lag, 0], e[lag:, 0])[0, 1]
    assert r == pytest.approx(math.exp(-1.0), abs=0.1)
    x, y, th = pe.believed(1.0, 2.0, 0.3)
    assert (x - 1.0, y - 2.0, th - 0.3) == pytest.approx(tuple(pe.error))


def test_zero_pose_error_stays_zero():
    pe = PoseError(0.0, 0.0, 5.0, 0.01, np.random.default_rng(1))
    for _ in range(2000):
        pe.step()
    assert pe.believed(1.5, -0.5, 0.1) == (1.5, -0.5, 0.1)
