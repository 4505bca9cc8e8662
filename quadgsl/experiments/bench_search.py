"""``quadgsl bench search``: every policy on the same planned trials of a suite, at one budget.

A suite names scenarios, how each scenario's starts are chosen, the seeds and the trials per
scenario and seed (:class:`BenchSuite`; built in: ``classic`` = test_00..03, ``lab``; or a TOML
file, format in ``docs/benchmark.md``). Any object with the attributes ``scenarios``, ``starts``,
``seeds`` and ``trials`` is accepted as a suite (:func:`as_bench_suite`).

Trials: for each seed, one ``numpy.random.default_rng(seed)`` walks the scenarios in order and
draws, per scenario, ``trials`` start picks and then ``trials`` field start times (uniform in the
looped stationary part), exactly as :func:`quadgsl.search.evaluate.plan_trials` does, so that a
suite with ``random`` starts plans the same trials as ``quadgsl eval --seed S --trials N``. The
start of trial ``k``: ``random`` → a uniform free start cell (not at or next to the source,
reachable); ``random:N`` → one of ``N`` start cells drawn first with the same generator (trial
``k`` takes cell ``k mod N``); a list of named starts of the scenario file → name ``k mod len``.

Every policy runs the grid environment once on the whole plan with the largest decision budget
(:data:`MAX_BUDGET`, the paper's 450); success within a smaller budget ``B`` is derived from the
decision count at success (a trial is successful within ``B`` when it succeeded after at most
``B`` decisions): the environment's episode is the same up to decision ``B`` whatever the limit.
Sensing: ``ideal`` only (the field value and wind at the cell, as ``quadgsl eval``).
"""

from __future__ import annotations

import time
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl import FIELDS, SCENARIOS, QuadgslError
from quadgsl.scenario import load_scenario
from quadgsl.scenario.suites import SUITES, Suite, load_suite
from quadgsl.search.astar import astar, goal_cells
from quadgsl.search.env import EnvConfig
from quadgsl.search.evaluate import Trial, run_trials
from quadgsl.search.maps import GridMaps, load_maps
from quadgsl.search.obs import ObsConfig
from quadgsl.search.policies import BatchPolicyType, make_batch_policy
from quadgsl.search.sensing import check_sensing, resolve_sensing, sensing_height

#: the decision budgets the benchmark reports success at; the largest is the episode limit.
BUDGETS: tuple[int, ...] = (50, 100, 150, 300, 450)
MAX_BUDGET = max(BUDGETS)
#: the policies ``quadgsl bench search`` runs when no ``--policy`` is given.
DEFAULT_POLICIES: tuple[str, ...] = (
    "dqn",
    "dqn-blind",
    "coverage",
    "infotaxis",
    "surge-cast",
    "gradient",
    "random",
)
#: the keys a suite TOML file may hold.
SUITE_KEYS = ("name", "scenarios", "starts", "seeds", "trials")

#: a grid cell ``(iy, ix)``.
Cell = tuple[int, int]
#: per-scenario starts: ``"random"``, ``"random:N"`` or named starts of the scenario file.
StartsSpec = str | tuple[str, ...]


@dataclass(frozen=True)
class BenchSuite:
    """What a benchmark runs (module docstring)."""

    #: the suite's name in reports.
    name: str
    #: scenario specs as ``quadgsl eval --scenarios`` takes them.
    scenarios: tuple[str, ...]
    #: per scenario: ``"random"``, ``"random:N"`` or a tuple of named starts; missing → random.
    starts: Mapping[str, StartsSpec] = field(default_factory=dict)
    #: each seed plans its own trials.
    seeds: tuple[int, ...] = (0,)
    #: trials per scenario and seed.
    trials: int = 100

    def starts_of(self, scenario: str) -> StartsSpec:
        """The starts spec of ``scenario`` (``"random"`` when the suite names none)."""
        return self.starts.get(scenario, "random")


#: the built-in suites: ``classic`` (the paper's held-out maps, all from one generator) and
#: ``lab`` (the lab scenario from its named starts).
BUILTIN_SUITES: dict[str, BenchSuite] = {
    "classic": BenchSuite("classic", ("test_00", "test_01", "test_02", "test_03"), trials=100),
    "lab": BenchSuite("lab", ("lab",), starts={"lab": "named"}, seeds=(0, 1, 2), trials=20),
}


def _check_starts(value: Any, where: str) -> StartsSpec:
    if isinstance(value, str):
        if value in ("random", "named"):
            return value
        kind, _, n = value.partition(":")
        if kind == "random" and n.isdigit() and int(n) >= 1:
            return value
        raise QuadgslError(f"{where}: starts {value!r}; expected random, random:N, named or a list")
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, str) for v in value):
        return tuple(value)
    raise QuadgslError(f"{where}: starts {value!r}; expected random, random:N, named or a list")


def as_bench_suite(obj: Any, name: str | None = None) -> BenchSuite:
    """A :class:`BenchSuite` from any object with ``scenarios``, ``starts`` (a mapping scenario →
    spec, or one spec for every scenario), ``seeds`` and ``trials``; bad values raise
    QuadgslError naming the field."""
    if isinstance(obj, BenchSuite):
        return obj
    label = str(name or getattr(obj, "name", "suite"))
    scenarios = tuple(str(s) for s in getattr(obj, "scenarios", ()) or ())
    if not scenarios:
        raise QuadgslError(f"suite {label}: field 'scenarios' is empty or missing")
    raw = getattr(obj, "starts", None) or {}
    if not isinstance(raw, Mapping):
        raw = dict.fromkeys(scenarios, raw)
    unknown = sorted(set(raw) - set(scenarios))
    if unknown:
        raise QuadgslError(f"suite {label}: 'starts' names scenarios not in the suite: {unknown}")
    starts = {s: _check_starts(v, f"suite {label}, starts of {s}") for s, v in raw.items()}
    seeds = tuple(getattr(obj, "seeds", (0,)) or (0,))
    if not all(isinstance(x, int) and not isinstance(x, bool) and x >= 0 for x in seeds):
        raise QuadgslError(f"suite {label}: field 'seeds' must be non-negative integers: {seeds}")
    trials = getattr(obj, "trials", 100)
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise QuadgslError(f"suite {label}: field 'trials' must be an integer >= 1: {trials!r}")
    return BenchSuite(label, scenarios, starts, tuple(int(x) for x in seeds), int(trials))


def read_suite_file(path: Path) -> BenchSuite:
    """A suite TOML file (``docs/benchmark.md``): ``scenarios``, optional ``name``, ``starts``,
    ``seeds``, ``trials``."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise QuadgslError(f"suite file {path}: {exc}") from None
    extra = sorted(set(data) - set(SUITE_KEYS))
    if extra:
        raise QuadgslError(f"suite file {path}: unknown keys {extra}; expected {SUITE_KEYS}")
    ns = dict(data)
    ns.setdefault("name", path.stem)
    return as_bench_suite(_Namespace(ns), str(ns["name"]))


class _Namespace:
    def __init__(self, values: Mapping[str, Any]) -> None:
        self.__dict__.update(values)


def from_suite(suite: Suite) -> BenchSuite:
    """The :class:`BenchSuite` of a committed suite (:func:`quadgsl.scenario.suites.load_suite`):
    ``random:N`` starts become N random starts per scenario and seed (drawn as ``quadgsl eval``
    draws them, from the trial seed); named starts are played from each seed."""
    if suite.random_starts:
        starts: dict[str, StartsSpec] = dict.fromkeys(suite.scenario_names, "random")
        trials = suite.random_starts
    else:
        starts = dict.fromkeys(suite.scenario_names, tuple(suite.starts))
        trials = len(suite.starts)
    return BenchSuite(suite.name, tuple(suite.scenario_names), starts, tuple(suite.seeds), trials)


def resolve_suite(spec: str | None, scenarios: Sequence[str] | None = None) -> BenchSuite:
    """The suite of ``--suite NAME|FILE.toml`` or of ``--scenarios A B`` (random starts)."""
    if scenarios:
        if spec:
            raise QuadgslError("give --suite or --scenarios, not both")
        return BenchSuite("scenarios", tuple(scenarios))
    if not spec:
        raise QuadgslError("give --suite NAME|FILE.toml or --scenarios A B")
    if (SUITES / f"{spec}.toml").is_file():  # a committed suite (suites/NAME.toml)
        return from_suite(load_suite(spec))
    if spec in BUILTIN_SUITES:
        return BUILTIN_SUITES[spec]
    path = Path(spec)
    if path.suffix == ".toml":
        if not path.is_file():
            raise QuadgslError(f"suite file {path} does not exist")
        return read_suite_file(path)
    known = sorted({p.stem for p in SUITES.glob("*.toml")} | set(BUILTIN_SUITES))
    raise QuadgslError(f"unknown suite {spec!r}; expected {' | '.join(known)} | FILE.toml")


def check_scenario(spec: str) -> None:
    """Raise QuadgslError unless ``spec`` names a shipped scenario/field, an existing field or
    scenario file, or ``synthetic:KIND`` (cheap: nothing is loaded)."""
    if spec.startswith("synthetic:"):
        return
    p = Path(spec)
    if p.suffix in (".npz", ".h5", ".toml"):
        if not p.is_file():
            raise QuadgslError(f"scenario file {p} does not exist")
        return
    if (FIELDS / f"{spec}.npz").exists() or (SCENARIOS / f"{spec}.toml").exists():
        return
    raise QuadgslError(f"scenario {spec!r} is neither a shipped scenario nor an existing file")


def named_start_cells(scenario: str, names: StartsSpec, cell: float) -> list[tuple[str, Cell]]:
    """``(name, (iy, ix))`` of the scenario file's named starts (``"named"`` = all of them)."""
    scen = load_scenario(scenario)
    table = dict(scen.starts)
    wanted = list(table) if names == "named" else list(names)
    if not wanted:
        raise QuadgslError(f"scenario {scenario}: has no named starts")
    missing = [n for n in wanted if n not in table]
    if missing:
        raise QuadgslError(
            f"scenario {scenario}: no start named {missing}; it has {sorted(table) or 'none'}"
        )
    return [(n, (int(table[n][1] // cell), int(table[n][0] // cell))) for n in wanted]


@dataclass(frozen=True)
class PlannedTrial:
    """A planned trial and what identifies it: the seed and the start's label."""

    trial: Trial
    seed: int
    start_label: str


def check_suite(suite: BenchSuite) -> None:
    """Every scenario exists and every named start resolves (before any work)."""
    for s in suite.scenarios:
        check_scenario(s)
        spec = suite.starts_of(s)
        if spec == "named" or isinstance(spec, tuple):
            named_start_cells(s, spec, 1.0)


def plan_bench(suite: BenchSuite, maps: Sequence[GridMaps]) -> list[PlannedTrial]:
    """The suite's trials (module docstring), in seed, scenario, trial order."""
    out: list[PlannedTrial] = []
    for seed in suite.seeds:
        rng = np.random.default_rng(seed)
        for spec, m in zip(suite.scenarios, maps):
            out.extend(_plan_scenario(m, spec, suite.starts_of(spec), suite.trials, rng, seed))
    return out


def _plan_scenario(
    m: GridMaps, spec: str, starts: StartsSpec, trials: int, rng: np.random.Generator, seed: int
) -> list[PlannedTrial]:
    free = m.free_starts()
    if starts == "random":
        cells = [(int(a), int(b)) for a, b in free[rng.integers(0, len(free), size=trials)]]
        labels = ["random"] * trials
    elif isinstance(starts, str) and starts.startswith("random:"):
        n = int(starts.split(":", 1)[1])
        pool = [(int(a), int(b)) for a, b in free[rng.integers(0, len(free), size=n)]]
        cells = [pool[k % n] for k in range(trials)]
        labels = [f"random{k % n}" for k in range(trials)]
    else:
        named = named_start_cells(spec, starts, m.cell)
        for name, c in named:
            ok = 0 <= c[0] < m.shape[0] and 0 <= c[1] < m.shape[1] and not m.occupancy[c]
            if not ok or max(abs(c[0] - m.source_cell[0]), abs(c[1] - m.source_cell[1])) <= 1:
                raise QuadgslError(f"scenario {spec}: start {name} is blocked or at the source")
        cells = [named[k % len(named)][1] for k in range(trials)]
        labels = [named[k % len(named)][0] for k in range(trials)]
    first, count = m.loop_frames
    t0 = m.times[first] + rng.random(trials) * count * m.frame_dt
    wind = m.mean_wind()
    goals = goal_cells(m.occupancy, m.source_cell)
    sy, sx = m.source_cell
    out = []
    for (iy, ix), t, label in zip(cells, t0, labels):
        upwind = float((ix - sx) * wind[0] + (iy - sy) * wind[1]) < 0
        trial = Trial(m.name, (iy, ix), float(t), upwind, astar(m.occupancy, (iy, ix), goals))
        out.append(PlannedTrial(trial, seed, label))
    return out


@dataclass
class BenchRun:
    """The outcome of a benchmark: the suite, its plan, and per policy spec the trials (in plan
    order) and the wall time (s)."""

    suite: BenchSuite
    sensing: str
    plan: list[PlannedTrial]
    cell: float
    trials: dict[str, list[Trial]] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)


def resolve_policies(specs: Sequence[str], seed: int = 0) -> dict[str, BatchPolicyType]:
    """The batched policy of each spec (a spec that does not resolve raises QuadgslError)."""
    if len(set(specs)) != len(specs):
        raise QuadgslError(f"--policy lists a spec twice: {list(specs)}")
    return {s: make_batch_policy(s, seed=seed) for s in specs}


def run_bench(
    suite: BenchSuite,
    specs: Sequence[str],
    sensing: str | None = None,
    progress: bool = False,
    load: Callable[..., GridMaps] = load_maps,
) -> BenchRun:
    """Check everything, then run every policy on the suite's plan (module docstring) with one
    sensing mode (``sensing``, or the policies' own: :func:`quadgsl.search.sensing.resolve_sensing`;
    maps sampled at its height)."""
    if sensing is not None:
        check_sensing(sensing, "sensing mode")
    check_suite(suite)
    policies = resolve_policies(specs, seed=suite.seeds[0])
    mode = resolve_sensing(sensing, policies)
    z = sensing_height(mode)
    maps = [load(s) if z is None else load(s, z=z) for s in suite.scenarios]
    plan = plan_bench(suite, maps)
    trials = [p.trial for p in plan]
    run = BenchRun(suite, mode, plan, maps[0].cell)
    for spec, pol in policies.items():
        base = getattr(pol, "env_cfg", None) or EnvConfig()
        env_cfg = replace(base, max_steps=MAX_BUDGET, sensing=mode)
        obs_cfg = getattr(pol, "obs_cfg", None) or ObsConfig()
        t0 = time.perf_counter()
        run.trials[spec] = run_trials(pol, maps, trials, env_cfg, obs_cfg, progress=progress)
        run.seconds[spec] = time.perf_counter() - t0
    return run
