"""What a tuning study searches and measures: parameter ranges, objectives, the evaluation set.

* A parameter is a dotted field of :class:`~quadgsl.control.config.ControllerConfig`
  (``gait.period``) or of :class:`~quadgsl.sim.mission.MissionConfig` under ``mission.``
  (``mission.speed``; the tunable ones and their ranges are :data:`MISSION_PARAMS`). Its search
  range is the declared one unless given: ``NAME=LO:HI`` (inside the declared range) or
  ``NAME=LO:HI:log`` (log-uniform sampling, LO > 0). Bools are not tunable.
* An objective is a walk metric of :data:`WALK_OBJECTIVES` (means over every walk of a trial) or a
  mission outcome of :data:`MISSION_OBJECTIVES`; one objective gives a best trial, several a
  Pareto front. Walk and mission objectives do not mix in one study.
* :class:`TuneSpec` holds the space, the objectives and what each trial runs (terrain, commands,
  seeds and length for walks; scenarios, starts, policy and seeds for missions); its
  :meth:`TuneSpec.to_json` is stored in the study, and a command whose spec differs is refused.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

from quadgsl import QuadgslError
from quadgsl.control.config import ControllerConfig
from quadgsl.control.controller import check_command
from quadgsl.experiments.sweep import TERRAINS, parse_command
from quadgsl.sim.mission import MissionConfig, prepare_mission

__all__ = [
    "MISSION_OBJECTIVES",
    "MISSION_PARAMS",
    "SPEC_ATTR",
    "SPEC_VERSION",
    "WALK_OBJECTIVES",
    "ParamRange",
    "TuneSpec",
    "parse_param",
    "parse_seeds",
    "spec_of",
]

#: Version of the spec stored in a study (its ``quadgsl_tune`` user attribute).
SPEC_VERSION = 1

#: Study user attribute holding the spec (:meth:`TuneSpec.to_json`).
SPEC_ATTR = "quadgsl_tune"

#: Walk objectives: ``name: (direction, description)``; each is the mean over a trial's walks of
#: the :func:`quadgsl.sim.walk.run_walk` metric of that name (a walk that does not define it,
#: e.g. cost of transport when turning on the spot, is left out of the mean).
WALK_OBJECTIVES: dict[str, tuple[str, str]] = {
    "tracking_error": ("minimize", "|achieved - commanded| / |commanded| velocity"),
    "tilt_rms_deg": ("minimize", "RMS trunk tilt, sqrt(roll^2 + pitch^2) (deg)"),
    "roll_rms_deg": ("minimize", "RMS trunk roll (deg)"),
    "pitch_rms_deg": ("minimize", "RMS trunk pitch (deg)"),
    "cost_of_transport": ("minimize", "mechanical cost of transport E / (m g d)"),
    "mech_power_w": ("minimize", "mean positive net joint power sum max(0, tau omega) (W)"),
    "foot_slip": ("minimize", "mean slip speed of the feet in contact (m/s)"),
}

#: Mission objectives over a trial's missions (every scenario x start x seed).
MISSION_OBJECTIVES: dict[str, tuple[str, str]] = {
    "success": ("maximize", "fraction of missions that found the source"),
    "overhead": ("minimize", "mean overhead rate (path / shortest) of the successful missions"),
    "mission_seconds": ("minimize", "mean simulated time of the successful missions (s)"),
}

#: Tunable MissionConfig fields and their search ranges (m, s, m/s, 1/s, rad, rad/s).
MISSION_PARAMS: dict[str, tuple[type, float, float]] = {
    "speed": (float, 0.05, 0.25),
    "max_l1_speed": (float, 0.05, 0.3),
    "position_gain": (float, 0.2, 5.0),
    "min_speed": (float, 0.0, 0.1),
    "yaw_gain": (float, 0.0, 3.0),
    "max_yaw_rate": (float, 0.05, 1.0),
    "yaw_pause": (float, 0.05, 1.0),
    "arrive_tolerance": (float, 0.02, 0.15),
    "dwell_s": (float, 0.0, 3.0),
    "reading_radius": (float, 0.05, 0.25),
    "settle_s": (float, 0.0, 3.0),
    "max_steps": (int, 1, 2000),
}


@dataclasses.dataclass(frozen=True)
class ParamRange:
    """One searched parameter: ``name`` (dotted), ``type_name`` (float | int), ``[lo, hi]`` and
    ``log`` (log-uniform sampling)."""

    name: str
    type_name: str
    lo: float
    hi: float
    log: bool = False

    @property
    def is_mission(self) -> bool:
        return self.name.startswith("mission.")

    def to_json(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _declared(name: str, where: str) -> tuple[type, float, float]:
    """``(type, lo, hi)`` declared for ``name``; QuadgslError for an unknown or non-numeric one."""
    if name.startswith("mission."):
        key = name.partition(".")[2]
        if key not in MISSION_PARAMS:
            raise QuadgslError(
                f"{where}: unknown mission parameter {name!r}; tunable: "
                f"{', '.join('mission.' + k for k in MISSION_PARAMS)}"
            )
        return MISSION_PARAMS[key]
    table = {n: (t, r) for n, t, r, _ in ControllerConfig.field_names()}
    if name not in table:
        raise QuadgslError(
            f"{where}: unknown parameter {name!r}; valid: {', '.join(table)} "
            f"or mission.NAME ({', '.join(MISSION_PARAMS)})"
        )
    typ, (lo, hi) = table[name]
    if typ is bool or lo is None or hi is None:
        raise QuadgslError(f"{where}: {name} is not a numeric parameter with a declared range")
    return typ, float(lo), float(hi)


def _number(text: str, typ: type, where: str) -> float:
    try:
        value = float(text) if typ is float else int(text)
    except ValueError:
        raise QuadgslError(f"{where}: {text.strip()!r} is not a {typ.__name__}") from None
    if not math.isfinite(value):
        raise QuadgslError(f"{where}: {text.strip()!r} is not finite")
    return value


def parse_param(text: str) -> ParamRange:
    """``NAME``, ``NAME=LO:HI`` or ``NAME=LO:HI:log`` → a range-checked :class:`ParamRange`."""
    where = f"--params {text!r}"
    name, sep, rhs = (s.strip() for s in text.partition("="))
    typ, dlo, dhi = _declared(name, where)
    lo, hi, log = dlo, dhi, False
    if sep:
        parts = [p.strip() for p in rhs.split(":")]
        if len(parts) == 3 and parts[2] == "log":
            log = True
            parts = parts[:2]
        if len(parts) != 2:
            raise QuadgslError(f"{where}: expected NAME, NAME=LO:HI or NAME=LO:HI:log")
        lo, hi = (_number(p, typ, where) for p in parts)
        if not lo < hi:
            raise QuadgslError(f"{where}: LO must be < HI")
        if lo < dlo or hi > dhi:
            raise QuadgslError(
                f"{where}: range [{lo:g}, {hi:g}] is outside {name}'s declared [{dlo:g}, {dhi:g}]"
            )
    if log and lo <= 0:
        raise QuadgslError(f"{where}: a log range needs LO > 0")
    if not lo < hi:
        raise QuadgslError(f"{where}: {name}'s declared range [{lo:g}, {hi:g}] is a single value")
    return ParamRange(name, typ.__name__, lo, hi, log)


def parse_seeds(text: str) -> tuple[int, ...]:
    """``"0-2"`` → ``(0, 1, 2)``; ``"0,5,7"`` → ``(0, 5, 7)``; ``"3"`` → ``(3,)``."""
    where = f"--seeds {text!r}"
    try:
        if "-" in text and "," not in text:
            a, b = (int(p) for p in text.split("-"))
            seeds = tuple(range(a, b + 1))
        else:
            seeds = tuple(int(p) for p in text.split(","))
    except ValueError:
        raise QuadgslError(f"{where}: expected A-B or a comma list of seeds") from None
    if not seeds or min(seeds) < 0 or len(set(seeds)) != len(seeds):
        raise QuadgslError(f"{where}: seeds must be distinct non-negative integers")
    return seeds


def _parse_fixed(text: str) -> tuple[str, Any]:
    """``NAME=VALUE`` of ``--fixed``: a controller or mission parameter held for every trial."""
    where = f"--fixed {text!r}"
    name, sep, rhs = (s.strip() for s in text.partition("="))
    if not sep or not rhs:
        raise QuadgslError(f"{where}: expected NAME=VALUE")
    typ, lo, hi = _declared(name, where)
    value = _number(rhs, typ, where)
    if not lo <= value <= hi:
        raise QuadgslError(f"{where}: {value:g} is outside {name}'s range [{lo:g}, {hi:g}]")
    return name, value


@dataclasses.dataclass(frozen=True)
class TuneSpec:
    """A study's search space and evaluation (see the module docstring).

    fixed: ``((name, value), ...)`` held for every trial; seeds: run seeds, the same (and so the
    same terrains and starts) for every trial; prune_tracking: a trial whose mean tracking error
    over its first seed's walks exceeds it stops early (pruned); bump_height: peak bump height (m)
    of rough ground (None: the terrain default)."""

    params: tuple[ParamRange, ...]
    objectives: tuple[str, ...]
    fixed: tuple[tuple[str, Any], ...] = ()
    terrain: str = "rough"
    commands: tuple[tuple[float, float, float], ...] = ((0.2, 0.0, 0.0),)
    seeds: tuple[int, ...] = (0,)
    seconds: float = 10.0
    prune_tracking: float = 0.5
    bump_height: float | None = None
    scenarios: tuple[str, ...] = ()
    starts: tuple[str, ...] = ()
    policy: str = "dqn"

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    @property
    def is_mission(self) -> bool:
        return self.objectives[0] in MISSION_OBJECTIVES

    @property
    def directions(self) -> list[str]:
        table = MISSION_OBJECTIVES if self.is_mission else WALK_OBJECTIVES
        return [table[o][0] for o in self.objectives]

    def __post_init__(self) -> None:
        if not self.params:
            raise QuadgslError("--params: give at least one parameter to tune")
        names = [p.name for p in self.params] + [n for n, _ in self.fixed]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise QuadgslError(f"parameter given twice (--params/--fixed): {twice[0]}")
        self._check_objectives()
        if not self.seeds:
            raise QuadgslError("--seeds: at least one seed")
        if not (self.seconds > 0 and math.isfinite(self.seconds)):
            raise QuadgslError(f"--seconds must be positive, got {self.seconds!r}")
        if not self.prune_tracking > 0:
            raise QuadgslError(f"--prune-tracking must be positive, got {self.prune_tracking!r}")
        if self.is_mission:
            if not self.scenarios or not self.starts:
                raise QuadgslError("mission objectives need --scenarios and --starts")
        else:
            mission = [n for n in names if n.startswith("mission.")]
            if mission:
                raise QuadgslError(
                    f"{mission[0]} is a mission parameter: tune it with a mission objective "
                    f"({', '.join(MISSION_OBJECTIVES)})"
                )
            if self.terrain not in TERRAINS:
                raise QuadgslError(f"--terrain {self.terrain!r}: choose {'|'.join(TERRAINS)}")
            if "cost_of_transport" in self.objectives and not any(
                math.hypot(c[0], c[1]) > 0 for c in self.commands
            ):
                raise QuadgslError(
                    "objective cost_of_transport needs a --command that walks (vx or vy != 0)"
                )

    def _check_objectives(self) -> None:
        if not self.objectives:
            raise QuadgslError("--objective: give at least one objective")
        for o in self.objectives:
            if o not in WALK_OBJECTIVES and o not in MISSION_OBJECTIVES:
                raise QuadgslError(
                    f"--objective {o!r}: unknown; walk objectives: {', '.join(WALK_OBJECTIVES)}; "
                    f"mission objectives: {', '.join(MISSION_OBJECTIVES)}"
                )
        kinds = {o in MISSION_OBJECTIVES for o in self.objectives}
        if len(kinds) > 1:
            raise QuadgslError("--objective: walk and mission objectives cannot be mixed")
        if len(set(self.objectives)) != len(self.objectives):
            raise QuadgslError("--objective: an objective is given twice")

    def controller_values(self, sampled: dict[str, Any]) -> dict[str, Any]:
        """The controller overrides of a trial: the fixed ones and the sampled ones."""
        merged = {**dict(self.fixed), **sampled}
        return {n: v for n, v in merged.items() if not n.startswith("mission.")}

    def mission_config(self, sampled: dict[str, Any]) -> MissionConfig:
        """The :class:`MissionConfig` of a trial: defaults, then the fixed and sampled values."""
        merged = {**dict(self.fixed), **sampled}
        values = {n.partition(".")[2]: v for n, v in merged.items() if n.startswith("mission.")}
        return dataclasses.replace(MissionConfig(), **values)

    def default_point(self) -> dict[str, Any]:
        """The tuned parameters at their shipped defaults (``--fixed`` values applied), each
        clipped into its search range."""
        config = ControllerConfig().with_values(self.controller_values({}))
        mission = self.mission_config({})
        out: dict[str, Any] = {}
        for p in self.params:
            key = p.name.partition(".")[2]
            value = getattr(mission, key) if p.is_mission else config.get(p.name)
            out[p.name] = min(max(value, type(value)(p.lo)), type(value)(p.hi))
        return out

    def validate(self) -> None:
        """Check the fixed values and the walking commands against the controller (defaults with
        the fixed values), or prepare every mission (scenario, start, policy), before anything is
        written."""
        try:
            config = ControllerConfig().with_values(self.controller_values({}))
        except QuadgslError as exc:
            raise QuadgslError(f"--fixed: {exc}") from None
        if self.is_mission:
            cfg = self.mission_config({})
            for scenario in self.scenarios:  # a bad scenario, start or policy fails here
                for start in self.starts:
                    prepare_mission(scenario, self.policy, start, cfg)
        else:
            for c in self.commands:
                try:
                    check_command(c, config)
                except QuadgslError as exc:
                    raise QuadgslError(f"--command {c}: {exc}") from None

    def to_json(self) -> dict[str, Any]:
        """The stored identity of a study (see :func:`quadgsl.experiments.tune.open_study`)."""
        d: dict[str, Any] = {
            "version": SPEC_VERSION,
            "params": [p.to_json() for p in self.params],
            "objectives": list(self.objectives),
            "fixed": [[n, v] for n, v in self.fixed],
            "seeds": list(self.seeds),
            "prune_tracking": self.prune_tracking,
        }
        if self.is_mission:
            d.update(scenarios=list(self.scenarios), starts=list(self.starts), policy=self.policy)
        else:
            d.update(
                terrain=self.terrain,
                commands=[list(c) for c in self.commands],
                seconds=self.seconds,
                bump_height=self.bump_height,
            )
        return d

    @classmethod
    def from_args(
        cls,
        params: Sequence[str],
        objectives: Sequence[str],
        commands: Sequence[str] = (),
        seeds: str = "0",
        fixed: Sequence[str] = (),
        **kwargs: Any,
    ) -> TuneSpec:
        """Build from command-line texts (``--params``, ``--objective``, ``--command``,
        ``--seeds``, ``--fixed``); other fields as keyword arguments."""
        cmds = tuple(parse_command(c) for c in commands) or ((0.2, 0.0, 0.0),)
        return cls(
            params=tuple(parse_param(p) for p in params),
            objectives=tuple(objectives),
            fixed=tuple(_parse_fixed(f) for f in fixed),
            commands=cmds,
            seeds=parse_seeds(seeds),
            **kwargs,
        )


def spec_of(study: Any) -> dict[str, Any]:
    """The spec stored in a quadgsl study (an ``optuna.Study``), as :meth:`TuneSpec.to_json`."""
    return dict(study.user_attrs[SPEC_ATTR])
