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

The hot path, :func:`control_step`, is compiled with numba (:mod:`quadgsl.control._jit`): one
call per period runs all three layers on the controller's state arrays (the body layer's
:func:`~quadgsl.control.body.body_update`, the leg layer's
:func:`~quadgsl.control.gait.swing_profile`, the joint layer's
:func:`~quadgsl.control.kinematics.ik_core`: the same functions the layers expose alone). ~2 µs
per call instead of ~33 µs as plain Python (``benchmarks/bench_fullstack.py`` splits a period's
cost); ``control_step.py_func`` is the same source run by Python.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from math import pi, sin

import numpy as np

from quadgsl import QuadgslError
from quadgsl.control._jit import jit
from quadgsl.control.body import BodyPID, body_update, tilt_matrix
from quadgsl.control.config import ControllerConfig
from quadgsl.control.gait import TROT_OFFSETS, swing_profile
from quadgsl.control.kinematics import LegKinematics, ik_core, ik_geometry
from quadgsl.robot.params import DEFAULT_PARAMS, RobotParams

__all__ = ["Controller", "RobotState", "check_command", "control_step"]

#: Index of each leg's diagonal pair (0: phase offset 0, 1: offset 0.5), from TROT_OFFSETS.
_PAIR = tuple(0 if o == 0.0 else 1 for o in TROT_OFFSETS)

# Layout of the controller's constants vector (``Controller.constants``).
(
    K_PERIOD,
    K_DUTY,
    K_SWING_FRAC,
    K_T_STANCE,
    K_SWING_HEIGHT,
    K_DEPTH,
    K_MAX_HALF,
    K_LIM_TD,
    K_KV,
    K_CLIP_FB,
    K_ALPHA_V,
    K_SPEED_KI,
    K_SPEED_LIM,
    K_SPEED_LIM_Y,
    K_SPEED_LIM_WZ,
    K_HFRAC,
    K_SLEW,
    K_SLEW_Y,
    K_SLEW_WZ,
    K_DT,
    K_SIZE,
) = range(21)
# ... of the per-leg geometry rows (``Controller.legs``, (4, L_SIZE))
(L_RX, L_RY, L_RZ, L_PAIR, L_HX, L_HY, L_HZ, L_SIDE, L_SIZE) = range(9)
# ... of the per-leg state rows (``Controller.leg_state``, (4, LS_SIZE)): stance flag (1/0) and the
# current / touchdown / lift-off horizontal foot offsets from the reference point
(LS_STANCE, LS_OFF_X, LS_OFF_Y, LS_TD_X, LS_TD_Y, LS_LO_X, LS_LO_Y, LS_SIZE) = range(8)
# ... of the command state (``Controller.command_state``): slew-limited command, low-passed
# measured (vx, vy, wz), integral speed correction
(C_CMD, C_VF, C_SI, C_SIZE) = (0, 3, 6, 9)


@dataclass
class RobotState:
    """What the controller reads each period (estimated state).

    roll, pitch (rad): trunk attitude (ZYX Euler, pitch > 0 = nose down). gyro (3,) rad/s: IMU
    angular rate, trunk frame. velocity (3,) m/s: trunk linear velocity in the trunk frame (the
    Raibert and slip-correction input). The walker fills it with the simulator's truth or with a
    :class:`~quadgsl.control.estimator.StateEstimator`'s estimate (``state = ideal|estimated``).
    """

    roll: float = 0.0
    pitch: float = 0.0
    gyro: np.ndarray = field(default_factory=lambda: np.zeros(3))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))


def check_command(
    command: Sequence[float] | np.ndarray, config: ControllerConfig
) -> tuple[float, float, float]:
    """Validate a ``(vx, vy, wz)`` command against the gait's limits; QuadgslError if not."""
    try:
        vx, vy, wz = (float(c) for c in command)
    except (TypeError, ValueError):
        raise QuadgslError(f"command must be three numbers VX,VY,WZ, got {command!r}") from None
    lim = config.limits
    for name, v, m, unit in (
        ("vx", vx, lim.max_vx, "m/s"),
        ("vy", vy, lim.max_vy, "m/s"),
        ("wz", wz, lim.max_wz, "rad/s"),
    ):
        if not np.isfinite(v):
            raise QuadgslError(f"command {name}={v} is not finite")
        if abs(v) > m + 1e-12:
            raise QuadgslError(
                f"command {name}={v} {unit} exceeds the gait's limit ±{m} {unit} "
                f"(limits.max_{name})"
            )
    return vx, vy, wz


@jit
def control_step(
    t: float,
    roll: float,
    pitch: float,
    gyro: np.ndarray,
    velocity: np.ndarray,
    c0: float,
    c1: float,
    c2: float,
    body_on: bool,
    k: np.ndarray,
    legs: np.ndarray,
    cs: np.ndarray,
    ls: np.ndarray,
    feet: np.ndarray,
    q: np.ndarray,
    ikg: np.ndarray,
    bc: np.ndarray,
    bs: np.ndarray,
    ff: np.ndarray,
) -> bool:
    """One control period of the three layers (module docstring), compiled. Inputs: time ``t`` (s),
    IMU roll/pitch (rad), ``gyro (3,)`` (rad/s) and ``velocity (3,)`` (m/s, trunk frame), the
    command ``(c0, c1, c2)`` = (vx, vy, wz), ``body_on``. Constants: ``k (K_SIZE,)``, ``legs (4,
    L_SIZE)``, ``ikg`` (:func:`ik_geometry`), ``bc`` (:func:`body_constants`). State, updated in
    place: ``cs (C_SIZE,)``, ``ls (4, LS_SIZE)``, the body PID's ``bs`` and ``ff``. Outputs: ``feet
    (4, 3)`` foot targets (trunk frame) and ``q (12,)`` servo targets. Returns whether every target
    was reachable within the joint ranges."""
    period, duty, swing_frac, t_st = k[K_PERIOD], k[K_DUTY], k[K_SWING_FRAC], k[K_T_STANCE]
    h_sw, depth, Lmax, lim_td = k[K_SWING_HEIGHT], k[K_DEPTH], k[K_MAX_HALF], k[K_LIM_TD]
    kv, clip_fb, a, speed_ki, hfrac = k[K_KV], k[K_CLIP_FB], k[K_ALPHA_V], k[K_SPEED_KI], k[K_HFRAC]
    # slew-rate limit of the command in force
    cmd = (c0, c1, c2)
    for j in range(3):
        sj = k[K_SLEW + j]
        e = cmd[j] - cs[C_CMD + j]
        cs[C_CMD + j] += sj if e > sj else (-sj if e < -sj else e)
    # velocity estimate, low-passed
    cs[C_VF] += a * (velocity[0] - cs[C_VF])
    cs[C_VF + 1] += a * (velocity[1] - cs[C_VF + 1])
    cs[C_VF + 2] += a * (gyro[2] - cs[C_VF + 2])
    vx, vy, wz = cs[C_CMD], cs[C_CMD + 1], cs[C_CMD + 2]
    # integral speed correction against slip (added to the stance speed)
    if speed_ki > 0.0:
        g_dt = speed_ki * k[K_DT]
        for j in range(3):
            lim = k[K_SPEED_LIM + j]
            v = cs[C_SI + j] + g_dt * (cs[C_CMD + j] - cs[C_VF + j])
            cs[C_SI + j] = lim if v > lim else (-lim if v < -lim else v)
    svx, svy, swz = vx + cs[C_SI], vy + cs[C_SI + 1], wz + cs[C_SI + 2]
    R0 = R1 = R2 = R3 = R4 = R5 = R6 = R7 = R8 = 0.0
    if body_on:
        ur, up = body_update(
            bc, bs, ff, roll, pitch, gyro[0], gyro[1], 0.0, 0.0, vx, (t % period) / period
        )
        R0, R1, R2, R3, R4, R5, R6, R7, R8 = tilt_matrix(ur, up)
    half_t = 0.5 * t_st
    g_fb = half_t + kv  # Raibert feedback gain on (v - v_des): (T_st/2)·v + kv·(v − v_des)
    # the diagonal pairs share their phase (gait.leg_phase) and their swing profile
    tp = t / period
    phi0, phi1 = (tp + 0.0) % 1.0, (tp + 0.5) % 1.0
    st0, st1 = phi0 < duty, phi1 < duty
    s0 = phi0 / duty if st0 else (phi0 - duty) / swing_frac
    s1 = phi1 / duty if st1 else (phi1 - duty) / swing_frac
    u0, w0 = swing_profile(s0) if not st0 else (0.0, 0.0)
    u1, w1 = swing_profile(s1) if not st1 else (0.0, 0.0)
    mx, my = cs[C_VF], cs[C_VF + 1]
    ok = True
    for i in range(4):
        rx, ry, rz, hpx, hpy, hpz, side = (
            legs[i, L_RX],
            legs[i, L_RY],
            legs[i, L_RZ],
            legs[i, L_HX],
            legs[i, L_HY],
            legs[i, L_HZ],
            legs[i, L_SIDE],
        )
        first = legs[i, L_PAIR] == 0.0
        in_stance, s = (st0, s0) if first else (st1, s1)
        if in_stance:
            if ls[i, LS_STANCE] == 0.0:  # touchdown
                ls[i, LS_TD_X], ls[i, LS_TD_Y], ls[i, LS_STANCE] = (
                    ls[i, LS_OFF_X],
                    ls[i, LS_OFF_Y],
                    1.0,
                )
            # leg velocity v + w × r with the slip-corrected command; half stride L = v·T_st/2
            hx, hy = half_t * (svx - swz * ry), half_t * (svy + swz * rx)
            n2 = hx * hx + hy * hy
            if n2 > Lmax * Lmax:
                f = Lmax / n2**0.5
                hx, hy = hx * f, hy * f
            # stance_point: centre td − L, x = centre + L(1 − 2s), z = −δ sin(πs)
            k2 = 2.0 * s
            ox, oy, oz = ls[i, LS_TD_X] - hx * k2, ls[i, LS_TD_Y] - hy * k2, -depth * sin(pi * s)
        else:
            if ls[i, LS_STANCE] != 0.0:  # lift-off
                ls[i, LS_LO_X], ls[i, LS_LO_Y], ls[i, LS_STANCE] = (
                    ls[i, LS_OFF_X],
                    ls[i, LS_OFF_Y],
                    0.0,
                )
            # Raibert touchdown (gait.raibert_touchdown): desired leg velocity from the command;
            # measured from the velocity estimate with the commanded yaw part (the gyro's yaw rate
            # swings at the gait frequency and would jitter every touchdown)
            dvx, dvy = vx - wz * ry, vy + wz * rx
            ex, ey = g_fb * ((mx - wz * ry) - dvx), g_fb * ((my + wz * rx) - dvy)
            ex = clip_fb if ex > clip_fb else (-clip_fb if ex < -clip_fb else ex)
            ey = clip_fb if ey > clip_fb else (-clip_fb if ey < -clip_fb else ey)
            px, py = half_t * dvx + ex, half_t * dvy + ey
            n2 = px * px + py * py
            if n2 > lim_td * lim_td:
                f = lim_td / n2**0.5
                px, py = px * f, py * f
            u, w = (u0, w0) if first else (u1, w1)
            lx, ly = ls[i, LS_LO_X], ls[i, LS_LO_Y]
            ox, oy, oz = lx + (px - lx) * u, ly + (py - ly) * u, h_sw * w
        ls[i, LS_OFF_X], ls[i, LS_OFF_Y] = ox, oy
        fx, fy, fz = rx + ox, ry + oy, rz + oz
        if body_on:
            rx_ = R0 * fx + R1 * fy + R2 * fz
            ry_ = R3 * fx + R4 * fy + R5 * fz
            fz = R6 * fx + R7 * fy + R8 * fz
            fx, fy = fx + hfrac * (rx_ - fx), fy + hfrac * (ry_ - fy)
        feet[i, 0], feet[i, 1], feet[i, 2] = fx, fy, fz
        # joint layer: IK clipped to the joint ranges
        qa, qh, qk, r = ik_core(fx - hpx, fy - hpy, fz - hpz, side, ikg)
        ok = ok and r
        q[3 * i], q[3 * i + 1], q[3 * i + 2] = qa, qh, qk
    return ok


def _joint_limits(
    kin: LegKinematics, c: ControllerConfig
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """``(q_min, q_max)`` (abduction, hip, knee; rad): the model's joint ranges, the knee further
    limited by ``config.joint`` (never straight)."""
    qmin = [float(v) for v in kin.q_min]
    qmax = [float(v) for v in kin.q_max]
    qmin[2] = max(qmin[2], c.joint.knee_min)
    qmax[2] = min(qmax[2], c.joint.knee_max)
    return (qmin[0], qmin[1], qmin[2]), (qmax[0], qmax[1], qmax[2])


def controller_constants(c: ControllerConfig) -> np.ndarray:
    """The constants vector ``(K_SIZE,)`` of :func:`control_step` for config ``c``."""
    g, lim, rb, st, dt = c.gait, c.limits, c.raibert, c.stance, c.dt
    k = np.zeros(K_SIZE)
    k[K_PERIOD], k[K_DUTY], k[K_SWING_FRAC], k[K_T_STANCE] = (
        g.period,
        g.duty,
        1.0 - g.duty,
        c.t_stance,
    )
    k[K_SWING_HEIGHT], k[K_DEPTH], k[K_MAX_HALF] = g.swing_height, st.depth, st.max_half_stride
    k[K_LIM_TD], k[K_KV], k[K_CLIP_FB] = (
        st.max_half_stride + rb.max_offset,
        rb.kv,
        rb.max_offset,
    )
    k[K_ALPHA_V], k[K_SPEED_KI] = dt / (rb.velocity_filter + dt), rb.speed_gain_ki
    k[K_SPEED_LIM : K_SPEED_LIM_WZ + 1] = (
        rb.speed_correction_limit,
        rb.speed_correction_limit,
        rb.yaw_correction_limit,
    )
    k[K_HFRAC], k[K_DT] = c.body.horizontal_fraction, dt
    k[K_SLEW : K_SLEW_WZ + 1] = (
        lim.max_accel * dt,
        lim.max_accel * dt,
        lim.max_yaw_accel * dt,
    )
    return k


class Controller:
    """Stateful three-layer controller; see the module docstring. Each layer is also usable alone
    (``gait`` functions, :class:`BodyPID`, :class:`LegKinematics`).

    Its numbers live in arrays that :func:`control_step` reads and updates: ``constants``,
    ``legs``, ``command_state``, ``leg_state``, ``feet (4, 3)``, ``q (12,)`` and the body PID's;
    ``cmd``, ``v_f``, ``speed_i`` (3,), ``off``, ``td``, ``lo`` (4, 2) are views of them and
    ``stance`` (4,) bool a copy."""

    def __init__(
        self,
        config: ControllerConfig | None = None,
        robot_params: RobotParams | None = None,
        body_control: bool = True,
    ) -> None:
        self.config = config or ControllerConfig()
        self.params = robot_params or DEFAULT_PARAMS
        self.body_control = bool(body_control)
        self.kin = LegKinematics.from_params(self.params)
        c = self.config
        g = c.gait
        self.dt = c.dt
        self.ref = [
            (
                float(h[0] + f * g.foot_x_offset),
                float(h[1] + s * g.foot_y_offset),
                float(h[2] - g.body_height),
            )
            for h, f, s in zip(self.kin.hips, self.kin.front, self.kin.side)
        ]
        qmin, qmax = _joint_limits(self.kin, c)
        #: the IK clipped to those ranges (``reachable`` False where clipped)
        self.ik_geometry = ik_geometry(self.kin.l1, self.kin.l2, self.kin.d, qmin, qmax)
        self.body = BodyPID(c.body, self.dt, g.period)
        self.constants = controller_constants(c)
        self.legs = np.array(
            [(*self.ref[i], _PAIR[i], *self.kin.hips[i], self.kin.side[i]) for i in range(4)],
            dtype=float,
        )
        self.command_state = np.zeros(C_SIZE)
        self.leg_state = np.zeros((4, LS_SIZE))
        self.feet = np.zeros((4, 3))
        self.q = np.zeros(12)
        self.cmd = self.command_state[C_CMD : C_CMD + 3]  # slew-limited command in force
        self.v_f = self.command_state[C_VF : C_VF + 3]  # low-passed measured (vx, vy, wz)
        self.speed_i = self.command_state[C_SI : C_SI + 3]
        # current horizontal foot offset from ref
        self.off = self.leg_state[:, LS_OFF_X : LS_OFF_Y + 1]
        self.td = self.leg_state[:, LS_TD_X : LS_TD_Y + 1]  # touchdown offset of the current stance
        self.lo = self.leg_state[:, LS_LO_X : LS_LO_Y + 1]  # lift-off offset of the current swing
        b = self.body
        self._arrays = (
            self.constants,
            self.legs,
            self.command_state,
            self.leg_state,
            self.feet,
            self.q,
            self.ik_geometry,
            b.constants,
            b.state,
            b.ff,
        )
        self.last_reachable = True
        self.t_last: float | None = None
        self.reset()

    @property
    def stance(self) -> np.ndarray:
        """``(4,)`` bool: whether each leg is in stance."""
        stance: np.ndarray = self.leg_state[:, LS_STANCE] != 0.0
        return stance

    def reset(self) -> None:
        """Back to standing: feet at the reference points, integrators cleared, command zero."""
        self.body.reset()
        self.command_state[:] = 0.0
        self.leg_state[:] = 0.0
        self.leg_state[:, LS_STANCE] = 1.0
        self.feet[:] = self.ref
        self.last_reachable = True
        self.t_last = None
        self._ik_into(self.ref)

    # ------------------------------------------------------------------ pieces
    def _ik_into(self, feet: Sequence[tuple[float, float, float]] | np.ndarray) -> bool:
        ok = True
        q = self.q
        for i in range(4):
            hx, hy, hz = self.legs[i, L_HX : L_HZ + 1]
            fx, fy, fz = feet[i]
            a, h, k, r = ik_core(
                float(fx - hx),
                float(fy - hy),
                float(fz - hz),
                float(self.legs[i, L_SIDE]),
                self.ik_geometry,
            )
            ok = ok and r
            j = 3 * i
            q[j], q[j + 1], q[j + 2] = a, h, k
        self.last_reachable = ok
        return ok

    # ------------------------------------------------------------------ the step
    def step(
        self, t: float, state: RobotState, command: Sequence[float] | np.ndarray
    ) -> np.ndarray:
        """Servo targets ``(12,)`` (``data.ctrl`` order; a buffer reused between calls) for time
        ``t`` (s), estimated ``state`` and body-frame command ``(vx, vy, wz)``. ``state.gyro`` and
        ``state.velocity`` are float64 arrays (3,)."""
        c0, c1, c2 = command
        self.last_reachable = control_step(
            float(t),
            float(state.roll),
            float(state.pitch),
            state.gyro,
            state.velocity,
            float(c0),
            float(c1),
            float(c2),
            self.body_control,
            *self._arrays,
        )
        self.t_last = t
        return self.q

    def foot_targets(self) -> np.ndarray:
        """``(4, 3)`` foot targets (trunk frame) of the last step."""
        return self.feet.copy()
