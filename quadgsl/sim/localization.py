"""The state modes (:data:`STATES`, :func:`make_estimator`) and the robot's believed pose: truth +
a slowly varying error, as an AMCL-class localizer on a known map gives it (``--state estimated``).

:class:`PoseError` holds the error ``(dx, dy, dyaw)`` (m, m, rad; world frame): three independent
Ornstein-Uhlenbeck processes, stationary σ ``sigma_xy`` (per axis) and ``sigma_yaw``, correlation
time ``tau_s``, started from their stationary distribution and advanced once per control period:
``e ← e·exp(−dt/τ) + σ·√(1 − exp(−2dt/τ))·N(0, 1)``. AMCL-class particle filters on a known
indoor map are typically off by a few cm to ~10 cm and 1–3° (docs/references.md); the defaults,
5 cm and 2°, sit in that range. The modelled range is σ_xy ≤ :data:`MAX_SIGMA_XY` and
σ_yaw ≤ :data:`MAX_SIGMA_YAW_DEG`: beyond it a localizer has lost the robot rather than being
slightly off, which this model does not describe (:func:`check_pose_noise`).
"""

from __future__ import annotations

import math

import numpy as np

from quadgsl import QuadgslError
from quadgsl.control.estimator import ImuNoise, StateEstimator

__all__ = [
    "MAX_SIGMA_XY",
    "MAX_SIGMA_YAW_DEG",
    "MAX_TAU_S",
    "STATES",
    "PoseError",
    "check_pose_noise",
    "check_state",
    "make_estimator",
]

#: The state modes: the simulator's truth, or the estimates of this module and
#: :mod:`quadgsl.control.estimator`.
STATES = ("ideal", "estimated")
#: Largest pose-error σ (m, per axis) the model covers.
MAX_SIGMA_XY = 0.5
#: Largest yaw-error σ (deg) the model covers.
MAX_SIGMA_YAW_DEG = 30.0
#: Longest correlation time (s).
MAX_TAU_S = 3600.0
#: Periods of random numbers drawn at once.
_BLOCK = 1024


def check_state(state: str, name: str = "state") -> str:
    """``state`` if it is one of :data:`STATES`, else a QuadgslError naming ``name``."""
    if state not in STATES:
        raise QuadgslError(f"{name}={state!r}: choose one of {', '.join(STATES)}")
    return state


def make_estimator(
    state: str, dt: float, rng: np.random.Generator, imu: ImuNoise | None = None
) -> StateEstimator | None:
    """The :class:`StateEstimator` of ``state`` (``"estimated"``; ``None`` for ``"ideal"``) with
    ``imu`` noise (default :class:`ImuNoise`) and control period ``dt``, drawing from a child of
    ``rng`` (its own stream: ``rng``'s own draws are unchanged)."""
    if check_state(state) == "ideal":
        return None
    return StateEstimator(imu or ImuNoise(), dt, rng.spawn(1)[0])


def check_pose_noise(
    sigma_xy: float, sigma_yaw_deg: float, tau_s: float, prefix: str = "mission."
) -> None:
    """QuadgslError naming the field and its limit unless the pose-error parameters are in the
    modelled range: ``0 <= sigma_xy <= MAX_SIGMA_XY`` m, ``0 <= sigma_yaw_deg <=
    MAX_SIGMA_YAW_DEG`` deg, ``0 < tau_s <= MAX_TAU_S`` s."""
    for name, v, hi, unit in (
        ("pose_sigma_xy", sigma_xy, MAX_SIGMA_XY, "m"),
        ("pose_sigma_yaw_deg", sigma_yaw_deg, MAX_SIGMA_YAW_DEG, "deg"),
    ):
        if not (math.isfinite(v) and 0.0 <= v <= hi):
            raise QuadgslError(
                f"{prefix}{name}={v} {unit} is outside the modelled pose-error range [0, {hi}] "
                f"{unit} (an AMCL-class localizer a few cm and degrees off)"
            )
    if not (math.isfinite(tau_s) and 0.0 < tau_s <= MAX_TAU_S):
        raise QuadgslError(
            f"{prefix}pose_tau_s={tau_s} s must be in (0, {MAX_TAU_S}] s (correlation time)"
        )


class PoseError:
    """The slowly varying pose error of one episode (module docstring).

    ``PoseError(sigma_xy, sigma_yaw, tau_s, dt, rng)`` (m, rad, s, s): ``error (3,)`` =
    ``(dx, dy, dyaw)``; :meth:`step` advances it by ``dt``; :meth:`believed` gives the believed
    ``(x, y, yaw)`` of a true pose."""

    def __init__(
        self, sigma_xy: float, sigma_yaw: float, tau_s: float, dt: float, rng: np.random.Generator
    ) -> None:
        self.sigma = np.array([sigma_xy, sigma_xy, sigma_yaw], dtype=float)
        self.decay = math.exp(-float(dt) / float(tau_s))
        self.kick = self.sigma * math.sqrt(1.0 - self.decay * self.decay)
        self.rng = rng
        self.error = self.sigma * rng.standard_normal(3)
        self._block = np.zeros((0, 3))
        self._i = 0

    def step(self) -> None:
        """Advance the error by one period."""
        if self._i == len(self._block):
            self._block = self.kick * self.rng.standard_normal((_BLOCK, 3))
            self._i = 0
        e, w, a = self.error, self._block[self._i], self.decay
        e[0], e[1], e[2] = e[0] * a + w[0], e[1] * a + w[1], e[2] * a + w[2]
        self._i += 1

    def believed(self, x: float, y: float, yaw: float) -> tuple[float, float, float]:
        """The believed ``(x, y, yaw)`` (m, m, rad) of the true pose ``(x, y, yaw)``."""
        e = self.error
        return x + float(e[0]), y + float(e[1]), yaw + float(e[2])
