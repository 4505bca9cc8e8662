"""The three layers composed: body PID → leg trajectories (trot) → closed-form IK → servo targets.

``Controller(config, robot_params).step(t, state, command) -> q (12,)`` once per control period
(``config.dt``; 100 Hz by default). Per leg, in the trunk frame (x forward, y left, z up):

1. Reference point ``r_i = hip_i + (front_i·foot_x_offset, side_i·foot_y_offset, −body_height)``.
2. Leg layer (:mod:`quadgsl.control.gait`): the command ``(vx, vy, wz)`` (slew-rate limited) gives
   the leg velocity ``v_i = (vx − wz·r_y, vy + wz·r_x)``; in stance the foot follows the sinusoidal
   stance from its touchdown point backward at ``v_i`` plus a slip correction (the integral of
   command − estimate, ``raibert.speed_gain_ki``, clipped); in swing it follows the 12-point Bezier
   from its lift-off point to the Raibert touchdown ``(T_st/2)·v_meas_i + kv·(v_meas_i − v_i)``
   (``v_meas_i`` from the estimated linear velocity and the commanded yaw rate: the gyro's yaw rate
   swings at the gait frequency).
3. Body layer (:mod:`quadgsl.control.body`): the roll/pitch PID output rotates the foot targets
   about the trunk centre, which levels the trunk (the vertical part of the rotation in full, the
   horizontal part scaled by ``body.horizontal_fraction``); the pitch gains are scheduled on the
   slew-limited forward command (stronger when it is near zero, see :class:`BodyPID`).
4. Joint layer (:mod:`quadgsl.control.kinematics`): closed-form IK → 12 joint angles clipped to the
   joint ranges. ``last_reachable`` tells whether every target was reachable.

The hot path is pure-Python scalar math (no numpy temporaries, constants unpacked once per call,
the IK inlined per leg with its geometry precomputed): ~30 µs per call on this machine.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import pi, sin
from types import SimpleNamespace

import numpy as np

from quadgsl import QuadgslError
from quadgsl.control.body import BodyPID, tilt_matrix
from quadgsl.control.config import ControllerConfig
from quadgsl.control.gait import TROT_OFFSETS, leg_phase, swing_profile
from quadgsl.control.kinematics import LegKinematics, scalar_leg_ik
from quadgsl.robot.params import DEFAULT_PARAMS, RobotParams

__all__ = ["RobotState", "Controller", "check_command"]

#: Index of each leg's diagonal pair (0: phase offset 0, 1: offset 0.5), from TROT_OFFSETS.
_PAIR = tuple(0 if o == 0.0 else 1 for o in TROT_OFFSETS)


@dataclass
class RobotState:
    """What the controller reads each period (estimated state).

    roll, pitch (rad): trunk attitude from the IMU quaternion (ZYX Euler, pitch > 0 = nose down).
    gyro (3,) rad/s: IMU angular rate, trunk frame. velocity (3,) m/s: trunk linear velocity in the
    trunk frame (the simulator's free-joint velocity stands in for visual odometry).
    """

    roll: float = 0.0
    pitch: float = 0.0
    gyro: np.ndarray = field(default_factory=lambda: np.zeros(3))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))


def check_command(command, config: ControllerConfig) -> tuple[float, float, float]:
    """Validate a ``(vx, vy, wz)`` command against the gait's limits; QuadgslError if not."""
    try:
        vx, vy, wz = (float(c) for c in command)
    except (TypeError, ValueError):
        raise QuadgslError(f"command must be three numbers VX,VY,WZ, got {command!r}") from None
    lim = config.limits
    for name, v, m, unit in (("vx", vx, lim.max_vx, "m/s"), ("vy", vy, lim.max_vy, "m/s"),
                             ("wz", wz, lim.max_wz, "rad/s")):
        if not np.isfinite(v):
            raise QuadgslError(f"command {name}={v} is not finite")
        if abs(v) > m + 1e-12:
            raise QuadgslError(f"command {name}={v} {unit} exceeds the gait's limit ±{m} {unit} "
                               f"(limits.max_{name})")
    return vx, vy, wz


class Controller:
    """Stateful three-layer controller; see the module docstring. Each layer is also usable alone
    (``gait`` functions, :class:`BodyPID`, :class:`LegKinematics`)."""

    def __init__(self, config: ControllerConfig | None = None, robot_params: RobotParams | None = None,
                 body_control: bool = True):
        self.config = config or ControllerConfig()
        self.params = robot_params or DEFAULT_PARAMS
        self.body_control = bool(body_control)
        self.kin = LegKinematics.from_params(self.params)
        c = self.config
        g = c.gait
        self.dt = c.dt
        self.ref = [
            (float(h[0] + f * g.foot_x_offset), float(h[1] + s * g.foot_y_offset), float(h[2] - g.body_height))
            for h, f, s in zip(self.kin.hips, self.kin.front, self.kin.side)
        ]
        self._hips = [tuple(float(v) for v in h) for h in self.kin.hips]
        self._side = [float(s) for s in self.kin.side]
        # joint ranges of the model, the knee further limited by config.joint (never straight)
        self._qmin = [float(v) for v in self.kin.q_min]
        self._qmax = [float(v) for v in self.kin.q_max]
        self._qmin[2] = max(self._qmin[2], c.joint.knee_min)
        self._qmax[2] = min(self._qmax[2], c.joint.knee_max)
        #: the IK clipped to those ranges (``reachable`` False where clipped)
        self._ik = scalar_leg_ik(self.kin.l1, self.kin.l2, self.kin.d, tuple(self._qmin), tuple(self._qmax))
        self.body = BodyPID(c.body, self.dt, g.period)
        lim = c.limits
        self._slew_steps = (lim.max_accel * self.dt, lim.max_accel * self.dt, lim.max_yaw_accel * self.dt)
        rb, st = c.raibert, c.stance
        # the hot loop's constants, unpacked once per step (fewer attribute lookups)
        self._k = (
            g.period, g.duty, 1.0 - g.duty, c.t_stance, g.swing_height, st.depth, st.max_half_stride,
            st.max_half_stride + rb.max_offset, rb.kv, rb.max_offset, self.dt / (rb.velocity_filter + self.dt),
            rb.speed_gain_ki, (rb.speed_correction_limit, rb.speed_correction_limit, rb.yaw_correction_limit),
            c.body.horizontal_fraction)
        #: per leg: (index, reference point, diagonal pair, hip, side) for the control loop
        self._legs = tuple((i, *self.ref[i], _PAIR[i], *self._hips[i], self._side[i]) for i in range(4))
        self.q = np.zeros(12)
        self.reset()

    def reset(self) -> None:
        """Back to standing: feet at the reference points, integrators cleared, command zero."""
        self.body.reset()
        self.cmd = [0.0, 0.0, 0.0]  # slew-limited command in force
        self.v_f = [0.0, 0.0, 0.0]  # low-passed measured (vx, vy, wz)
        self.stance = [True] * 4
        self.off = [[0.0, 0.0] for _ in range(4)]  # current horizontal foot offset from ref
        self.td = [[0.0, 0.0] for _ in range(4)]  # touchdown offset of the current stance
        self.lo = [[0.0, 0.0] for _ in range(4)]  # lift-off offset of the current swing
        self.feet = [list(r) for r in self.ref]
        self.speed_i = [0.0, 0.0, 0.0]
        self.last_reachable = True
        self.t_last = None
        self._ik_into(self.ref)

    # ------------------------------------------------------------------ pieces
    def _ik_into(self, feet) -> bool:
        ok = True
        q = self.q
        ik = self._ik
        for i in range(4):
            hx, hy, hz = self._hips[i]
            fx, fy, fz = feet[i]
            a, h, k, r = ik(fx - hx, fy - hy, fz - hz, self._side[i])
            ok = ok and r
            j = 3 * i
            q[j], q[j + 1], q[j + 2] = a, h, k
        self.last_reachable = ok
        return ok

    # ------------------------------------------------------------------ the step
    def step(self, t: float, state: RobotState, command) -> np.ndarray:
        """Servo targets ``(12,)`` (``data.ctrl`` order; a buffer reused between calls) for time
        ``t`` (s), estimated ``state`` and body-frame command ``(vx, vy, wz)``."""
        (period, duty, swing_frac, t_st, h_sw, depth, Lmax, lim_td, kv, clip_fb, a, speed_ki, speed_lims,
         hfrac) = self._k
        # slew-rate limit of the command in force (_slew, inlined)
        cmd = self.cmd
        s0, s1, s2 = self._slew_steps
        c0, c1, c2 = command
        e = c0 - cmd[0]
        cmd[0] += s0 if e > s0 else (-s0 if e < -s0 else e)
        e = c1 - cmd[1]
        cmd[1] += s1 if e > s1 else (-s1 if e < -s1 else e)
        e = c2 - cmd[2]
        cmd[2] += s2 if e > s2 else (-s2 if e < -s2 else e)
        # velocity estimate, low-passed
        mvx, mvy, _ = state.velocity.tolist()
        g0, g1, g2 = state.gyro.tolist()
        vf = self.v_f
        vf[0] += a * (mvx - vf[0])
        vf[1] += a * (mvy - vf[1])
        vf[2] += a * (g2 - vf[2])
        vx, vy, wz = cmd
        # integral speed correction against slip (added to the stance speed)
        si = self.speed_i
        if speed_ki > 0.0:
            g_dt = speed_ki * self.dt
            for j in range(3):
                lim = speed_lims[j]
                v = si[j] + g_dt * (cmd[j] - vf[j])
                si[j] = lim if v > lim else (-lim if v < -lim else v)
        svx, svy, swz = vx + si[0], vy + si[1], wz + si[2]
        if self.body_control:
            ur, up = self.body.update(state.roll, state.pitch, g0, g1,
                                      forward_command=vx, gait_phase=(t % period) / period)
            R0, R1, R2, R3, R4, R5, R6, R7, R8 = tilt_matrix(ur, up)
            tilt = True
        else:
            tilt = False
        half_t = 0.5 * t_st
        g_fb = half_t + kv  # Raibert feedback gain on (v - v_des): (T_st/2)·v + kv·(v − v_des)
        # the diagonal pairs share their phase (gait.leg_phase, inlined) and their swing profile
        tp = t / period
        phi0, phi1 = (tp + 0.0) % 1.0, (tp + 0.5) % 1.0
        ph = ((True, phi0 / duty) if phi0 < duty else (False, (phi0 - duty) / swing_frac),
              (True, phi1 / duty) if phi1 < duty else (False, (phi1 - duty) / swing_frac))
        prof = [None, None]
        feet, offs, tds, los, stance, q = self.feet, self.off, self.td, self.lo, self.stance, self.q
        mx, my = vf[0], vf[1]
        ik = self._ik
        ok = True
        for i, rx, ry, rz, pair, hpx, hpy, hpz, side in self._legs:
            in_stance, s = ph[pair]
            off = offs[i]
            if in_stance:
                td = tds[i]
                if not stance[i]:  # touchdown
                    td[0], td[1] = off
                    stance[i] = True
                # leg velocity v + w × r with the slip-corrected command; half stride L = v·T_st/2
                hx, hy = half_t * (svx - swz * ry), half_t * (svy + swz * rx)
                n2 = hx * hx + hy * hy
                if n2 > Lmax * Lmax:
                    f = Lmax / n2**0.5
                    hx, hy = hx * f, hy * f
                # stance_point: centre td − L, x = centre + L(1 − 2s), z = −δ sin(πs)
                k2 = 2.0 * s
                ox, oy, oz = td[0] - hx * k2, td[1] - hy * k2, -depth * sin(pi * s)
            else:
                lo = los[i]
                if stance[i]:  # lift-off
                    lo[0], lo[1] = off
                    stance[i] = False
                # Raibert touchdown (raibert_touchdown, inlined): desired leg velocity from the
                # command; measured from the velocity estimate with the commanded yaw part (the
                # gyro's yaw rate swings at the gait frequency and would jitter every touchdown)
                dvx, dvy = vx - wz * ry, vy + wz * rx
                ex, ey = g_fb * ((mx - wz * ry) - dvx), g_fb * ((my + wz * rx) - dvy)
                ex = clip_fb if ex > clip_fb else (-clip_fb if ex < -clip_fb else ex)
                ey = clip_fb if ey > clip_fb else (-clip_fb if ey < -clip_fb else ey)
                px, py = half_t * dvx + ex, half_t * dvy + ey
                n2 = px * px + py * py
                if n2 > lim_td * lim_td:
                    f = lim_td / n2**0.5
                    px, py = px * f, py * f
                pr = prof[pair]
                if pr is None:
                    pr = prof[pair] = swing_profile(s)
                u, w = pr
                lx, ly = lo
                ox, oy, oz = lx + (px - lx) * u, ly + (py - ly) * u, h_sw * w
            off[0], off[1] = ox, oy
            fx, fy, fz = rx + ox, ry + oy, rz + oz
            if tilt:
                rx_ = R0 * fx + R1 * fy + R2 * fz
                ry_ = R3 * fx + R4 * fy + R5 * fz
                fz = R6 * fx + R7 * fy + R8 * fz
                fx, fy = fx + hfrac * (rx_ - fx), fy + hfrac * (ry_ - fy)
            f3 = feet[i]
            f3[0], f3[1], f3[2] = fx, fy, fz
            # joint layer (_ik_into, inlined for the loop): IK clipped to the joint ranges
            qa, qh, qk, r = ik(fx - hpx, fy - hpy, fz - hpz, side)
            ok = ok and r
            j = 3 * i
            q[j], q[j + 1], q[j + 2] = qa, qh, qk
        self.last_reachable = ok
        self.t_last = t
        return self.q

    def foot_targets(self) -> np.ndarray:
        """``(4, 3)`` foot targets (trunk frame) of the last step."""
        return np.array(self.feet)
