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
* per-axis gain multipliers ``roll_scale`` / ``pitch_scale``;
* gain scheduling of the pitch axis on the forward command (``update(..., forward_command=vx)``):
  with the "still weight" ``w = max(0, 1 − |vx| / pitch_schedule_vx)`` the pitch multiplier is
  ``pitch_scale + w·(pitch_scale_still − pitch_scale)``. Walking forward the trot pitches nose-up
  by itself and strong pitch gains fight it (speed lost, roll-over); walking sideways or turning on
  the spot they remove the pitch wobble that the weak forward-walking gains leave;
* a repetitive (gait-phase-indexed) feedforward on both axes, ``update(..., gait_phase=φ)`` with
  ``φ`` in [0, 1) over one gait period: a table of ``repetitive_bins`` corrections per axis; the
  tilt error measured in bin ``k`` updates bin ``k − lead`` (``repetitive_lead`` s earlier, the
  servo/trunk lag) as ``ff ← forget·ff + gain·e`` (clamped to ``±repetitive_limit``), and
  ``w·ff[k]`` is added to the PID output. It learns the trot's periodic tilt (pitch at twice the
  gait frequency) that the PID, limited by the servos' lag, leaves. Off while walking forward
  (``w = 0``) and when no phase is given.

The controller applies the vertical part of ``R p`` in full and the horizontal part scaled by
``body.horizontal_fraction`` (see :mod:`quadgsl.control.config` for why).
"""

from __future__ import annotations

from math import cos, sin

from quadgsl.control.config import BodyPIDConfig, GaitConfig

__all__ = ["BodyPID", "tilt_matrix", "rotate_point"]


def _clip(v: float, lim: float) -> float:
    return lim if v > lim else (-lim if v < -lim else v)


class BodyPID:
    """Two independent PIDs (roll, pitch) with the same gains (per-axis multipliers) plus the
    repetitive feedforward. Call :meth:`update` once per control period ``dt``; ``gait_period`` (s,
    default ``GaitConfig().period``) converts ``repetitive_lead`` to table bins; :meth:`reset`
    clears the integrators, filters and the feedforward tables."""

    __slots__ = ("cfg", "dt", "alpha", "f_roll", "f_pitch", "i_roll", "i_pitch", "u_roll", "u_pitch", "_first",
                 "ff_roll", "ff_pitch", "_lead_bins")

    def __init__(self, cfg: BodyPIDConfig, dt: float, gait_period: float | None = None):
        self.cfg = cfg
        self.dt = float(dt)
        self.alpha = self.dt / (cfg.filter_tau + self.dt)
        period = GaitConfig().period if gait_period is None else float(gait_period)
        self._lead_bins = round(cfg.repetitive_lead * cfg.repetitive_bins / period)
        self.reset()

    def reset(self) -> None:
        self.f_roll = self.f_pitch = 0.0
        self.i_roll = self.i_pitch = 0.0  # integral contributions ki·∫e (rad)
        self.u_roll = self.u_pitch = 0.0
        n = self.cfg.repetitive_bins
        self.ff_roll, self.ff_pitch = [0.0] * n, [0.0] * n  # phase-indexed feedforward (rad)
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
               roll_target: float = 0.0, pitch_target: float = 0.0,
               forward_command: float | None = None, gait_phase: float | None = None
               ) -> tuple[float, float]:
        """New correction ``(u_roll, u_pitch)`` (rad) from the IMU roll/pitch (rad) and the body
        angular rates about x and y (rad/s). ``forward_command`` (m/s, the forward speed being
        commanded) schedules the pitch gains and the repetitive term (see :meth:`still_weight`);
        ``None`` = no scheduling (``pitch_scale``, no repetitive term). ``gait_phase`` in [0, 1)
        (fraction of the gait period) indexes the repetitive feedforward; ``None`` = off."""
        if self._first:
            self.f_roll, self.f_pitch, self._first = roll, pitch, False
        a = self.alpha
        self.f_roll += a * (roll - self.f_roll)
        self.f_pitch += a * (pitch - self.f_pitch)
        c = self.cfg
        w = self.still_weight(forward_command)  # once: pitch_gain_scale and the repetitive term
        p_scale = c.pitch_scale + w * (c.pitch_scale_still - c.pitch_scale) if w > 0.0 else c.pitch_scale
        self.u_roll, self.i_roll = self._axis(self.f_roll - roll_target, roll_rate, self.i_roll, c.roll_scale)
        self.u_pitch, self.i_pitch = self._axis(self.f_pitch - pitch_target, pitch_rate, self.i_pitch, p_scale)
        if gait_phase is not None and c.repetitive_gain > 0.0:
            if w > 0.0:
                n = c.repetitive_bins
                k = int(gait_phase * n) % n
                j = (k - self._lead_bins) % n  # the bin whose correction shaped this error
                g, q, lim = c.repetitive_gain, c.repetitive_forget, c.repetitive_limit
                er, ep = self.f_roll - roll_target, self.f_pitch - pitch_target
                self.ff_roll[j] = _clip(q * self.ff_roll[j] + g * er, lim)
                self.ff_pitch[j] = _clip(q * self.ff_pitch[j] + g * ep, lim)
                lo = c.output_limit
                self.u_roll = _clip(self.u_roll + w * self.ff_roll[k], lo)
                self.u_pitch = _clip(self.u_pitch + w * self.ff_pitch[k], lo)
        return self.u_roll, self.u_pitch

    def still_weight(self, forward_command: float | None) -> float:
        """Weight in [0, 1] of the "still" (zero forward command) gains: ``1 − |vx| /
        pitch_schedule_vx`` clipped at 0; 0 for ``None``."""
        if forward_command is None:
            return 0.0
        w = 1.0 - abs(forward_command) / self.cfg.pitch_schedule_vx
        return w if w > 0.0 else 0.0

    def pitch_gain_scale(self, forward_command: float | None) -> float:
        """Pitch gain multiplier for a forward command (m/s): ``pitch_scale_still`` at 0,
        ``pitch_scale`` from ``|vx| >= pitch_schedule_vx`` on (and for ``None``), linear in
        between."""
        c = self.cfg
        w = self.still_weight(forward_command)
        return c.pitch_scale + w * (c.pitch_scale_still - c.pitch_scale) if w > 0.0 else c.pitch_scale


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
