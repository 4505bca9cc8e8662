"""State estimation for the body controller: a hobby IMU's noise and bias, a complementary attitude
filter and a noisy body-velocity estimate (``--state estimated``).

:class:`StateEstimator` turns the simulator's true IMU signals into what the controller reads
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
* **Body velocity** (the Raibert input): truth + a slowly varying bias (an Ornstein-Uhlenbeck
  process, stationary σ ``velocity_bias_sigma``, correlation time ``velocity_bias_tau_s``) + white
  noise ``velocity_noise``: the error level assumed for a stance-leg-odometry / IMU fusion on a
  small quadruped (a few cm/s; an assumption, not a measurement).

Noise constants (:class:`ImuNoise` defaults): InvenSense MPU-6000/6050 Product Specification
rev. 3.4: gyro rate noise spectral density 0.005 °/s/√Hz, accelerometer noise power spectral
density 400 µg/√Hz. The bias σ are residuals after calibration on level ground (the datasheet's
uncalibrated offsets, ±20 °/s and ±50 mg, are removed by that calibration).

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
_G = 9.80665
_DEG = math.pi / 180.0

# layout of the constants vector (StateEstimator.constants)
(E_DT, E_GYRO_W, E_ACC_W, E_BETA, E_VEL_W, E_VB_DECAY, E_VB_KICK, E_SIZE) = range(8)
# ... and of the state vector: attitude estimate, started flag (set by StateEstimator.start),
# velocity bias (3,), gyro bias (3,), accelerometer bias (3,), gravity estimate (3,)
(S_ROLL, S_PITCH, S_STARTED, S_VB, S_GB, S_AB, S_G, S_SIZE) = (0, 1, 2, 3, 6, 9, 12, 15)


@dataclass(frozen=True)
class ImuNoise(Section):
    """Noise and bias of the IMU and of the body-velocity estimate (module docstring); SI units."""

    _prefix = "imu"
    gyro_noise_density: float = param(
        0.005 * _DEG, 0.0, 0.01, "gyro white noise (rad/s/√Hz): MPU-6050 0.005 °/s/√Hz"
    )
    gyro_bias_sigma: float = param(
        0.1 * _DEG, 0.0, 0.1, "gyro bias per axis after start-up calibration (rad/s): 0.1 °/s"
    )
    accel_noise_density: float = param(
        400e-6 * _G, 0.0, 0.1, "accelerometer white noise (m/s²/√Hz): MPU-6050 400 µg/√Hz"
    )
    accel_bias_sigma: float = param(
        0.01 * _G,
        0.0,
        1.0,
        "accelerometer bias per axis after level calibration (m/s²): 10 mg, a 0.6° tilt error",
    )
    attitude_tau_s: float = param(
        1.0, 0.01, 100.0, "complementary filter time constant (s): gyro above, gravity below"
    )
    velocity_noise: float = param(
        0.03, 0.0, 0.5, "white noise of the body-velocity estimate per period (m/s)"
    )
    velocity_bias_sigma: float = param(
        0.02, 0.0, 0.5, "stationary σ of the body-velocity estimate's slow bias (m/s)"
    )
    velocity_bias_tau_s: float = param(
        2.0, 0.01, 1000.0, "correlation time of the body-velocity bias (s)"
    )


@jit
def estimate_step(
    k: np.ndarray,
    s: np.ndarray,
    w: np.ndarray,
    gyro: np.ndarray,
    accel: np.ndarray,
    velocity: np.ndarray,
    gyro_out: np.ndarray,
    velocity_out: np.ndarray,
) -> None:
    """One period of the estimator: constants ``k (E_SIZE,)``, state ``s (S_SIZE,)`` (updated),
    standard normals ``w (12,)``, the true ``gyro``, ``accel`` and ``velocity`` (3,) → the noisy
    ``gyro_out`` and ``velocity_out`` (3,), the attitude in ``s[S_ROLL]``, ``s[S_PITCH]``."""
    dt = k[E_DT]
    for j in range(3):
        gyro_out[j] = gyro[j] + s[S_GB + j] + k[E_GYRO_W] * w[j]
    ax = accel[0] + s[S_AB] + k[E_ACC_W] * w[3]
    ay = accel[1] + s[S_AB + 1] + k[E_ACC_W] * w[4]
    az = accel[2] + s[S_AB + 2] + k[E_ACC_W] * w[5]
    # the specific force of gravity in the trunk frame, carried along by the gyro (a world-fixed
    # vector seen from the rotating trunk: dg/dt = −ω × g) and pulled toward the accelerometer
    gx, gy, gz = s[S_G], s[S_G + 1], s[S_G + 2]
    wx, wy, wz = gyro_out[0], gyro_out[1], gyro_out[2]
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
    for j in range(3):
        vb = s[S_VB + j] * k[E_VB_DECAY] + k[E_VB_KICK] * w[6 + j]
        s[S_VB + j] = vb
        velocity_out[j] = velocity[j] + vb + k[E_VEL_W] * w[9 + j]


class StateEstimator:
    """The estimator of one episode (module docstring): ``update(gyro, accel, velocity)`` once per
    control period with the true signals (3,) each; then ``roll``, ``pitch`` (rad), ``gyro`` and
    ``velocity`` (3,) hold the estimate. ``rng`` draws the biases and the noise."""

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
        k[E_VEL_W] = noise.velocity_noise
        decay = math.exp(-self.dt / noise.velocity_bias_tau_s)
        k[E_VB_DECAY] = decay
        k[E_VB_KICK] = noise.velocity_bias_sigma * math.sqrt(1.0 - decay * decay)
        self.constants = k
        self.state = np.zeros(S_SIZE)
        self.state[S_VB : S_VB + 3] = noise.velocity_bias_sigma * rng.standard_normal(3)
        self.state[S_GB : S_GB + 3] = noise.gyro_bias_sigma * rng.standard_normal(3)
        self.state[S_AB : S_AB + 3] = noise.accel_bias_sigma * rng.standard_normal(3)
        self.gyro = np.zeros(3)
        self.velocity = np.zeros(3)
        self._block = np.zeros((0, 12))
        self._i = 0

    @property
    def roll(self) -> float:
        return float(self.state[S_ROLL])

    @property
    def pitch(self) -> float:
        return float(self.state[S_PITCH])

    @property
    def started(self) -> bool:
        """Whether the attitude filter has been started (:meth:`start`)."""
        return bool(self.state[S_STARTED])

    def start(self, roll: float, pitch: float) -> None:
        """Start the attitude filter at ``roll``, ``pitch`` (rad): the attitude the IMU was
        calibrated in (the robot is placed before it is switched on)."""
        s = self.state
        s[S_ROLL], s[S_PITCH], s[S_STARTED] = roll, pitch, 1.0
        cp = math.cos(pitch)
        s[S_G : S_G + 3] = (-_G * math.sin(pitch), _G * math.sin(roll) * cp, _G * math.cos(roll) * cp)

    def restart(self) -> None:
        """Wait for :meth:`start` again (biases kept)."""
        self.state[S_STARTED] = 0.0

    def update(self, gyro: np.ndarray, accel: np.ndarray, velocity: np.ndarray) -> None:
        """Advance one period with the true gyro (rad/s), accelerometer (m/s²) and trunk-frame
        velocity (m/s), each (3,) float64 (after :meth:`start`)."""
        if self._i == len(self._block):
            self._block = self.rng.standard_normal((BLOCK, 12))
            self._i = 0
        estimate_step(
            self.constants,
            self.state,
            self._block[self._i],
            gyro,
            accel,
            velocity,
            self.gyro,
            self.velocity,
        )
        self._i += 1
