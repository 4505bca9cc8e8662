"""Exploratory: a snapshot ensemble on validation maps. The greedy action of the mean Q of several
DQN checkpoints (same observation layout), scored like ``select_checkpoint.py``: validation maps
grouped per family by name, success within ``--budget`` decisions and within the episode budget,
per group and per map. Not a shipped policy; a lead for reducing the variance between snapshots.

    python benchmarks/ensemble_validation.py --checkpoints A.pt B.pt C.pt \\
        --scenarios runs/val/*.toml --trials 20 --budget 150 --json
"""

from __future__ import annotations

import argparse
import json
import sys


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--checkpoints", nargs="+", required=True, metavar="PT")
    ap.add_argument("--scenarios", nargs="+", required=True)
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--budget", type=int, default=150)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    import torch

    from quadgsl import QuadgslError
    from quadgsl.experiments.bench_search import MAX_BUDGET
    from quadgsl.experiments.bench_search_stats import success_within
    from quadgsl.search.evaluate import evaluate_policy
    from quadgsl.search.maps import grouped_maps
    from quadgsl.search.policies import make_batch_policy
    from quadgsl.search.sensing import policy_sensing, sensing_height

    class MeanQ(torch.nn.Module):
        def __init__(self, nets: list[torch.nn.Module]) -> None:
            super().__init__()
            self.nets = torch.nn.ModuleList(nets)

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            return torch.stack([n(x) for n in self.nets]).mean(0)

    try:
        pols = [make_batch_policy(f"dqn:{c}") for c in args.checkpoints]
        layouts = {json.dumps(p.obs_cfg.to_dict(), sort_keys=True) for p in pols}  # type: ignore[union-attr]
        modes = {policy_sensing(p) or "ideal" for p in pols}
        if len(layouts) > 1 or len(modes) > 1:
            raise QuadgslError("the checkpoints differ in observation layout or sensing mode")
        sensing = modes.pop()
        maps, group_of = grouped_maps(args.scenarios, z=sensing_height(sensing))
    except QuadgslError as exc:
        raise SystemExit(f"ensemble_validation: {exc}") from None
    pol = pols[0]
    pol.net = MeanQ([p.net for p in pols])  # type: ignore[union-attr]
    pol.name = "ensemble"
    _, trials = evaluate_policy(pol, maps, args.trials, seed=args.seed, return_trials=True)

    def rates(ts: list) -> dict[str, float]:
        return {
            "success_within_budget": round(float(success_within(ts, args.budget).mean()), 4),
            "success_rate": round(float(success_within(ts, MAX_BUDGET).mean()), 4),
        }

    groups = {
        g: rates([t for t in trials if group_of[t.scenario] == g])
        for g in sorted(set(group_of.values()))
    }
    by_map = {m.name: rates([t for t in trials if t.scenario == m.name]) for m in maps}
    score = {
        k: round(sum(r[k] for r in groups.values()) / len(groups), 4)
        for k in groups[next(iter(groups))]
    }
    for g, r in groups.items():
        print(
            f"{g:12s} within {args.budget} {r['success_within_budget']:.3f}  "
            f"success {r['success_rate']:.3f}"
        )
    print(
        f"mean of groups: within {args.budget} {score['success_within_budget']:.3f}  "
        f"success {score['success_rate']:.3f}"
    )
    if args.json:
        out = {
            "checkpoints": args.checkpoints,
            "validation": args.scenarios,
            "trials": args.trials,
            "seed": args.seed,
            "budget": args.budget,
            "sensing": sensing,
            **score,
            "groups": groups,
            "maps": by_map,
        }
        print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
