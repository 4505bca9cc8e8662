"""State estimation for the body controller: a hobby IMU's noise and bias, a complementary attitude
filter and a body-velocity estimate from stance-leg odometry and the accelerometer
(``--state estimated``).

:class:`StateEstimator` turns the simulator's true signals into what the controller reads
(:class:`~quadgsl.control.controller.RobotState`), once per control period ``dt``:

* **Gyro** (trunk frame): truth + a constant bias per episode (the residual after a standing
  start-up calibration, ``N(0, gyro_bias_sigma)`` per axis) + white noise of the MPU-6050's rate
  noise spectral density over the Nyquist band (σ = density·√(1/(2·dt))).
* **Accelerometer** (specific force, trunk frame; MuJoCo's ``imu_accel`` reads +g up at rest):
  truth + a constant bias per episode + white noise of the datasheet's density.
* **Roll/pitch**: a complementary filter on the gravity vector ``g_b`` (trunk frame, m/s²): carried
  by the noisy gyro (a world-fixed vector seen from the rotating trunk, ``dg_b/dt = −ω × g_b``) and
  pulled linearly toward the noisy accelerometer with time constant ``attitude_tau_s``, so the
  trot's foot impacts (|a| from ~0.4 g to ~3 g) average out instead of tilting the estimate; then
  ``roll = atan2(g_y, g_z)``, ``pitch = atan2(−g_x, √(g_y² + g_z²))`` (pitch > 0 nose down, as the
  ZYX Euler of the quaternion). It starts at the attitude given to :meth:`StateEstimator.start`
  (the Walker gives the true one at the first period: the IMU is switched on as placed).
* **Body velocity** (trunk frame; the Raibert and slip-correction input): a complementary filter
  of the integrated acceleration (``dv/dt = f − g_b − ω × v``, the accelerometer's specific force
  less the gravity estimate) and stance-leg odometry, time constant ``velocity_tau_s``. Odometry:
  each foot in contact now and one period ago is taken as fixed on the ground, so
  ``v = −(p(t) − p(t − dt))/dt − ω × p`` with ``p`` the foot position in the trunk frame (the
  forward kinematics of the joint encoders; here read from the simulator, plus white noise
  ``foot_position_noise`` per axis: a hobby servo's potentiometer, ~0.2° on a 0.1 m link), plus
  the rolling of the foot sphere (radius ``foot_radius``) with the shank, ``ω_shank × (0, 0, r)``
  (ω_shank: the gyro's rate plus the leg's joint rates, about the trunk's x and y axes); the
  feet in contact for more than ``contact_settle_s`` are averaged (a foot that has just touched
  down still slides forward and sinks: ~0.6 m/s at impact, ~0.03 m/s 15 ms later, < 0.01 m/s
  after 30 ms, measured at 0.2 m/s on flat ground). The remaining slip of the settled feet
  enters the estimate as it would on the robot: it reads a little less forward speed than the
  truth, so the achieved speed tends to overshoot a forward and undershoot a backward command
  (``benchmarks/bench_walk.py``; docs/body.md). With no settled foot the acceleration alone
  carries the estimate. The vertical component (unused by the controller) is biased by the
  stance phase the settled feet sample.

Noise constants (:class:`ImuNoise` defaults): InvenSense MPU-6000/6050 Product Specification
rev. 3.4: gyro rate noise spectral density 0.005 °/s/√Hz, accelerometer noise power spectral
density 400 µg/√Hz. The bias σ are residuals after calibration on level ground (the datasheet's
uncalibrated offsets, ±20 °/s and ±50 mg, are removed by that calibration; what remains is the
calibration surface's levelness, ~0.2°, and the drift with temperature, ~0.3 mg/°C from the
datasheet's ±35 mg over −40…85 °C: 5 mg and 0.1 °/s).

The random numbers come from the generator given (seeded from the episode seed), drawn in blocks
of :data:`BLOCK` periods; the per-period arithmetic is compiled (:func:`estimate_step`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadgsl.control._jit import jit
from quadgsl.control.params import Section, param

__all__ = ["BLOCK", "ImuNoise", "StateEstimator", "estimate_step"]

#: Periods of random numbers drawn at once.
BLOCK = 1024
#: Standard gravity (m/s²).
G = 9.80665
_DEG = math.pi / 180.0
#: Standard normals per period: gyro (3), accelerometer (3), foot positions (4 × 3).
_NOISE = 18

# layout of the constants vector (StateEstimator.constants)
(E_DT, E_GYRO_W, E_ACC_W, E_BETA, E_BETA_V, E_FOOT_W, E_SETTLE, E_FOOT_R, E_SIZE) = range(9)
# ... and of the state vector: attitude estimate, started flag (set by StateEstimator.start),
# gyro bias (3,), accelerometer bias (3,), gravity estimate (3,), velocity estimate (3,)
(S_ROLL, S_PITCH, S_STARTED, S_GB, S_AB, S_G, S_V, S_SIZE) = (0, 1, 2, 3, 6, 9, 12, 15)


@dataclass(frozen=True)
class ImuNoise(Section):
    """Noise and bias of the IMU and the leg encoders, and the filters' time constants (module
    docstring); SI units."""

    _prefix = "imu"
    gyro_noise_density: float = param(
        0.005 * _DEG, 0.0, 0.01, "gyro white noise (rad/s/√Hz): MPU-6050 0.005 °/s/√Hz"
    )
    gyro_bias_sigma: float = param(
        0.1 * _DEG, 0.0, 0.1, "gyro bias per axis after start-up calibration (rad/s): 0.1 °/s"
    )
    accel_noise_density: float = param(
        400e-6 * G, 0.0, 0.1, "accelerometer white noise (m/s²/√Hz): MPU-6050 400 µg/√Hz"
    )
    accel_bias_sigma: float = param(
        0.005 * G,
        0.0,
        1.0,
        "accelerometer bias per axis after level calibration (m/s²): 5 mg, a 0.3° tilt error",
    )
    attitude_tau_s: float = param(
        2.0, 0.01, 100.0, "attitude filter time constant (s): gyro above, gravity below"
    )
    foot_position_noise: float = param(
        3e-4, 0.0, 0.01, "white noise of a foot position from the joint encoders (m, per axis)"
    )
    contact_settle_s: float = param(
        0.05, 0.0, 0.2, "time in contact (s) before a foot counts for the odometry"
    )
    foot_radius: float = param(
        0.015, 0.0, 0.05, "foot sphere radius (m; the MJCF's foot geom): its rolling in stance"
    )
    velocity_tau_s: float = param(
        0.1, 0.005, 10.0, "velocity filter time constant (s): acceleration above, odometry below"
    )


@jit
def estimate_step(
    k: np.ndarray,
    s: np.ndarray,
    w: np.ndarray,
    gyro: np.ndarray,
    accel: np.ndarray,
    feet: np.ndarray,
    trunk_pos: np.ndarray,
    trunk_rot: np.ndarray,
    touch: np.ndarray,
    joint_vel: np.ndarray,
    feet_prev: np.ndarray,
    gyro_out: np.ndarray,
) -> None:
    """One period of the estimator (module docstring). Constants ``k (E_SIZE,)``; state ``s
    (S_SIZE,)`` (updated: the attitude in ``s[S_ROLL]``, ``s[S_PITCH]``, the velocity in
    ``s[S_V:S_V+3]``); standard normals ``w (18,)``; the true ``gyro`` (rad/s) and ``accel``
    (m/s²) (3,); ``feet (4, 3)`` the true foot positions (world, m), ``trunk_pos (3,)`` and
    ``trunk_rot (3, 3)`` the trunk's position and rotation (trunk → world), so that
    ``trunk_rotᵀ (foot − trunk_pos)`` is a foot in the trunk frame, and ``touch (4,)``
    their contact forces (N, > 0 in contact); ``joint_vel (12,)`` the joint rates (rad/s; per leg
    abduction, hip, knee); ``feet_prev (4, 4)``: the measured positions of the period before and
    the periods in contact so far (updated). Output: the noisy ``gyro_out (3,)``."""
    dt = k[E_DT]
    for j in range(3):
        gyro_out[j] = gyro[j] + s[S_GB + j] + k[E_GYRO_W] * w[j]
    wx, wy, wz = gyro_out[0], gyro_out[1], gyro_out[2]
    ax = accel[0] + s[S_AB] + k[E_ACC_W] * w[3]
    ay = accel[1] + s[S_AB + 1] + k[E_ACC_W] * w[4]
    az = accel[2] + s[S_AB + 2] + k[E_ACC_W] * w[5]
    # gravity in the trunk frame, carried by the gyro and pulled toward the accelerometer
    gx, gy, gz = s[S_G], s[S_G + 1], s[S_G + 2]
    gx, gy, gz = (
        gx - dt * (wy * gz - wz * gy),
        gy - dt * (wz * gx - wx * gz),
        gz - dt * (wx * gy - wy * gx),
    )
    b = k[E_BETA]
    gx, gy, gz = gx + b * (ax - gx), gy + b * (ay - gy), gz + b * (az - gz)
    s[S_G], s[S_G + 1], s[S_G + 2] = gx, gy, gz
    s[S_ROLL] = math.atan2(gy, gz)
    s[S_PITCH] = math.atan2(-gx, math.sqrt(gy * gy + gz * gz))
    # velocity: integrated acceleration (rotating frame) ...
    vx, vy, vz = s[S_V], s[S_V + 1], s[S_V + 2]
    vx, vy, vz = (
        vx + dt * (ax - gx - (wy * vz - wz * vy)),
        vy + dt * (ay - gy - (wz * vx - wx * vz)),
        vz + dt * (az - gz - (wx * vy - wy * vx)),
    )
    # ... pulled toward the stance-leg odometry
    n = 0
    ox = oy = oz = 0.0
    fw = k[E_FOOT_W]
    R = trunk_rot
    for i in range(4):
        dx, dy, dz = feet[i, 0] - trunk_pos[0], feet[i, 1] - trunk_pos[1], feet[i, 2] - trunk_pos[2]
        px = R[0, 0] * dx + R[1, 0] * dy + R[2, 0] * dz + fw * w[6 + 3 * i]
        py = R[0, 1] * dx + R[1, 1] * dy + R[2, 1] * dz + fw * w[7 + 3 * i]
        pz = R[0, 2] * dx + R[1, 2] * dy + R[2, 2] * dz + fw * w[8 + 3 * i]
        # periods in contact so far: a foot that has just touched down still slides and sinks
        age = feet_prev[i, 3] + 1.0 if touch[i] > 0.0 else 0.0
        if age > k[E_SETTLE]:
            # the foot sphere rolls with the shank: its centre moves at ω_shank × (0, 0, r)
            rr = k[E_FOOT_R]
            ox += rr * (wy + joint_vel[3 * i + 1] + joint_vel[3 * i + 2])
            oy -= rr * (wx + joint_vel[3 * i])
            ox -= (px - feet_prev[i, 0]) / dt + (wy * pz - wz * py)
            oy -= (py - feet_prev[i, 1]) / dt + (wz * px - wx * pz)
            oz -= (pz - feet_prev[i, 2]) / dt + (wx * py - wy * px)
            n += 1
        feet_prev[i, 0], feet_prev[i, 1], feet_prev[i, 2], feet_prev[i, 3] = px, py, pz, age
    if n > 0:
        bv = k[E_BETA_V]
        vx += bv * (ox / n - vx)
        vy += bv * (oy / n - vy)
        vz += bv * (oz / n - vz)
    s[S_V], s[S_V + 1], s[S_V + 2] = vx, vy, vz


class StateEstimator:
    """The estimator of one episode (module docstring): :meth:`start` at the first period, then
    :meth:`update` once per control period with the true signals; ``roll``, ``pitch`` (rad),
    ``gyro`` and ``velocity`` (3,) hold the estimate. ``rng`` draws the biases and the noise."""

    def __init__(self, noise: ImuNoise, dt: float, rng: np.random.Generator) -> None:
        self.noise = noise
        self.dt = float(dt)
        self.rng = rng
        fs_half = 0.5 / self.dt  # Nyquist band (Hz) of the sampled white noise
        k = np.zeros(E_SIZE)
        k[E_DT] = self.dt
        k[E_GYRO_W] = noise.gyro_noise_density * math.sqrt(fs_half)
        k[E_ACC_W] = noise.accel_noise_density * math.sqrt(fs_half)
        k[E_BETA] = self.dt / (noise.attitude_tau_s + self.dt)
        k[E_BETA_V] = self.dt / (noise.velocity_tau_s + self.dt)
        k[E_FOOT_W] = noise.foot_position_noise
        k[E_SETTLE] = noise.contact_settle_s / self.dt
        k[E_FOOT_R] = noise.foot_radius
        self.constants = k
        self.state = np.zeros(S_SIZE)
        self.state[S_GB : S_GB + 3] = noise.gyro_bias_sigma * rng.standard_normal(3)
        self.state[S_AB : S_AB + 3] = noise.accel_bias_sigma * rng.standard_normal(3)
        self.gyro = np.zeros(3)
        #: the velocity estimate (3,), m/s, trunk frame: a view of the state
        self.velocity = self.state[S_V : S_V + 3]
        self.feet_prev = np.zeros((4, 4))
        self._block = np.zeros((0, _NOISE))
        self._i = 0

    @property
    def roll(self) -> float:
        return float(self.state[S_ROLL])

    @property
    def pitch(self) -> float:
        return float(self.state[S_PITCH])

    @property
    def started(self) -> bool:
        """Whether the filters have been started (:meth:`start`)."""
        return bool(self.state[S_STARTED])

    def start(self, roll: float, pitch: float) -> None:
        """Start the filters at attitude ``roll``, ``pitch`` (rad) and at rest: the IMU is
        calibrated as the robot is placed, before it is switched on."""
        s = self.state
        s[S_ROLL], s[S_PITCH], s[S_STARTED] = roll, pitch, 1.0
        cp = math.cos(pitch)
        s[S_G : S_G + 3] = (-G * math.sin(pitch), G * math.sin(roll) * cp, G * math.cos(roll) * cp)
        s[S_V : S_V + 3] = 0.0
        self.feet_prev[:] = 0.0

    def restart(self) -> None:
        """Wait for :meth:`start` again (biases kept)."""
        self.state[S_STARTED] = 0.0

    def update(
        self,
        gyro: np.ndarray,
        accel: np.ndarray,
        feet: np.ndarray,
        trunk_pos: np.ndarray,
        trunk_rot: np.ndarray,
        touch: np.ndarray,
        joint_vel: np.ndarray,
    ) -> None:
        """Advance one period (after :meth:`start`) with the true gyro (rad/s) and accelerometer
        (m/s²), (3,) each, the foot positions ``(4, 3)`` (world, m), the trunk's position ``(3,)``
        and rotation matrix ``(3, 3)`` (trunk → world), the feet's contact forces ``(4,)`` (N) and
        the joint rates ``(12,)`` (rad/s); all float64 (:func:`estimate_step`)."""
        if self._i == len(self._block):
            self._block = self.rng.standard_normal((BLOCK, _NOISE))
            self._i = 0
        estimate_step(
            self.constants,
            self.state,
            self._block[self._i],
            gyro,
            accel,
            feet,
            trunk_pos,
            trunk_rot,
            touch,
            joint_vel,
            self.feet_prev,
            self.gyro,
        )
        self._i += 1
