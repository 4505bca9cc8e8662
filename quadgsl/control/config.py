"""The controller's parameters: ONE typed, frozen, validated configuration.

``ControllerConfig`` nests one frozen dataclass per layer (gait timing and swing height, stance,
Raibert step placement, body PID, joint/IK, command limits, loop rate). Every field is declared
with :func:`~quadgsl.control.params.param`, which records a one-line reason/description and the
valid range; the range is checked on construction, so an invalid config cannot exist.

Two functions are the stable API used by the parameter sweep:

* ``config.with_values({"gait.swing_height": 0.05, ...})`` -> a new validated copy; an unknown
  name raises :class:`quadgsl.QuadgslError` listing the valid names; a wrong type or a value out of
  range raises a clear :class:`QuadgslError` too. String values (e.g. from a command line) are
  parsed to the field's type.
* ``ControllerConfig.field_names()`` -> ``[(dotted_name, type, (lo, hi), default), ...]``.

Units are SI (m, s, rad, rad/s). Frames: body/trunk frame x forward, y left, z up.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from quadgsl import QuadgslError
from quadgsl.control.params import Section, coerce_value, field_type, param

#: the former private name of :func:`quadgsl.control.params.coerce_value` (the sweep imports it).
_coerce = coerce_value

__all__ = [
    "BodyPIDConfig",
    "CommandLimits",
    "ControllerConfig",
    "GaitConfig",
    "JointConfig",
    "LoopConfig",
    "RaibertConfig",
    "StanceConfig",
    "param",
]


@dataclass(frozen=True)
class GaitConfig(Section):
    """Trot timing and the standing pose."""

    _prefix = "gait"
    period: float = param(
        0.50,
        0.15,
        1.0,
        "full gait cycle (s); 0.5 s = 0.25 s swing at duty 0.5 (CHAMP 0.25+0.25 s): the servos "
        "(no-load speed 6.5 rad/s) follow that swing with 6 % of samples at the torque limit at "
        "0.2 m/s (0.3 s: 42 %); a 0.2 m/s trot needs 2.5 cm half-strides",
    )
    duty: float = param(
        0.5,
        0.5,
        0.8,
        "stance fraction of the cycle; 0.5 = a pure trot (two feet always on the ground)",
    )
    swing_height: float = param(
        0.03,
        0.0,
        0.08,
        "swing apex above the stance line (m); 3 cm = the default bump height, walked without a "
        "fall on rough ground; 4 cm lifts the knee saturation at 0.2 m/s from 13 % to 19 %",
    )
    body_height: float = param(
        0.17,
        0.12,
        0.225,
        "nominal foot depth below the hip axis (m); 0.17 m leaves knee bend (hip ~0.8, knee "
        "~-1.5 rad) for bumps and for the body PID to extend the legs",
    )
    foot_x_offset: float = param(
        0.0,
        -0.05,
        0.05,
        "foot reference point forward of the hip (m); 0 = feet under the hips (CoM at the centre)",
    )
    foot_y_offset: float = param(
        0.05,
        0.0,
        0.1,
        "foot reference point outboard of the abduction axis (m); = the leg's 0.05 m lateral "
        "offset, so the abduction joint stays near 0 in the standing pose",
    )


@dataclass(frozen=True)
class StanceConfig(Section):
    """The sinusoidal stance x = L(1-2s), z = -depth*cos(pi x / 2L)."""

    _prefix = "stance"
    depth: float = param(
        0.004,
        0.0,
        0.02,
        "stance penetration depth delta (m); a few mm presses the foot into the ground so the "
        "position servos keep load on it (spot_mini_mini 3 mm)",
    )
    max_half_stride: float = param(
        0.06,
        0.01,
        0.1,
        "limit on the half stride L = |v| T_stance / 2 (m); keeps the foot inside the workspace",
    )


@dataclass(frozen=True)
class RaibertConfig(Section):
    """Step placement: touchdown offset = (T_stance/2) v + kv (v - v_des) (body frame)."""

    _prefix = "raibert"
    kv: float = param(
        0.03, 0.0, 0.3, "velocity feedback gain Kv (s): MIT Cheetah-Software uses 0.03"
    )
    max_offset: float = param(
        0.03,
        0.0,
        0.1,
        "clip of the feedback part of the offset per axis (m); guards against a bad estimate",
    )
    velocity_filter: float = param(
        0.05,
        0.0,
        1.0,
        "time constant of the first-order low-pass on the measured body velocity (s)",
    )
    speed_gain_ki: float = param(
        1.0,
        0.0,
        20.0,
        "integral gain (1/s) of the speed error (command − filtered estimate) added to the stance "
        "speed: compensates the systematic slip/push of the servo legs (0 = pure Raibert)",
    )
    speed_correction_limit: float = param(
        0.15, 0.0, 0.5, "limit of that integral correction on vx and vy (m/s)"
    )
    yaw_correction_limit: float = param(
        0.4, 0.0, 2.0, "limit of that integral correction on the yaw rate (rad/s)"
    )


@dataclass(frozen=True)
class BodyPIDConfig(Section):
    """Roll/pitch PID on the IMU attitude whose output rotates the foot reference points."""

    _prefix = "body"
    kp: float = param(
        1.0,
        0.0,
        5.0,
        "proportional gain (rad/rad): a correction equal to the tilt levels the trunk at once "
        "(on rough ground 0.6 leaves more tilt and 1.5 rolls the robot over walking forward)",
    )
    ki: float = param(
        3.0,
        0.0,
        50.0,
        "integral gain (1/s): holds the levelling correction on a slope; 6 makes the loop ring "
        "at ~1 Hz",
    )
    kd: float = param(
        0.1,
        0.0,
        1.0,
        "derivative gain (s) on the IMU gyro rate: damps the trot's 3 Hz rocking, the largest "
        "single reduction of roll/pitch RMS of all the gains (against 0.02)",
    )
    integral_limit: float = param(
        0.3, 0.0, 1.0, "anti-windup clamp of the integral term's contribution (rad)"
    )
    output_limit: float = param(
        0.3, 0.0, 0.6, "limit of the correction angle on each axis (rad), inside the leg workspace"
    )
    filter_tau: float = param(
        0.0,
        0.0,
        0.5,
        "time constant of the low-pass on the measured roll/pitch (s); 0 = off: a lag (0.1 s) "
        "makes the loop ring",
    )
    roll_scale: float = param(
        1.3,
        0.0,
        2.0,
        "multiplier of all three gains on the roll axis: with the partial horizontal rotation "
        "(horizontal_fraction) roll needs a little more gain; 1.3 lowers the worst lateral/turning "
        "roll RMS ratio (0.53 against 0.60 at 1.0; 1.6 makes pitch worse)",
    )
    pitch_scale: float = param(
        0.3,
        0.0,
        2.0,
        "multiplier of all three gains on the pitch axis: full pitch gains fight the trot's "
        "natural nose-up pitch at 0.2 m/s forward, halving the speed and rolling the robot over; "
        "0.3 keeps forward speed and still removes the slow pitch",
    )
    pitch_scale_still: float = param(
        1.2,
        0.0,
        3.0,
        "pitch gain multiplier (all three gains) at zero forward command (walking sideways, "
        "turning on the spot), blended linearly into pitch_scale as |vx command| grows to "
        "pitch_schedule_vx: the weak forward-walking 0.3 leaves lateral pitch RMS at 0.91x of the "
        "uncontrolled walk on one rough map; 1.2 (with the repetitive term) gives <= 0.55x on "
        "seeds 0-4 (1.0-1.5 all pass; stronger scaling worsens roll through the trot's diagonal "
        "support, 2.0 gives roll 1.08x)",
    )
    pitch_schedule_vx: float = param(
        0.05,
        0.001,
        1.0,
        "|forward command| (m/s, slew-limited) from which on the gains are the forward-walking "
        "ones (pitch_scale, no repetitive term); below the benchmark's 0.15-0.2 m/s, so forward "
        "and backward walking are unchanged",
    )
    repetitive_gain: float = param(
        0.2,
        0.0,
        1.0,
        "learning gain of the gait-phase-indexed repetitive feedforward on roll and pitch "
        "(fraction of the tilt error added to the table each gait cycle; 0 = off), active with "
        "the still weight of pitch_schedule_vx: it cancels the trot's periodic tilt (pitch at "
        "twice the gait frequency, 4 Hz at the 0.5 s period, that the PID leaves); 0.1-0.4 work "
        "alike",
    )
    repetitive_bins: int = param(
        30,
        4,
        200,
        "phase bins of that table over one gait period; 30 = one per 17 ms at the 0.5 s period",
    )
    repetitive_lead: float = param(
        0.12,
        0.0,
        0.2,
        "lead (s) between a feedforward correction and the tilt error it is learned from (servo "
        "and trunk lag); tuned on rough lateral walking: 0 and 0.15 worse, 0.06-0.12 good, 0.12 "
        "best for roll",
    )
    repetitive_forget: float = param(
        0.98,
        0.5,
        1.0,
        "factor applied to a table entry at each update (once per gait cycle; 1 = never forget): "
        "0.98 forgets the terrain's non-periodic part in ~50 cycles (25 s)",
    )
    repetitive_limit: float = param(
        0.05,
        0.0,
        0.3,
        "clamp of each feedforward table entry (rad); 0.05 rad (3 deg) is above the periodic tilt "
        "(~1 deg) and keeps a bad table harmless",
    )
    horizontal_fraction: float = param(
        0.3,
        0.0,
        1.0,
        "fraction of the horizontal part of the foot rotation applied (1 = the full rotation "
        "R p; 0 = vertical part only). The full rotation also slides all feet sideways by "
        "~0.17 m x roll, which at 0.2 m/s forward feeds a roll limit cycle that fells the robot "
        "on 2 of 6 maps; 0.3 keeps the levelling (tilt RMS 0.4-0.5x) without it",
    )


@dataclass(frozen=True)
class JointConfig(Section):
    """Joint layer: IK and servo targets."""

    _prefix = "joint"
    knee_min: float = param(
        -2.6, -3.1, -0.5, "most bent knee angle the IK may return (rad); the knee range is negative"
    )
    knee_max: float = param(-0.05, -0.5, 0.0, "straightest knee angle the IK may return (rad)")


@dataclass(frozen=True)
class CommandLimits(Section):
    """The gait's speed limits; a command outside them is refused (QuadgslError)."""

    _prefix = "limits"
    max_vx: float = param(
        0.25,
        0.0,
        1.0,
        "largest |forward speed| (m/s) the gait accepts: on rough ground 0.25 m/s forward tracks "
        "(ratio 1.02) but 0.3 and 0.35 saturate near 0.2-0.25 m/s (backward 0.35 still tracks)",
    )
    max_vy: float = param(
        0.2, 0.0, 1.0, "largest |lateral speed| (m/s); 0.2 tracks on rough ground"
    )
    max_wz: float = param(1.0, 0.0, 3.0, "largest |yaw rate| (rad/s); 1.0 tracks on rough ground")
    max_accel: float = param(
        0.5,
        0.01,
        10.0,
        "slew-rate limit of the linear command (m/s²): 0.2 m/s is reached in 0.4 s, a gentle start",
    )
    max_yaw_accel: float = param(
        2.0, 0.01, 50.0, "slew-rate limit of the yaw-rate command (rad/s²)"
    )


@dataclass(frozen=True)
class LoopConfig(Section):
    """Rates."""

    _prefix = "loop"
    rate_hz: float = param(
        100.0,
        50.0,
        500.0,
        "controller rate (Hz); 100 Hz = one control step per 5 physics steps of 2 ms: servo-class "
        "bandwidth and a small Python overhead per simulated second",
    )


_SECTIONS = {
    "gait": GaitConfig,
    "stance": StanceConfig,
    "raibert": RaibertConfig,
    "body": BodyPIDConfig,
    "joint": JointConfig,
    "limits": CommandLimits,
    "loop": LoopConfig,
}


@dataclass(frozen=True)
class ControllerConfig:
    """All controller parameters (one section per layer). Frozen; copies via :meth:`with_values`."""

    gait: GaitConfig = field(default_factory=GaitConfig)
    stance: StanceConfig = field(default_factory=StanceConfig)
    raibert: RaibertConfig = field(default_factory=RaibertConfig)
    body: BodyPIDConfig = field(default_factory=BodyPIDConfig)
    joint: JointConfig = field(default_factory=JointConfig)
    limits: CommandLimits = field(default_factory=CommandLimits)
    loop: LoopConfig = field(default_factory=LoopConfig)

    def __post_init__(self) -> None:
        for name, cls in _SECTIONS.items():
            if not isinstance(getattr(self, name), cls):
                raise QuadgslError(f"controller config section {name!r} must be a {cls.__name__}")
        # cross-field constraints
        if self.gait.swing_height >= self.gait.body_height - 0.05:
            raise QuadgslError(
                f"controller config gait.swing_height={self.gait.swing_height} must be < "
                f"gait.body_height - 0.05 = {self.gait.body_height - 0.05:.3f}"
            )
        if self.joint.knee_min >= self.joint.knee_max:
            raise QuadgslError("controller config joint.knee_min must be < joint.knee_max")

    # ---------------------------------------------------------------- derived quantities
    @property
    def dt(self) -> float:
        """Control period (s)."""
        return 1.0 / self.loop.rate_hz

    @property
    def t_stance(self) -> float:
        """Stance duration (s)."""
        return self.gait.period * self.gait.duty

    @property
    def t_swing(self) -> float:
        """Swing duration (s)."""
        return self.gait.period * (1.0 - self.gait.duty)

    # ---------------------------------------------------------------- the sweep API
    @classmethod
    def field_names(cls) -> list[tuple[str, type, tuple[float | None, float | None], Any]]:
        """Every tunable parameter: ``(dotted_name, type, (lo, hi), default)``, in declaration
        order. ``lo``/``hi`` may be None (unbounded); bools have range ``(None, None)``."""
        out = []
        for sec, scls in _SECTIONS.items():
            for f in dataclasses.fields(scls):
                out.append(
                    (f"{sec}.{f.name}", field_type(f), tuple(f.metadata["range"]), f.default)
                )
        return out

    @classmethod
    def describe(cls) -> dict[str, str]:
        """``{dotted_name: description}`` of every parameter."""
        return {
            f"{sec}.{f.name}": f.metadata.get("doc", "")
            for sec, scls in _SECTIONS.items()
            for f in dataclasses.fields(scls)
        }

    def get(self, name: str) -> Any:
        """The value of the dotted parameter ``name`` (e.g. ``"gait.period"``)."""
        sec, key = self._split(name)
        return getattr(getattr(self, sec), key)

    def to_dict(self) -> dict[str, Any]:
        """``{dotted_name: value}`` of every parameter (JSON-serialisable)."""
        return {n: self.get(n) for n, *_ in self.field_names()}

    def with_values(self, values: Mapping[str, Any]) -> ControllerConfig:
        """A validated copy with the dotted parameters in ``values`` replaced.

        Raises QuadgslError for an unknown name (listing the valid ones), a value of the wrong type
        or out of its range, or a violated cross-field constraint."""
        if not isinstance(values, Mapping):
            raise QuadgslError(
                f"controller config overrides must be a mapping, got {type(values).__name__}"
            )
        types = {n: t for n, t, _, _ in self.field_names()}
        per_section: dict[str, dict[str, Any]] = {}
        for name, raw in values.items():
            if name not in types:
                raise QuadgslError(
                    f"unknown controller parameter {name!r}; valid names: {', '.join(types)}"
                )
            sec, key = self._split(name)
            per_section.setdefault(sec, {})[key] = coerce_value(name, types[name], raw)
        kwargs = {
            sec: dataclasses.replace(getattr(self, sec), **changes)
            for sec, changes in per_section.items()
        }
        return dataclasses.replace(self, **kwargs)

    @staticmethod
    def _split(name: str) -> tuple[str, str]:
        sec, _, key = name.partition(".")
        if sec not in _SECTIONS or key not in {f.name for f in dataclasses.fields(_SECTIONS[sec])}:
            valid = ", ".join(n for n, *_ in ControllerConfig.field_names())
            raise QuadgslError(f"unknown controller parameter {name!r}; valid names: {valid}")
        return sec, key


def field_names() -> list[tuple[str, type, tuple[float | None, float | None], Any]]:
    """Module-level alias of :meth:`ControllerConfig.field_names`."""
    return ControllerConfig.field_names()


def with_values(
    values: Mapping[str, Any], base: ControllerConfig | None = None
) -> ControllerConfig:
    """Module-level helper: ``(base or ControllerConfig()).with_values(values)``."""
    return (base or ControllerConfig()).with_values(values)
