"""Walking targets: speed tracking and no fall, over commands x terrains x seeds (worker processes).

Commands (body frame): 0.2 m/s forward, -0.15 m/s backward, 0.1 m/s lateral, 0.5 rad/s yaw, on flat
and rough ground, one walk of --seconds per terrain seed of --seeds, with the default controller
(body control on). Target per run: |speed_ratio - 1| <= 0.15 (achieved component along the
command, mean after the 2 s start-up) and no fall. Prints a table and (--json) one JSON object as
the last line.

    python benchmarks/bench_walk.py --seconds 60 --seeds 0-4 --workers 2 --json
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import time
from concurrent.futures import ProcessPoolExecutor

from bench_args import seeds_arg

COMMANDS = {
    "forward": (0.2, 0.0, 0.0),
    "backward": (-0.15, 0.0, 0.0),
    "lateral": (0.0, 0.1, 0.0),
    "yaw": (0.0, 0.0, 0.5),
}
TOLERANCE = 0.15


def _one(job):
    from quadgsl.control.config import ControllerConfig
    from quadgsl.sim.walk import run_walk

    name, terrain, seed, seconds, overrides, body, timestep, state = job
    cfg = ControllerConfig().with_values(overrides)
    m = run_walk(
        terrain,
        COMMANDS[name],
        seconds,
        seed,
        config=cfg,
        body_control=body,
        timestep=timestep,
        state=state,
    ).metrics
    return name, terrain, seed, m


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--seconds", type=float, default=60.0, help="simulated seconds per walk (default 60)"
    )
    ap.add_argument("--seeds", default="0-4", help="seeds: 0-4 or 0,3,7 (default 0-4)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--terrains", default="flat,rough", help="comma-separated (default flat,rough)")
    ap.add_argument(
        "--commands",
        default=",".join(COMMANDS),
        help="comma-separated subset of " + ",".join(COMMANDS),
    )
    ap.add_argument("--no-body-control", action="store_true", help="walk without the body PID")
    ap.add_argument(
        "--set", action="append", default=[], metavar="NAME=VALUE", help="controller override"
    )
    ap.add_argument(
        "--timestep",
        type=float,
        default=None,
        help="physics step (s; default ArenaParams.timestep)",
    )
    ap.add_argument(
        "--state",
        default="estimated",
        choices=("ideal", "estimated"),
        help="what the controller reads: the truth or the estimated IMU and velocity "
        "(default estimated)",
    )
    ap.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    args = ap.parse_args(argv)
    seeds = seeds_arg(ap, args.seeds)
    from quadgsl.cli.args import name_value
    from quadgsl.io import print_json

    overrides = dict(name_value(s) for s in args.set)
    names = [c for c in args.commands.split(",") if c]
    jobs = [
        (c, t, s, args.seconds, overrides, not args.no_body_control, args.timestep, args.state)
        for t in args.terrains.split(",")
        for c in names
        for s in seeds
    ]
    t0 = time.perf_counter()
    from tqdm import tqdm

    with ProcessPoolExecutor(max_workers=args.workers, mp_context=mp.get_context("spawn")) as ex:
        res = list(tqdm(ex.map(_one, jobs), total=len(jobs), desc="bench_walk", file=sys.stderr))
    wall = time.perf_counter() - t0
    rows = []
    for name, terrain, seed, m in res:
        ok = (not m["fell"]) and abs(m["speed_ratio"] - 1.0) <= TOLERANCE
        rows.append(
            {
                "command": name,
                "terrain": terrain,
                "seed": seed,
                "speed_ratio": m["speed_ratio"],
                "achieved": m["achieved"],
                "fell": m["fell"],
                "tilt_rms_deg": m["tilt_rms_deg"],
                "mech_power_w": m["mech_power_w"],
                "cost_of_transport": m["cost_of_transport"],
                "foot_slip": m["foot_slip"],
                "physics_dt": m["physics_dt"],
                "pass": ok,
            }
        )
    summary = {}
    print(f"{'command':9s} {'terrain':6s} {'speed ratio (min..max)':24s} falls  pass")
    for terrain in args.terrains.split(","):
        for name in names:
            sel = [r for r in rows if r["command"] == name and r["terrain"] == terrain]
            ratios = [r["speed_ratio"] for r in sel]
            key = f"{name}/{terrain}"
            summary[key] = {
                "speed_ratio_min": min(ratios),
                "speed_ratio_max": max(ratios),
                "falls": sum(r["fell"] for r in sel),
                "passed": sum(r["pass"] for r in sel),
                "runs": len(sel),
            }
            s = summary[key]
            print(
                f"{name:9s} {terrain:6s} "
                f"{s['speed_ratio_min']:.3f}..{s['speed_ratio_max']:.3f}{'':12s} "
                f"{s['falls']:5d}  {s['passed']}/{s['runs']}"
            )
    total = sum(r["pass"] for r in rows)
    sim = sum(args.seconds for _ in rows)
    print(
        f"{total}/{len(rows)} runs meet the target; {sim:.0f} sim-s in {wall:.0f} s wall "
        f"({sim / wall:.0f}x real time over {args.workers} workers)"
    )
    if args.json:
        print_json(
            {
                "passed": total,
                "runs": len(rows),
                "wall_s": wall,
                "sim_s": sim,
                "summary": summary,
                "rows": rows,
                "overrides": overrides,
                "body_control": not args.no_body_control,
                "physics_dt": rows[0]["physics_dt"] if rows else None,
            }
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
