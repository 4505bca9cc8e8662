"""Body PID: sign conventions (levels the trunk), integral holds, anti-windup and output limits."""

import math

import numpy as np
import pytest

from quadgsl.control.body import BodyPID, rotate_point, tilt_matrix
from quadgsl.control.config import BodyPIDConfig

DT = 0.01


def test_rotated_feet_level_a_tilted_trunk():
    """Feet rotated by the tilt are where level-trunk feet would be: correction = tilt levels it."""
    roll, pitch = 0.1, -0.07
    R = np.array(tilt_matrix(roll, pitch)).reshape(3, 3)
    # a trunk tilted by R_y(pitch) R_x(roll): its feet on level ground are R^T (level feet)
    level_feet = np.array([[0.12, 0.11, -0.17], [-0.12, -0.11, -0.17]])
    tilted_body_feet = level_feet @ R  # = (R^T p) rows
    np.testing.assert_allclose([rotate_point(tuple(R.ravel()), *p) for p in tilted_body_feet], level_feet,
                               atol=1e-12)
    # roll > 0 (left side up) shortens the left legs; pitch > 0 (nose down) lengthens the front legs
    left = rotate_point(tilt_matrix(0.1, 0.0), 0.0, 0.11, -0.17)
    assert left[2] > -0.17
    front = rotate_point(tilt_matrix(0.0, 0.1), 0.12, 0.0, -0.17)
    assert front[2] < -0.17


def test_pid_integral_cancels_a_constant_tilt_plant():
    """A plant whose tilt is slope − correction settles level with zero steady-state error."""
    pid = BodyPID(BodyPIDConfig(kp=0.5, ki=3.0, kd=0.0, roll_scale=1.0, pitch_scale=1.0), DT)
    slope_r, slope_p = 0.08, -0.05
    ur = up = 0.0
    for _ in range(1000):
        ur, up = pid.update(slope_r - ur, slope_p - up, 0.0, 0.0)
    assert ur == pytest.approx(slope_r, abs=1e-3)
    assert up == pytest.approx(slope_p, abs=1e-3)


def test_output_limit_and_anti_windup():
    cfg = BodyPIDConfig(kp=1.0, ki=10.0, kd=0.0, integral_limit=0.3, output_limit=0.2, filter_tau=0.0, roll_scale=1.0,
                        pitch_scale=1.0)
    pid = BodyPID(cfg, DT)
    for _ in range(500):  # a huge persistent error saturates the output
        ur, _ = pid.update(1.0, 0.0, 0.0, 0.0)
        assert abs(ur) <= cfg.output_limit + 1e-12
    assert pid.i_roll <= cfg.integral_limit + 1e-12
    # windup would keep the output saturated long after the error reverses: it must recover fast
    steps = 0
    while pid.update(-0.05, 0.0, 0.0, 0.0)[0] > 0.0:
        steps += 1
        assert steps < 60


def test_derivative_uses_the_gyro_rate():
    cfg = BodyPIDConfig(kp=0.0, ki=0.0, kd=0.1, filter_tau=0.0, roll_scale=1.0, pitch_scale=1.0)
    pid = BodyPID(cfg, DT)
    ur, up = pid.update(0.0, 0.0, 1.0, -2.0)
    assert (ur, up) == pytest.approx((0.1, -0.2))
    pid.reset()
    assert pid.update(0.0, 0.0, 0.0, 0.0) == (0.0, 0.0)


def test_axis_scales_multiply_the_gains():
    cfg = BodyPIDConfig(kp=0.5, ki=0.0, kd=0.0, filter_tau=0.0, roll_scale=2.0, pitch_scale=0.3)
    ur, up = BodyPID(cfg, DT).update(0.1, 0.1, 0.0, 0.0)
    assert (ur, up) == pytest.approx((0.1, 0.015))
