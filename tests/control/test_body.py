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
    np.testing.assert_allclose(
        [rotate_point(tuple(R.ravel()), *p) for p in tilted_body_feet], level_feet, atol=1e-12
    )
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
    cfg = BodyPIDConfig(
        kp=1.0,
        ki=10.0,
        kd=0.0,
        integral_limit=0.3,
        output_limit=0.2,
        filter_tau=0.0,
        roll_scale=1.0,
        pitch_scale=1.0,
    )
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


def test_pitch_gains_are_scheduled_on_the_forward_command():
    """Strong pitch gains only near a zero forward command; forward walking keeps pitch_scale."""
    cfg = BodyPIDConfig(
        kp=1.0, ki=0.0, kd=0.0, pitch_scale=0.3, pitch_scale_still=1.2, pitch_schedule_vx=0.05
    )

    def u_pitch(vx):
        return BodyPID(cfg, DT).update(0.0, 0.1, 0.0, 0.0, forward_command=vx)[1]

    assert u_pitch(0.0) == pytest.approx(0.12)
    assert u_pitch(0.025) == pytest.approx(0.075)  # halfway: the mean of the two multipliers
    for vx in (0.05, 0.2, -0.15, None):
        assert u_pitch(vx) == pytest.approx(0.03)
    # roll is not scheduled
    assert BodyPID(cfg, DT).update(0.1, 0.0, 0.0, 0.0, forward_command=0.0)[0] == pytest.approx(
        0.1 * cfg.roll_scale
    )


def _periodic_plant(cfg, cycles, forward_command=0.0, delay_s=0.12, period=0.3):
    """Tilt = periodic gait disturbance (twice per cycle) − the correction applied ``delay_s``
    earlier; returns the tilt errors per step."""
    pid = BodyPID(cfg, DT, gait_period=period)
    n, delay = round(period / DT), round(delay_s / DT)
    u_hist, errs = [(0.0, 0.0)] * delay, []
    for k in range(cycles * n):
        phase = (k % n) / n
        d = 0.02 * math.sin(4.0 * math.pi * phase) + 0.01 * math.cos(2.0 * math.pi * phase)
        tilt = (d - u_hist[-delay][0], -d - u_hist[-delay][1])
        errs.append(tilt)
        u = pid.update(
            tilt[0], tilt[1], 0.0, 0.0, forward_command=forward_command, gait_phase=phase
        )
        u_hist.append(u)
    return np.array(errs), n


def test_repetitive_feedforward_learns_the_periodic_tilt():
    """With the PID gains at zero the gait-phase table alone cancels a periodic tilt seen through
    the servo lag (the lead), on both axes; with a forward command it stays off."""
    cfg = BodyPIDConfig(
        kp=0.0,
        ki=0.0,
        kd=0.0,
        repetitive_gain=0.2,
        repetitive_lead=0.12,
        repetitive_forget=0.98,
        repetitive_limit=0.05,
    )
    errs, n = _periodic_plant(cfg, cycles=80)
    rms_first = np.sqrt(np.mean(errs[:n] ** 2, axis=0))
    rms_last = np.sqrt(np.mean(errs[-10 * n :] ** 2, axis=0))
    assert np.all(rms_last < 0.2 * rms_first)
    walking, _ = _periodic_plant(cfg, cycles=10, forward_command=0.2)
    np.testing.assert_allclose(np.sqrt(np.mean(walking[-n:] ** 2, axis=0)), rms_first)
    # the table is bounded and reset clears it
    pid = BodyPID(cfg, DT)
    for k in range(3000):
        pid.update(1.0, -1.0, 0.0, 0.0, forward_command=0.0, gait_phase=(k % 30) / 30)
    assert max(map(abs, pid.ff_roll + pid.ff_pitch)) <= cfg.repetitive_limit + 1e-12
    pid.reset()
    assert not any(pid.ff_roll + pid.ff_pitch)


@pytest.mark.slow
def test_lateral_walk_on_rough_ground_body_control_removes_pitch_wobble():
    """Walking left on rough map 3, body control keeps roll and pitch RMS <= 0.6x of the
    uncontrolled walk (without the pitch schedule pitch stays at 0.91x). 20 s, like
    `quadgsl posture`."""
    from quadgsl.sim.walk import run_walk

    # the controller's own effect, on the true attitude (docs/body.md: the estimated state's)
    cmd = (0.0, 0.1, 0.0)
    on = run_walk("rough", cmd, seconds=20.0, seed=3, body_control=True, state="ideal").metrics
    off = run_walk("rough", cmd, seconds=20.0, seed=3, body_control=False, state="ideal").metrics
    assert not on["fell"] and not off["fell"]
    assert on["pitch_rms_deg"] < 0.6 * off["pitch_rms_deg"]
    assert on["roll_rms_deg"] < 0.6 * off["roll_rms_deg"]
    assert abs(on["speed_ratio"] - 1.0) < 0.15
