"""Body layer: a roll/pitch PID on the IMU attitude that tilts the foot reference points.

The paper (sec. "Olfactory quadruped robot"): body posture is controlled through the foot
reference points (the feet positions when standing still); a PID on the IMU roll and pitch
computes the correction and the joint angles follow by inverse kinematics.

Here the PID output ``u = (u_roll, u_pitch)`` (rad) rotates every foot target about the trunk
centre: ``p' = R_y(u_pitch) · R_x(u_roll) · p`` (trunk frame). If the trunk is tilted by
``R_y(pitch) R_x(roll)`` relative to a level frame while the feet stay on the ground, the feet
expressed in a *level* trunk are exactly ``R_y(pitch) R_x(roll) p``: so a correction equal to the
tilt levels the trunk; the integral term holds it once the error is zero. Roll > 0 (left side up)
thus shortens the left legs; pitch > 0 (nose down) lengthens the front legs.

* error ``e = measured − target`` (target 0 = level), low-pass filtered (``filter_tau``);
* derivative from the IMU gyro (body rates, small-angle), not from differencing the angle;
* anti-windup: the integral contribution is clamped to ``±integral_limit`` and integration
  stops while the output is saturated in the direction of the error (conditional integration);
* output clamped to ``±output_limit`` per axis;
* per-axis gain multipliers ``roll_scale`` / ``pitch_scale``.

The controller applies the vertical part of ``R p`` in full and the horizontal part scaled by
``body.horizontal_fraction`` (see :mod:`quadgsl.control.config` for why).
"""

from __future__ import annotations

from math import cos, sin

from quadgsl.control.config import BodyPIDConfig

__all__ = ["BodyPID", "tilt_matrix", "rotate_point"]


def _clip(v: float, lim: float) -> float:
    return lim if v > lim else (-lim if v < -lim else v)


class BodyPID:
    """Two independent PIDs (roll, pitch) with the same gains. Call :meth:`update` once per control
    period ``dt``; :meth:`reset` clears the integrators and filters."""

    __slots__ = ("cfg", "dt", "alpha", "f_roll", "f_pitch", "i_roll", "i_pitch", "u_roll", "u_pitch", "_first")

    def __init__(self, cfg: BodyPIDConfig, dt: float):
        self.cfg = cfg
        self.dt = float(dt)
        self.alpha = self.dt / (cfg.filter_tau + self.dt)
        self.reset()

    def reset(self) -> None:
        self.f_roll = self.f_pitch = 0.0
        self.i_roll = self.i_pitch = 0.0  # integral contributions ki·∫e (rad)
        self.u_roll = self.u_pitch = 0.0
        self._first = True

    def _axis(self, e: float, rate: float, integ: float, scale: float = 1.0) -> tuple[float, float]:
        c = self.cfg
        p_d = scale * (c.kp * e + c.kd * rate)
        new_i = _clip(integ + scale * c.ki * e * self.dt, c.integral_limit)
        u = p_d + new_i
        lim = c.output_limit
        if (u > lim and e > 0.0) or (u < -lim and e < 0.0):
            new_i = integ  # saturated: do not integrate further in that direction
            u = p_d + new_i
        return _clip(u, lim), new_i

    def update(self, roll: float, pitch: float, roll_rate: float, pitch_rate: float,
               roll_target: float = 0.0, pitch_target: float = 0.0) -> tuple[float, float]:
        """New correction ``(u_roll, u_pitch)`` (rad) from the IMU roll/pitch (rad) and the body
        angular rates about x and y (rad/s)."""
        if self._first:
            self.f_roll, self.f_pitch, self._first = roll, pitch, False
        a = self.alpha
        self.f_roll += a * (roll - self.f_roll)
        self.f_pitch += a * (pitch - self.f_pitch)
        self.u_roll, self.i_roll = self._axis(self.f_roll - roll_target, roll_rate, self.i_roll,
                                              self.cfg.roll_scale)
        self.u_pitch, self.i_pitch = self._axis(self.f_pitch - pitch_target, pitch_rate, self.i_pitch,
                                                self.cfg.pitch_scale)
        return self.u_roll, self.u_pitch


def tilt_matrix(u_roll: float, u_pitch: float) -> tuple[float, ...]:
    """Row-major 3×3 ``R_y(u_pitch) · R_x(u_roll)`` as a 9-tuple."""
    cr, sr, cp, sp = cos(u_roll), sin(u_roll), cos(u_pitch), sin(u_pitch)
    return (cp, sp * sr, sp * cr,
            0.0, cr, -sr,
            -sp, cp * sr, cp * cr)


def rotate_point(R: tuple[float, ...], x: float, y: float, z: float) -> tuple[float, float, float]:
    """``R @ (x, y, z)`` for a row-major 9-tuple ``R``."""
    return (R[0] * x + R[1] * y + R[2] * z,
            R[3] * x + R[4] * y + R[5] * z,
            R[6] * x + R[7] * y + R[8] * z)
