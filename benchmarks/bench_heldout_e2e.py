"""End-to-end targets on the held-out rugged maps: success >= 90 % with no falls, and overhead
rates within 20 % of the grid environment's on the same maps and starts.

Runs ``quadgsl campaign`` over test_00..test_03 × every named start × the given seeds with
``--mode e2e grid --rough`` (the grid episode from the same map, start cell, launch time and policy
beside each mission) and prints the summary; ``--out DIR`` receives ``results.csv`` (one row per
episode) and ``results.summary.json``.

    python benchmarks/bench_heldout_e2e.py --policy dqn --seeds 0 --workers 2 --json
    python benchmarks/bench_heldout_e2e.py --starts random:12 --out results/e2e/heldout_random12 \\
        --json
    python benchmarks/bench_heldout_e2e.py --scenarios wide_test_00 wide_test_01 wide_test_02 \\
        wide_test_03 --policy dqn:generalist --starts all,random:30 --out results/e2e/wide --json

``--starts random:N`` adds N random start cells per map (the evaluation's start distribution, the
same cells for both modes), so the e2e/grid comparison is not limited to the four named starts.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from quadgsl.cli import main as quadgsl_main
from quadgsl.cli.experiments import CAMPAIGN_CSV
from quadgsl.experiments.campaign import read_csv
from quadgsl.experiments.campaign_summary import format_summary, summarize

SCENARIOS = ("test_00", "test_01", "test_02", "test_03")


def out_dir(text: str) -> Path:
    """The campaign folder of ``--out``; a ``FILE.csv`` (the old spelling) becomes ``FILE``."""
    out = Path(text)
    if out.suffix.lower() == ".csv":
        print(
            f"bench_heldout_e2e: warning: --out {out} (a CSV file) is deprecated; "
            f"write --out {out.with_suffix('')}",
            file=sys.stderr,
        )
        out = out.with_suffix("")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--policy",
        nargs="+",
        default=["dqn"],
        help="policy specs (default dqn: the shipped checkpoint)",
    )
    ap.add_argument(
        "--scenarios",
        nargs="+",
        default=list(SCENARIOS),
        help="rugged maps (default the classic held-out test_00..03; the wide family's test "
        "maps carry their own rough [terrain])",
    )
    ap.add_argument("--seeds", default="0", help="seeds: 0-4, 0,3,7 or 2 (default 0)")
    ap.add_argument(
        "--starts",
        default="all",
        help="'all' (the named starts), 'random:N' or both: 'all,random:N'",
    )
    ap.add_argument("--workers", default="2", help="worker processes (default 2)")
    ap.add_argument(
        "--out",
        default="results/e2e/heldout_bench",
        help="campaign folder: results.csv and results.summary.json",
    )
    ap.add_argument("--json", action="store_true", help="print the summary as one JSON line last")
    args = ap.parse_args(argv)
    out = out_dir(args.out)
    t0 = time.perf_counter()
    rc = quadgsl_main(
        [
            "campaign",
            "--scenarios",
            *args.scenarios,
            "--policy",
            *args.policy,
            "--starts",
            args.starts,
            "--seeds",
            args.seeds,
            "--mode",
            "e2e",
            "grid",
            "--rough",
            "--workers",
            args.workers,
            "--out",
            str(out),
        ]
    )
    if rc:
        return rc
    summary = summarize(read_csv(out / CAMPAIGN_CSV))
    summary["wall_s"] = time.perf_counter() - t0
    print(format_summary(summary))
    if args.json:
        print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
