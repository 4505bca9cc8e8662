"""The metrics of a walk (:func:`walk_metrics`) and the result of ``run_walk``
(:class:`WalkResult`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from quadgsl import QuadgslError
from quadgsl.robot.params import JOINT_KINDS

if TYPE_CHECKING:  # annotations only: quadgsl.sim.walk imports this module
    from quadgsl.sim.walk import Walker


@dataclass
class WalkResult:
    """A walk's metrics (``metrics``: the JSON of ``quadgsl walk --json``) and per-step ``logs``
    (``{name: (N,)}`` for ``LOG_FIELDS``).

    Metrics: ``terrain``, ``seed``, ``body_control``, ``sim_seconds``, ``wall_seconds``,
    ``realtime_factor`` (sim/wall, including world build), ``commanded [vx, vy, wz]``,
    ``achieved [vx, vy, wz]`` (trunk frame, mean after ``startup_s``), ``speed_ratio`` (achieved
    projected on the command / |command|², yaw weighted by the hip radius; 1 = perfect),
    ``tracking_error`` (|achieved − commanded| / |commanded|, same weighting; absolute when the
    command is zero), ``roll_rms_deg``, ``pitch_rms_deg``, ``tilt_rms_deg`` (sqrt of the sum of the
    two mean squares), ``fell``, ``fall_time`` (s or None), ``distance_m`` (trunk path length in the
    horizontal plane, sampled at 10 Hz), ``displacement_m`` (net, start to end), and the
    energetics (:mod:`quadgsl.sim.walk_energy`; None with ``WalkParams(log_power_slip=False)``):
    ``mech_power_w`` (mean positive mechanical power Σ max(0, τ_net·ω), τ_net = actuator +
    damping + friction loss), ``cost_of_transport`` (mechanical: mech energy / (m g distance),
    None below ``min_cot_distance``), ``electrical_power_w`` and ``electrical_cot`` (the servos'
    DC-motor estimate, :mod:`quadgsl.robot.servo_power`), ``abs_actuator_power_w`` (mean of
    Σ|τ_a·ω| over the actuator forces alone: counts the power burnt in the damping too, not a
    mechanical power), ``saturation`` and ``saturation_abduction|hip|knee`` (fraction of servo
    samples at the torque limit, all 12 and per joint kind), ``foot_slip`` (mean slip speed of
    contact feet, m/s), ``controller_hz``, ``physics_dt``.
    """

    metrics: dict[str, Any]
    logs: dict[str, np.ndarray] = field(repr=False)

    def __getitem__(self, key: str) -> Any:
        return self.metrics[key]


#: Radius (m) converting a yaw rate into a tangential speed when comparing commands: the hips'
#: distance from the trunk centre (hypot(0.12, 0.11)).
_YAW_RADIUS = 0.163


def walk_metrics(
    walker: Walker, command: Sequence[float], startup_s: float, wall_seconds: float | None
) -> dict[str, Any]:
    """The metrics of the walk logged by ``walker`` (:class:`WalkResult`) for a constant
    ``command (vx, vy, wz)``, after ``startup_s``; ``wall_seconds`` gives the realtime factor."""
    log = walker.log
    t = log.column("t")
    c = np.asarray(command, dtype=float)
    sel = t > startup_s
    if not sel.any():
        sel = np.ones_like(t, dtype=bool)
    if len(t) == 0:
        raise QuadgslError("no control steps were run")
    ach = np.array([log.column(n)[sel].mean() for n in ("vx", "vy", "wz")])
    wgt = np.array([1.0, 1.0, _YAW_RADIUS])
    cw, aw = c * wgt, ach * wgt
    cn = float(np.dot(cw, cw))
    if cn > 0:
        ratio = float(np.dot(aw, cw) / cn)
        err = float(np.linalg.norm(aw - cw) / math.sqrt(cn))
    else:
        ratio, err = None, float(np.linalg.norm(aw - cw))
    roll, pitch = log.column("roll")[sel], log.column("pitch")[sel]
    r_ms, p_ms = float(np.mean(roll**2)), float(np.mean(pitch**2))
    x, y = log.column("x"), log.column("y")
    stride = max(1, int(round(0.1 / walker.dt)))
    xs, ys = x[sel][::stride], y[sel][::stride]
    dist = float(np.hypot(np.diff(xs), np.diff(ys)).sum()) if len(xs) > 1 else 0.0
    dur = float(t[sel][-1] - t[sel][0]) if sel.sum() > 1 else 0.0
    weight = float(walker.world.params.total_mass) * 9.81
    moving = dist >= walker.params.min_cot_distance
    energy = _energetics(walker, sel, dur, weight * dist if moving else None)
    slips = log.column("slip")[sel]
    slip = float(np.nanmean(slips)) if np.isfinite(slips).any() else None
    fall_time = None
    if walker.fallen:
        fall_time = float(t[-1])
    sim_s = float(t[-1])
    return {
        "sim_seconds": sim_s,
        "wall_seconds": wall_seconds,
        "realtime_factor": (sim_s / wall_seconds) if wall_seconds else None,
        "commanded": c.tolist(),
        "achieved": ach.tolist(),
        "speed_ratio": ratio,
        "tracking_error": err,
        "roll_rms_deg": math.degrees(math.sqrt(r_ms)),
        "pitch_rms_deg": math.degrees(math.sqrt(p_ms)),
        "tilt_rms_deg": math.degrees(math.sqrt(r_ms + p_ms)),
        "fell": bool(walker.fallen),
        "fall_time": fall_time,
        "distance_m": dist,
        "displacement_m": float(math.hypot(x[-1] - x[0], y[-1] - y[0])),
        **energy,
        "foot_slip": slip,
        "controller_hz": 1.0 / walker.dt,
        "physics_dt": float(walker.world.timestep),
        "startup_s": startup_s,
    }


def _mean(col: np.ndarray) -> float | None:
    """Mean of the finite entries, None when there is none."""
    return float(np.nanmean(col)) if np.isfinite(col).any() else None


def _energetics(
    walker: Walker, sel: np.ndarray, dur: float, weight_distance: float | None
) -> dict[str, Any]:
    """The energy metrics (:class:`WalkResult`) over the rows ``sel``; ``weight_distance`` (N·m)
    divides the energies into costs of transport (None: not moving far enough)."""
    n = walker.log.n
    mech = _mean(walker.energy.column("mech_power", n)[sel])
    elec = _mean(walker.energy.column("elec_power", n)[sel])

    def cot(power: float | None) -> float | None:
        return power * dur / weight_distance if power is not None and weight_distance else None

    out: dict[str, Any] = {
        "mech_power_w": mech,
        "cost_of_transport": cot(mech),
        "electrical_power_w": elec,
        "electrical_cot": cot(elec),
        "abs_actuator_power_w": _mean(walker.log.column("power")[sel]),
    }
    kinds = [_mean(walker.energy.column(f"sat_{k}", n)[sel]) for k in JOINT_KINDS]
    known = [k for k in kinds if k is not None]
    out["saturation"] = float(np.mean(known)) if len(known) == len(kinds) else None
    for k, v in zip(JOINT_KINDS, kinds, strict=True):
        out[f"saturation_{k}"] = v
    return out
