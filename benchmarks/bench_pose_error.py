"""Success and overhead of end-to-end missions against the believed-pose error level.

Each level sets ``mission.pose_sigma_xy`` (m, per axis; the yaw σ stays ``--yaw-deg``) with the
estimated state (IMU noise, leg-odometry velocity, believed pose); an ``ideal`` row (the truth
everywhere) is the reference. Missions: the shipped DQN from the ``lab``'s four named starts and
from ``--random`` random start cells of each of the other ``--scenarios``, each with every seed of
``--seeds``. Per level: success rate, falls, mean and median overhead rate (walked path /
shortest, over the successful missions) and mean decisions. Writes
``docs/results/pose_error.json``, a Markdown table ``docs/results/pose_error.md`` and a plot
``docs/results/pose_error.png`` (``--out`` to change the folder); ``--json`` prints one JSON
object last.

    nice -n 19 python benchmarks/bench_pose_error.py [--levels 0,0.05,0.1,0.2,0.4]
        [--scenarios lab,test_02,test_03] [--random 1] [--seeds 0-2] [--workers 2] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

from bench_args import seeds_arg

LAB_STARTS = ("exp1", "exp2", "exp3", "exp4")


def run_one(task: dict) -> dict:
    """One mission of the sweep: its level, scenario, start, seed and outcome."""
    from quadgsl.sim.mission import prepare_mission, run_mission
    from quadgsl.sim.report import mission_config

    values = {"state": "ideal"} if task["level"] is None else {
        "state": "estimated",
        "pose_sigma_xy": task["level"],
        "pose_sigma_yaw_deg": task["yaw_deg"],
    }  # fmt: skip
    cfg = mission_config(values)
    setup = prepare_mission(task["scenario"], task["policy"], task["start"], cfg)
    res = run_mission(setup, seed=task["seed"])
    return {
        "level": task["level"],
        "scenario": task["scenario"],
        "start": task["start"],
        "seed": task["seed"],
        "success": bool(res.success),
        "fell": bool(res.fell),
        "reason": res.reason,
        "steps": int(res.steps),
        "overhead_rate": res.overhead_rate,
        "sim_seconds": float(res.sim_seconds),
    }


def summarize(rows: list[dict], levels: list[float | None]) -> list[dict]:
    """Per level: missions, success rate, falls, mean overhead (successes) and mean decisions."""
    out = []
    for lv in levels:
        sel = [r for r in rows if r["level"] == lv]
        ok = [r for r in sel if r["success"] and math.isfinite(r["overhead_rate"])]
        oh = [r["overhead_rate"] for r in ok]
        out.append(
            {
                "level": "ideal" if lv is None else lv,
                "missions": len(sel),
                "success_rate": sum(r["success"] for r in sel) / max(len(sel), 1),
                "falls": sum(r["fell"] for r in sel),
                "overhead_mean": statistics.fmean(oh) if oh else None,
                "overhead_median": statistics.median(oh) if oh else None,
                "steps_mean": sum(r["steps"] for r in sel) / max(len(sel), 1),
            }
        )
    return out


def write_outputs(out: Path, summary: list[dict], payload: dict, yaw_deg: float) -> None:
    """The JSON record, the Markdown table and the plot (each written to a temp file, renamed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from quadgsl.io import atomic_write

    out.mkdir(parents=True, exist_ok=True)
    with atomic_write(out / "pose_error.json", "w") as fh:
        json.dump(payload, fh, indent=1)
    lines = [
        f"| pose error σ (x, y; yaw {yaw_deg:g}°) | missions | success | falls | overhead mean "
        "(successes) | overhead median | decisions |",
        "|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        name = "ideal (truth)" if s["level"] == "ideal" else f"{100 * s['level']:g} cm"
        oh = "-" if s["overhead_mean"] is None else f"{s['overhead_mean']:.2f}"
        om = "-" if s["overhead_median"] is None else f"{s['overhead_median']:.2f}"
        lines.append(
            f"| {name} | {s['missions']} | {100 * s['success_rate']:.0f} % | {s['falls']} | {oh} "
            f"| {om} | {s['steps_mean']:.1f} |"
        )
    with atomic_write(out / "pose_error.md", "w") as fh:
        fh.write("\n".join(lines) + "\n")
    est = [s for s in summary if s["level"] != "ideal"]
    x = [100 * s["level"] for s in est]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.4))
    a1.plot(x, [100 * s["success_rate"] for s in est], "o-")
    a1.set_xlabel("pose error σ (cm)")
    a1.set_ylabel("success (%)")
    a1.set_ylim(0, 105)
    a2.plot(x, [s["overhead_mean"] or float("nan") for s in est], "o-", label="mean")
    a2.plot(x, [s["overhead_median"] or float("nan") for s in est], "s--", label="median")
    a2.set_xlabel("pose error σ (cm)")
    a2.set_ylabel("overhead rate (successes)")
    a2.legend(loc="upper left")
    for s in summary:
        if s["level"] == "ideal":
            a1.axhline(100 * s["success_rate"], ls="--", c="grey", label="ideal state")
            if s["overhead_median"] is not None:
                a2.axhline(s["overhead_median"], ls=":", c="grey")
    a1.legend(loc="lower left")
    fig.suptitle(f"End-to-end missions against the believed-pose error (yaw σ {yaw_deg:g}°)")
    fig.tight_layout()
    with atomic_write(out / "pose_error.png", "wb") as fh:
        fig.savefig(fh, format="png", dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--levels", default="0,0.05,0.1,0.2,0.4", help="pose σ levels (m)")
    ap.add_argument("--yaw-deg", type=float, default=2.0, help="yaw σ at every level (deg)")
    ap.add_argument("--scenarios", default="lab,test_02,test_03", help="comma-separated")
    ap.add_argument("--random", type=int, default=1, help="random starts per non-lab scenario")
    ap.add_argument("--seeds", default="0-2", help="seeds: 0-2 or 0,3 (default 0-2)")
    ap.add_argument("--policy", default="dqn", help="policy spec (default dqn)")
    ap.add_argument("--no-ideal", action="store_true", help="skip the ideal-state reference row")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--out", default="docs/results", help="output folder (default docs/results)")
    ap.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    args = ap.parse_args(argv)
    seeds = seeds_arg(ap, args.seeds)
    levels: list[float | None] = [float(v) for v in args.levels.split(",") if v.strip()]
    if not args.no_ideal:
        levels.insert(0, None)

    from quadgsl.experiments.campaign import random_starts
    from quadgsl.experiments.executor import run_tasks
    from quadgsl.sim.localization import check_pose_noise

    for lv in levels:  # a level out of the modelled range fails here, before any run
        if lv is not None:
            check_pose_noise(lv, args.yaw_deg, 5.0, prefix="--levels ")
    missions = []
    for scen in [s for s in args.scenarios.split(",") if s]:
        starts = LAB_STARTS if scen == "lab" else random_starts(scen, args.random)
        missions += [(scen, st) for st in starts]
    tasks = [
        dict(level=lv, yaw_deg=args.yaw_deg, scenario=sc, start=st, seed=sd, policy=args.policy)
        for lv in levels
        for sc, st in missions
        for sd in seeds
    ]
    t0 = time.perf_counter()
    rows = []
    for res in run_tasks(run_one, tasks, workers=args.workers, desc="pose-error sweep"):
        if not res.ok:
            print(res.error, file=sys.stderr)
            return 1
        rows.append(res.value)
    wall = time.perf_counter() - t0
    summary = summarize(rows, levels)
    payload = {
        "yaw_deg": args.yaw_deg,
        "policy": args.policy,
        "missions": [f"{sc}/{st}" for sc, st in missions],
        "seeds": seeds,
        "wall_seconds": round(wall, 1),
        "summary": summary,
        "rows": rows,
    }
    write_outputs(Path(args.out), summary, payload, args.yaw_deg)
    print(Path(args.out, "pose_error.md").read_text(), end="")
    print(f"{len(rows)} missions in {wall:.0f} s wall; outputs in {args.out}/pose_error.*")
    if args.json:
        print(json.dumps({"wall_seconds": round(wall, 1), "summary": summary}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
