"""Model selection on a validation set: evaluate every ``policy_STEPS.pt`` snapshot of a training
run on validation scenarios (neither trained on nor the held-out test maps) and name the best one.

The validation maps are grouped by name without the trailing ``_NN`` (``wide_val_00`` and
``wide_val_01`` → ``wide_val``), one group per family; each group is evaluated on its own and
the score of a snapshot is the mean of the groups' success rates, so every family counts the same
however many maps it has. Best = highest score, then fewest mean decisions (mean over groups).
``--budget N`` scores success within N decisions instead (the episodes still run to the full
budget: the success rate within it is reported beside): a selection for the short budgets the
search benchmark's targets are set at.
The maps are sampled at the height of the checkpoints' sensing mode (``robot``: the e-nose) and
run with that mode. The chosen snapshot is then evaluated on the test suites separately
(``quadgsl bench search``); the test maps never take part in the choice.

    quadgsl fields generate --family wide --seed 1311 --n 4 --prefix wide_val --out runs/val
    quadgsl fields generate --family gaden-like --seed 1331 --n 4 --prefix gaden_val --out runs/val
    python benchmarks/select_checkpoint.py --run runs/generalist --scenarios runs/val/*.toml \\
        --trials 50 --json

``--checkpoints A.pt B.pt ...`` scores named snapshots instead of a run's, e.g. to confirm a
choice: the best of a selection is the maximum of several noisy scores, so the top snapshots (and
the one shipped today) are scored again with another ``--seed`` (other starts and launch times on
the same validation maps) before one replaces another.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path


def _snapshot_step(path: Path) -> int:
    """The training step a named checkpoint holds (its metadata's ``steps``)."""
    from quadgsl import QuadgslError
    from quadgsl.search.checkpoint import load_policy_checkpoint

    steps = load_policy_checkpoint(path)[3].get("steps")
    if not isinstance(steps, int):
        raise QuadgslError(f"checkpoint {path} records no training step (meta 'steps')")
    return steps


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--run", help="training run directory (holds policy_STEPS.pt)")
    src.add_argument(
        "--checkpoints",
        nargs="+",
        metavar="PT",
        help="named snapshots instead of a run's (e.g. the top of two runs' selections, "
        "re-scored with another --seed to confirm the choice)",
    )
    ap.add_argument(
        "--scenarios", nargs="+", required=True, help="validation scenarios (names or files)"
    )
    ap.add_argument("--trials", type=int, default=100, help="trials per validation scenario")
    ap.add_argument("--min-step", type=int, default=0, help="ignore snapshots before this step")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--budget",
        type=int,
        default=None,
        help="score success within this many decisions (default: the episode budget, 450)",
    )
    ap.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    args = ap.parse_args(argv)
    if args.budget is not None and args.budget < 1:
        raise SystemExit(f"select_checkpoint: --budget must be >= 1, got {args.budget}")

    from quadgsl import QuadgslError
    from quadgsl.experiments.bench_search import MAX_BUDGET
    from quadgsl.experiments.bench_search_stats import success_within
    from quadgsl.search.evaluate import evaluate_policy, summarize
    from quadgsl.search.maps import grouped_maps
    from quadgsl.search.policies import make_batch_policy
    from quadgsl.search.sensing import policy_sensing, sensing_height

    snaps = []
    if args.checkpoints:
        for c in args.checkpoints:
            try:
                snaps.append((_snapshot_step(Path(c)), Path(c)))
            except QuadgslError as exc:
                raise SystemExit(f"select_checkpoint: {exc}") from None
    else:
        for p in sorted(Path(args.run).glob("policy_*.pt")):
            m = re.fullmatch(r"policy_(\d+)\.pt", p.name)
            if m and int(m.group(1)) >= args.min_step:
                snaps.append((int(m.group(1)), p))
    if not snaps:
        raise SystemExit(
            "select_checkpoint: no policy_STEPS.pt snapshot at or after step "
            f"{args.min_step} in {args.run}"
        )
    try:
        sensing = policy_sensing(make_batch_policy(f"dqn:{snaps[0][1]}")) or "ideal"
        maps, group_of = grouped_maps(args.scenarios, z=sensing_height(sensing))
    except QuadgslError as exc:
        raise SystemExit(f"select_checkpoint: {exc}") from None
    groups = sorted(set(group_of.values()))
    key = "success_rate" if args.budget is None else "success_within_budget"
    keep = ("success_rate", "mean_steps", "overhead_rate_median")
    if args.budget is not None:
        keep += ("success_within_budget",)
    limit = MAX_BUDGET if args.budget is None else args.budget
    rows = []
    for step, path in snaps:
        pol = make_batch_policy(f"dqn:{path}")
        if (policy_sensing(pol) or "ideal") != sensing:
            raise SystemExit(
                f"select_checkpoint: {path} was trained with {policy_sensing(pol) or 'ideal'} "
                f"sensing, {snaps[0][1]} with {sensing}: score snapshots of one sensing mode"
            )
        # one batched run over every map, summarised per group
        _, trials = evaluate_policy(pol, maps, args.trials, seed=args.seed, return_trials=True)
        per = {}
        for g in groups:
            ts = [t for t in trials if group_of[t.scenario] == g]
            per[g] = summarize(pol.name, ts)
            if args.budget is not None:
                per[g]["success_within_budget"] = float(success_within(ts, args.budget).mean())
        # success within the budget (the episode's without --budget) per validation map
        by_map = {
            m.name: round(
                float(success_within([t for t in trials if t.scenario == m.name], limit).mean()), 4
            )
            for m in maps
        }
        row = {
            "step": step,
            "checkpoint": str(path),
            "maps": by_map,
            "success_rate": round(sum(r["success_rate"] for r in per.values()) / len(per), 4),
            "mean_steps": round(sum(r["mean_steps"] for r in per.values()) / len(per), 2),
            "groups": {g: {k: r[k] for k in keep} for g, r in per.items()},
        }
        if args.budget is not None:
            row["success_within_budget"] = round(sum(r[key] for r in per.values()) / len(per), 4)
        rows.append(row)
        detail = "  ".join(f"{g} {r[key]:.3f}" for g, r in per.items())
        within = "" if args.budget is None else f"  within {args.budget} {row[key]:.3f}"
        print(
            f"{step:>8d}  success {row['success_rate']:.3f}{within}  mean steps "
            f"{row['mean_steps']:6.1f}  [{detail}]",
            flush=True,
        )
    best = max(rows, key=lambda r: (r[key], -r["mean_steps"]))
    print(f"best: step {best['step']} ({best['checkpoint']})")
    if args.json:
        print(
            json.dumps(
                {
                    "run": args.run,
                    "checkpoints": args.checkpoints,
                    "validation": args.scenarios,
                    "sensing": sensing,
                    "trials": args.trials,
                    "budget": args.budget,
                    "snapshots": rows,
                    "best": best,
                }
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
