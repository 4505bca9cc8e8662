"""Full-stack walking speed (physics + controller + sensors + logs, no rendering) vs bare mj_step.

Walks the robot with the three-layer controller for --seconds of simulated time on each terrain and,
in the same run and on the same compiled model, times bare ``mujoco.mj_step`` with
``benchmarks/bench_physics.bare_step_speed``. Reports real-time factors (process CPU time, one
core; wall time alongside) and the ratio full/bare (target: full >= 50x real time on the rough
map with the legs' collision capsules, and the full stack >= 0.8 of its own walk's physics), with
and without the capsules in the same run (--leg-collisions), and
where a control period's CPU time goes (MuJoCo vs the Python controller/walker, a second pass).
The controller's compiled code is loaded (or, on a fresh checkout, compiled) in a warm-up period
before the clock starts. Last, ``Controller.step`` alone is timed compiled and as plain Python.

    python benchmarks/bench_fullstack.py --seconds 20 --json
    python benchmarks/bench_fullstack.py --seconds 20 --timestep 0.002,0.0025 --json  # more steps
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))


def full_stack_speed(
    world, seconds: float, start, command=(0.2, 0.0, 0.0), state: str = "estimated"
) -> dict:
    """Walk ``seconds`` from ``start`` with the full stack, timed (process CPU and wall), after one
    warm-up period (the first call loads or compiles the numba-compiled controller and log row:
    a one-off per process, not a per-period cost); then :func:`period_breakdown`. ``state``:
    what the controller reads (``estimated``: the state estimator, as walks and missions do)."""
    import numpy as np

    from quadgsl.control.config import ControllerConfig
    from quadgsl.sim.localization import make_estimator
    from quadgsl.sim.walk import Walker

    est = make_estimator(state, ControllerConfig().dt, np.random.default_rng(0), None)
    walker = Walker(world, log_capacity=int(seconds * 100) + 10, estimator=est)  # 100 Hz control
    walker.step(command)  # warm-up
    walker.reset(start)
    n = int(round(seconds / walker.dt))
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(n):
        walker.step(command)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim = n * walker.dt
    return {
        "sim_s": sim,
        "wall_s": wall,
        "realtime_factor": sim / wall,
        "cpu_realtime_factor": sim / cpu,
        "fell": walker.fallen,
        "control_period_s": walker.dt,
        **period_breakdown(walker, start, command, max(1, n // 2)),
    }


def clock_cost(clock, n: int = 20000) -> float:
    """CPU seconds one ``clock()`` call costs (median of 5 batches)."""
    costs = []
    for _ in range(5):
        t = clock()
        for _ in range(n):
            clock()
        costs.append((clock() - t) / n)
    return sorted(costs)[2]


def period_breakdown(walker, start, command, n: int) -> dict:
    """Where a control period's CPU time goes: a second pass of ``n`` periods from ``start`` (the
    first half of the timed walk again, bit for bit) times each whole period and, inside it, the
    walker's ``mj_step`` calls: ``physics_us_per_period`` (MuJoCo) and ``python_us_per_period``
    (controller, state reading, checks, log = period − physics), both from the same periods, with
    the timing calls' own cost (measured) taken out."""
    inner, spent = walker._mj_step, [0.0, 0]
    clock = time.process_time

    def timed(m, d, nstep=1):
        t = clock()
        inner(m, d, nstep)
        spent[0] += clock() - t
        spent[1] += 1

    walker.reset(start)
    walker._mj_step = timed
    total = 0.0
    try:
        for _ in range(n):
            t = clock()
            walker.step(command)
            total += clock() - t
    finally:
        walker._mj_step = inner
    tick = clock_cost(clock)
    physics = (spent[0] - spent[1] * tick) / n  # one clock() inside each timed interval
    python = (
        total - (2 * spent[1] + n) * tick
    ) / n - physics  # 2 inside each mj_step + 1 per period
    return {
        "physics_us_per_period": 1e6 * physics,
        "python_us_per_period": 1e6 * python,
        "clock_call_us": 1e6 * tick,
    }


def parse_timesteps(ap: argparse.ArgumentParser, text: str) -> list[float]:
    """Comma-separated physics steps (s), each validated by ``check_timestep`` (argparse error)."""
    from quadgsl import QuadgslError
    from quadgsl.robot.world import check_timestep

    try:
        return [check_timestep(v) for v in text.split(",") if v.strip()]
    except QuadgslError as exc:
        ap.error(str(exc))


def measure(kind: str, seconds: float, timestep: float | None, leg_collisions: bool = True) -> dict:
    """Full stack and bare mj_step on the 10 x 10 m ``kind`` map at ``timestep`` (None: default),
    with or without the legs' collision capsules."""
    from bench_physics import bare_step_speed

    from quadgsl.robot.params import RobotParams
    from quadgsl.robot.world import build_world
    from quadgsl.terrain.spec import TerrainSpec

    spec = TerrainSpec(size=(10.0, 10.0), kind=kind, seed=0)
    params = RobotParams(leg_collisions=leg_collisions)
    world = build_world(spec, start=(2.0, 5.0, 0.0), params=params, timestep=timestep)
    full = full_stack_speed(world, seconds, start=(2.0, 5.0, 0.0))
    world.reset((2.0, 5.0, 0.0))
    bare = bare_step_speed(world, seconds)
    return {
        "timestep": world.timestep,
        "leg_collisions": leg_collisions,
        "full_realtime_factor": full["cpu_realtime_factor"],
        "full_realtime_factor_wall": full["realtime_factor"],
        "bare_realtime_factor": bare["cpu_realtime_factor"],
        "bare_realtime_factor_wall": bare["realtime_factor"],
        "ratio": full["cpu_realtime_factor"] / bare["cpu_realtime_factor"],
        "fell": full["fell"],
        "physics_us_per_period": full["physics_us_per_period"],
        "python_us_per_period": full["python_us_per_period"],
        # the same walk's MuJoCo time alone: the full stack's ceiling for this motion
        # (bare_step_speed stands on 4 feet and evaluates the sensors every step, the walker only
        # on the last substep)
        "walk_physics_realtime_factor": 1e6
        * full["control_period_s"]
        / full["physics_us_per_period"],
        "full_over_walk_physics": full["physics_us_per_period"]
        / (full["physics_us_per_period"] + full["python_us_per_period"]),
        "control_period_s": full["control_period_s"],
    }


def controller_call_us(n: int = 20000) -> float:
    """CPU µs of one ``Controller.step`` (walking forward, level, after a warm-up call) in this
    process: compiled, or plain Python when ``NUMBA_DISABLE_JIT=1`` was set before the import."""
    import numpy as np

    from quadgsl.control.controller import Controller, RobotState

    ctl, state = Controller(), RobotState(gyro=np.zeros(3), velocity=np.array([0.2, 0.0, 0.0]))
    ctl.step(0.0, state, (0.2, 0.0, 0.0))
    t = time.process_time()
    for i in range(1, n + 1):
        ctl.step(0.01 * i, state, (0.2, 0.0, 0.0))
    return 1e6 * (time.process_time() - t) / n


def controller_call_us_python(n: int = 5000) -> float:
    """:func:`controller_call_us` of the same source run as plain Python (a child process)."""
    import os
    import subprocess

    code = f"import bench_fullstack as b; print(b.controller_call_us({n}))"
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=str(Path(__file__).resolve().parent))
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    return float(out.stdout.split()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per measurement")
    ap.add_argument(
        "--timestep",
        default="",
        help="comma-separated extra physics steps (s) to measure too, e.g. 0.002,0.005; the "
        "default step (ArenaParams.timestep) is always measured first",
    )
    ap.add_argument(
        "--leg-collisions",
        default="on,off",
        help="comma-separated on|off: measure with and/or without the legs' collision capsules "
        "(default both, in this order; 'on' results are stored under the map's name, 'off' under "
        "NAME_legs_off)",
    )
    ap.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    args = ap.parse_args(argv)
    legs = [v.strip() for v in args.leg_collisions.split(",") if v.strip()]
    if not legs or any(v not in ("on", "off") for v in legs):
        ap.error(f"--leg-collisions: expected on and/or off, got {args.leg_collisions!r}")
    import os

    from quadgsl import QuadgslError
    from quadgsl.io import print_json
    from quadgsl.robot.world import ArenaParams

    extra = parse_timesteps(ap, args.timestep)
    default = ArenaParams().timestep
    out: dict[str, Any] = {
        "load_average_start": os.getloadavg()[0],
        "timestep": default,
        "other_timesteps": {},
    }
    runs = [(ts, kind, leg) for ts in [None] + [t for t in extra if t != default]
            for kind in ("flat", "rough") for leg in legs]  # fmt: skip
    for ts, kind, leg in runs:
        try:
            r = measure(kind, args.seconds, ts, leg_collisions=leg == "on")
        except QuadgslError as exc:  # e.g. a step that does not divide the control period
            ap.error(str(exc))
        name = kind if leg == "on" else f"{kind}_legs_off"
        if ts is None:
            out[name] = r
        else:
            out["other_timesteps"].setdefault(f"{ts:g}", {})[name] = r
        print(
            f"{name:14s} dt={r['timestep'] * 1e3:g} ms: "
            f"full stack {r['full_realtime_factor']:.1f}x real time "
            f"(wall {r['full_realtime_factor_wall']:.1f}x), "
            f"bare mj_step {r['bare_realtime_factor']:.1f}x "
            f"(wall {r['bare_realtime_factor_wall']:.1f}x), ratio {r['ratio']:.2f}; "
            f"per {r['control_period_s'] * 1e3:g} ms control period: "
            f"physics {r['physics_us_per_period']:.0f} us, "
            f"Python {r['python_us_per_period']:.0f} us "
            f"(this walk's physics alone {r['walk_physics_realtime_factor']:.1f}x, full/that "
            f"{r['full_over_walk_physics']:.2f})",
            flush=True,
        )
    out["controller_us_per_call"] = {
        "compiled": controller_call_us(),
        "python": controller_call_us_python(),
    }
    c = out["controller_us_per_call"]
    print(
        f"Controller.step alone: {c['compiled']:.1f} us compiled, "
        f"{c['python']:.1f} us as plain Python "
        f"(NUMBA_DISABLE_JIT=1), x{c['python'] / c['compiled']:.0f}",
        flush=True,
    )
    out["load_average_end"] = os.getloadavg()[0]
    if args.json:
        print_json(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
