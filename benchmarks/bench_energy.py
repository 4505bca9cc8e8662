"""Energetics of the four walking commands: mechanical and electrical power and cost of transport,
and the fraction of servo samples at the torque limit per joint kind.

Commands as in bench_walk.py (0.2 m/s forward, -0.15 m/s backward, 0.1 m/s lateral, 0.5 rad/s yaw),
one walk of --seconds per terrain and seed. ``--robot default`` walks the current defaults;
``--robot stiff-swing`` the earlier servo and gait (armature 0.02 kg·m², trot period 0.3 s, swing
height 4 cm) for comparison; ``--robot both`` runs the two. Metrics (mean after the 2 s start-up,
every physics step): ``mech_power_w`` (positive net joint power), ``cost_of_transport`` (its
CoT), ``electrical_power_w`` / ``electrical_cot`` (the servos' DC-motor estimate),
``abs_actuator_power_w`` (Σ|τ_a·ω|), ``saturation`` and per joint kind. Prints a table and
(--json) one JSON object as the last line.

    python benchmarks/bench_energy.py --seconds 60 --seeds 0-4 --robot both --workers 2 --json
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from statistics import mean

from bench_args import seeds_arg

COMMANDS = {
    "forward": (0.2, 0.0, 0.0),
    "backward": (-0.15, 0.0, 0.0),
    "lateral": (0.0, 0.1, 0.0),
    "yaw": (0.0, 0.0, 0.5),
}
#: Robot variants: (armature in kg·m² or None for the default, controller overrides).
ROBOTS = {
    "default": (None, {}),
    "stiff-swing": (0.02, {"gait.period": 0.3, "gait.swing_height": 0.04}),
}
METRICS = (
    "speed_ratio",
    "mech_power_w",
    "cost_of_transport",
    "electrical_power_w",
    "electrical_cot",
    "abs_actuator_power_w",
    "saturation",
    "saturation_abduction",
    "saturation_hip",
    "saturation_knee",
)


def _one(job):
    import dataclasses

    from quadgsl.control.config import ControllerConfig
    from quadgsl.robot.params import DEFAULT_PARAMS
    from quadgsl.sim.walk import run_walk

    robot, name, terrain, seed, seconds, extra, state = job
    armature, overrides = ROBOTS[robot]
    overrides = {**overrides, **extra}
    params = DEFAULT_PARAMS
    if armature is not None:  # the same motor with the rotor inertia giving that armature
        servo = params.servo
        servo = dataclasses.replace(servo, rotor_inertia=armature / servo.gear_ratio**2)
        params = dataclasses.replace(params, servo=servo)
    cfg = ControllerConfig().with_values(overrides)
    res = run_walk(terrain, COMMANDS[name], seconds, seed, cfg, robot_params=params, state=state)
    m = res.metrics
    return robot, name, terrain, seed, {k: m[k] for k in (*METRICS, "fell")}


def _fmt(v, spec: str) -> str:
    return "—" if v is None else format(v, spec)


def _table(res: list, robots: list[str], terrains: list[str]) -> dict[str, dict]:
    """Print the mean metrics per robot, terrain and command; return them by robot/cmd/terrain."""
    summary: dict[str, dict] = {}
    print(
        f"{'robot':11s} {'command':8s} {'terrain':6s} {'speed':>5s} {'P_mech':>6s} {'CoT_m':>5s} "
        f"{'P_el':>5s} {'CoT_el':>6s} {'Σ|τω|':>5s} {'sat':>5s} {'abd':>5s} {'hip':>5s} "
        f"{'knee':>5s} falls"
    )
    for r in robots:
        for t in terrains:
            for c in COMMANDS:
                rows = [m for (rr, cc, tt, _, m) in res if (rr, cc, tt) == (r, c, t)]
                s = {
                    k: (mean(v) if (v := [m[k] for m in rows if m[k] is not None]) else None)
                    for k in METRICS
                }
                s["falls"] = sum(m["fell"] for m in rows)
                s["runs"] = len(rows)
                summary[f"{r}/{c}/{t}"] = s
                print(
                    f"{r:11s} {c:8s} {t:6s} {_fmt(s['speed_ratio'], '5.3f')} "
                    f"{_fmt(s['mech_power_w'], '6.1f')} {_fmt(s['cost_of_transport'], '5.2f')} "
                    f"{_fmt(s['electrical_power_w'], '5.1f')} {_fmt(s['electrical_cot'], '6.2f')} "
                    f"{_fmt(s['abs_actuator_power_w'], '5.1f')} {_fmt(s['saturation'], '5.3f')} "
                    + " ".join(
                        _fmt(s[f"saturation_{k}"], "5.3f") for k in ("abduction", "hip", "knee")
                    )
                    + f" {s['falls']}/{s['runs']}"
                )
    return summary


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated s per walk (60)")
    ap.add_argument("--seeds", default="0-4", help="seeds: 0-4 or 0,3,7 (default 0-4)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--terrains", default="flat,rough", help="comma-separated (default flat,rough)")
    ap.add_argument("--robot", choices=(*ROBOTS, "both"), default="both", help="variant (both)")
    ap.add_argument(
        "--set", action="append", default=[], metavar="NAME=VALUE", help="controller override"
    )
    ap.add_argument(
        "--state",
        choices=("estimated", "ideal"),
        default="estimated",
        help="what the controller reads: the estimator (default, as walk) or the truth",
    )
    ap.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    args = ap.parse_args(argv)
    seeds = seeds_arg(ap, args.seeds)
    from quadgsl.cli.args import name_value
    from quadgsl.io import print_json

    extra = dict(name_value(s) for s in args.set)

    robots = list(ROBOTS) if args.robot == "both" else [args.robot]
    terrains = [t for t in args.terrains.split(",") if t]
    jobs = [
        (r, c, t, s, args.seconds, extra, args.state)
        for r in robots
        for t in terrains
        for c in COMMANDS
        for s in seeds
    ]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers, mp_context=mp.get_context("spawn")) as ex:
        res = list(ex.map(_one, jobs))
    wall = time.perf_counter() - t0
    summary = _table(res, robots, terrains)
    print(
        f"{len(jobs)} walks of {args.seconds:.0f} s in {wall:.0f} s wall ({args.workers} workers)"
    )
    if args.json:
        print_json(
            {
                "seconds": args.seconds,
                "seeds": list(seeds),
                "overrides": extra,
                "state": args.state,
                "wall_s": wall,
                "summary": summary,
                "rows": [
                    {"robot": r, "command": c, "terrain": t, "seed": s, **m}
                    for r, c, t, s, m in res
                ],
            }
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
