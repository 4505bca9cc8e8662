"""The state estimator: IMU noise and bias, the attitude filter and the leg-odometry velocity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.control.estimator import G, ImuNoise, StateEstimator, estimate_step

#: No noise, no bias: the filters alone.
EXACT = ImuNoise(
    gyro_noise_density=0.0,
    gyro_bias_sigma=0.0,
    accel_noise_density=0.0,
    accel_bias_sigma=0.0,
    foot_position_noise=0.0,
    foot_radius=0.0,
)
DT = 0.01
#: Four feet under the hips (trunk frame, m).
FEET = np.array(
    [[0.12, 0.08, -0.19], [0.12, -0.08, -0.19], [-0.12, 0.08, -0.19], [-0.12, -0.08, -0.19]]
)


#: The trunk at the world origin, unrotated: world = trunk frame.
AT_ORIGIN = (np.zeros(3), np.eye(3))


def _rot_z(a: float) -> np.ndarray:
    return np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0, 0, 1]])


def _gravity(roll: float, pitch: float) -> np.ndarray:
    """The accelerometer at rest at ``roll``, ``pitch`` (trunk frame, +g up)."""
    cp = math.cos(pitch)
    return np.array([-G * math.sin(pitch), G * math.sin(roll) * cp, G * math.cos(roll) * cp])


def test_noise_parameters_are_ranged():
    with pytest.raises(QuadgslError, match=r"imu\.gyro_bias_sigma"):
        ImuNoise(gyro_bias_sigma=-0.1)
    with pytest.raises(QuadgslError, match=r"imu\.attitude_tau_s"):
        ImuNoise(attitude_tau_s=0.0)


def test_attitude_filter_converges_to_the_accelerometer_tilt():
    est = StateEstimator(EXACT, DT, np.random.default_rng(0))
    est.start(0.0, 0.0)
    roll, pitch = math.radians(4.0), math.radians(-3.0)  # pitch < 0: nose up
    zero, touch, q = np.zeros(3), np.zeros(4), np.zeros(12)
    for _ in range(3000):  # 30 s, fifteen time constants
        est.update(zero, _gravity(roll, pitch), FEET, *AT_ORIGIN, touch, q)
    assert est.roll == pytest.approx(roll, abs=1e-4)
    assert est.pitch == pytest.approx(pitch, abs=1e-4)
    assert np.allclose(est.gyro, 0.0)


def test_attitude_follows_the_gyro_between_corrections():
    """A roll rate with the accelerometer still reading level: the estimate moves with the gyro
    at first (the filter trusts the gravity direction only slowly)."""
    est = StateEstimator(EXACT, DT, np.random.default_rng(0))
    est.start(0.0, 0.0)
    for _ in range(10):
        est.update(
            np.array([0.5, 0.0, 0.0]),
            _gravity(0.0, 0.0),
            FEET,
            *AT_ORIGIN,
            np.zeros(4),
            np.zeros(12),
        )
    assert 0.04 < est.roll < 0.05  # 0.5 rad/s for 0.1 s, pulled back by ~2.5 %


def test_leg_odometry_gives_the_trunk_velocity():
    """A trunk yawed by 0.4 rad moving 0.2 m/s along its own x over feet fixed on the ground: the
    estimate is (0.2, 0, 0) in the trunk frame."""
    est = StateEstimator(EXACT, DT, np.random.default_rng(0))
    est.start(0.0, 0.0)
    rot = _rot_z(0.4)
    pos = np.array([1.0, 2.0, 0.19])
    feet_w = FEET @ rot.T + pos
    touch = np.array([10.0, 0.0, 0.0, 10.0])
    for _ in range(300):
        pos = pos + rot @ np.array([0.2 * DT, 0.0, 0.0])
        est.update(np.zeros(3), _gravity(0.0, 0.0), feet_w, pos, rot, touch, np.zeros(12))
    assert est.velocity == pytest.approx([0.2, 0.0, 0.0], abs=1e-9)


def test_a_foot_that_just_touched_down_does_not_count():
    """A foot in contact for less than contact_settle_s is skipped: here it slides, yet the
    estimate stays at rest."""
    est = StateEstimator(EXACT, DT, np.random.default_rng(0))
    est.start(0.0, 0.0)
    feet = FEET.copy()
    for _ in range(5):  # 0.05 s: not more than the 0.05 s settling time
        feet[0, 0] += 0.5 * DT
        est.update(
            np.zeros(3),
            _gravity(0.0, 0.0),
            feet,
            *AT_ORIGIN,
            np.array([5.0, 0, 0, 0]),
            np.zeros(12),
        )
    assert np.allclose(est.velocity, 0.0)


def test_noise_and_bias_are_seeded():
    def run(seed: int) -> tuple[float, np.ndarray]:
        est = StateEstimator(ImuNoise(), DT, np.random.default_rng(seed))
        est.start(0.0, 0.0)
        for _ in range(50):
            est.update(
                np.zeros(3), _gravity(0.0, 0.0), FEET, *AT_ORIGIN, np.full(4, 10.0), np.zeros(12)
            )
        return est.roll, est.gyro.copy()

    a, b, c = run(1), run(1), run(2)
    assert a[0] == b[0] and np.array_equal(a[1], b[1])
    assert a[0] != c[0]
    assert 0.0 < np.abs(a[1]).max() < math.radians(1.0)  # bias + white noise: well under 1°/s


def test_compiled_step_equals_its_python_source():
    rng = np.random.default_rng(4)
    args = []
    for _ in range(2):
        est = StateEstimator(ImuNoise(), DT, np.random.default_rng(0))
        est.start(0.01, -0.02)
        est.feet_prev[:, 3] = 5.0
        args.append(est)
    w = rng.standard_normal(18)
    gyro, accel = rng.standard_normal(3), _gravity(0.02, 0.01) + rng.standard_normal(3)
    touch, qd = np.array([3.0, 0.0, 1.0, 2.0]), rng.standard_normal(12)
    feet = FEET + 0.01 * rng.standard_normal((4, 3))
    e1, e2 = args
    pos, rot = np.array([1.0, 2.0, 0.2]), _rot_z(0.4)
    feet_w = feet @ rot.T + pos
    for fn, e in ((estimate_step, e1), (estimate_step.py_func, e2)):
        fn(e.constants, e.state, w, gyro, accel, feet_w, pos, rot, touch, qd, e.feet_prev, e.gyro)
    np.testing.assert_array_equal(e1.state, e2.state)
    np.testing.assert_array_equal(e1.gyro, e2.gyro)
