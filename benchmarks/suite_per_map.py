"""Per-map success of every policy of a ``quadgsl bench search`` run, and the maps where the first
policy (the DQN) falls more than ``--margin`` points below another at a decision budget: the
issue's "never more than 2 points below any baseline on any single test map".

    python benchmarks/suite_per_map.py docs/results/search/wide/trials.csv [--budgets 150 450]
        [--margin 2] [--json]

Reads the ``trials.csv`` the benchmark writes (one row per trial); a trial counts as a success
within budget B when it succeeded in at most B decisions. Prints a Markdown table (policy ×
map, success % within each budget) and the shortfalls.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections import defaultdict
from pathlib import Path


def per_map(rows: list[dict[str, str]], budgets: list[int]) -> dict[str, dict[str, list[float]]]:
    """``{policy: {scenario: [success % within each budget]}}`` in the order rows name them."""
    counts: dict[tuple[str, str], list[int]] = defaultdict(lambda: [0] * (len(budgets) + 1))
    for r in rows:
        c = counts[(r["policy"], r["scenario"])]
        c[-1] += 1
        ok = r["success"] == "1"
        for i, b in enumerate(budgets):
            c[i] += int(ok and int(r["decisions"]) <= b)
    out: dict[str, dict[str, list[float]]] = {}
    for (pol, sc), c in counts.items():
        out.setdefault(pol, {})[sc] = [100.0 * v / c[-1] for v in c[:-1]]
    return out


def shortfalls(
    table: dict[str, dict[str, list[float]]], budgets: list[int], margin: float
) -> list[dict[str, object]]:
    """Where the first policy is more than ``margin`` points below another on one map."""
    pols = list(table)
    first, out = pols[0], []
    for sc, mine in table[first].items():
        for other in pols[1:]:
            for i, b in enumerate(budgets):
                gap = table[other][sc][i] - mine[i]
                if gap > margin:
                    out.append({"map": sc, "budget": b, "policy": other, "points_below": gap})
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("trials", type=Path, help="trials.csv of a bench search run")
    ap.add_argument("--budgets", type=int, nargs="+", default=[150, 450])
    ap.add_argument("--margin", type=float, default=2.0, help="points (default 2)")
    ap.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    args = ap.parse_args(argv)
    try:
        with args.trials.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
        table = per_map(rows, args.budgets)
    except (OSError, KeyError, ValueError) as exc:
        print(f"suite_per_map: error: {args.trials}: {exc}", file=sys.stderr)
        return 2
    if not table:
        print(f"suite_per_map: error: {args.trials} holds no trial", file=sys.stderr)
        return 2
    maps = list(next(iter(table.values())))
    head = " | ".join(f"{m} ≤{b}" for m in maps for b in args.budgets)
    print(f"| policy | {head} |")
    print("|---|" + "---|" * (len(maps) * len(args.budgets)))
    for pol, by_map in table.items():
        cells = " | ".join(f"{v:.1f}" for m in maps for v in by_map[m])
        print(f"| {pol} | {cells} |")
    short = shortfalls(table, args.budgets, args.margin)
    first = next(iter(table))
    print(f"\n{first} more than {args.margin} points below another policy on one map:")
    for s in short or [{"map": "none"}]:
        print(
            "  "
            + ", ".join(
                f"{k} {v:.1f}" if isinstance(v, float) else f"{k} {v}" for k, v in s.items()
            )
        )
    if args.json:
        print(json.dumps({"per_map": table, "shortfalls": short}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
