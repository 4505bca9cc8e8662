"""``quadgsl bench search``: every policy on the same trials of a suite (no numpy at
registration)."""

from __future__ import annotations

import argparse
from typing import Any

from quadgsl.cli import args as A
from quadgsl.cli.search import add_sensing
from quadgsl.io import print_json

#: the ``--policy`` grammar of the benchmark (the ``run``/``eval`` specs and the references).
BENCH_POLICY_HELP = (
    "dqn[:CKPT] | dqn-blind[:CKPT] | dqn-zeroed[:CKPT] | coverage | onnx:PATH | sb3:PATH | "
    "python:MODULE:CALLABLE | gradient | surge-cast | surge-spiral | infotaxis | random"
)
#: the suite names ``--suite`` accepts besides a file: suites/*.toml and the built-in ones, for
#: --help without importing numpy (tests/experiments/test_bench_search.py checks they agree).
SUITE_NAMES = ("paper", "classic", "wide", "large", "gaden-like", "lab")
#: the policies run by default (``quadgsl.experiments.bench_search.DEFAULT_POLICIES``).
DEFAULT_POLICIES = ["dqn", "dqn-blind", "coverage", "infotaxis", "surge-cast", "gradient", "random"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``bench`` with its subcommand ``search``."""
    b = sub.add_parser("bench", help="benchmarks (search)")
    bs = b.add_subparsers(dest="bench_kind", metavar="KIND")
    p = bs.add_parser(
        "search",
        help="every search policy on the same trials of a suite",
        description="Run every policy on the same planned trials of a suite at a 450-decision "
        "budget; success at 50/100/150/300/450 decisions (from the decision count at success), "
        "medians and IQRs of decisions, distance and overhead rate with 95 %% bootstrap "
        "intervals, paired comparisons and strata (docs/benchmark.md).",
    )
    grp = p.add_mutually_exclusive_group(required=True)
    grp.add_argument(
        "--suite", metavar="NAME|FILE.toml", help=f"{' | '.join(SUITE_NAMES)} | a suite TOML file"
    )
    grp.add_argument(
        "--scenarios", nargs="+", metavar="NAME_OR_PATH", help="scenarios with random starts"
    )
    A.add_list(p, "--policy", "SPEC", f"{BENCH_POLICY_HELP} (several)", default=DEFAULT_POLICIES)
    add_sensing(p, None)
    p.add_argument(
        "--seeds", type=A.seed_list, default=None, help="override the suite's seeds (0-4, 0,3,7)"
    )
    p.add_argument(
        "--trials", type=A.positive_int, default=None, help="override trials per scenario and seed"
    )
    p.add_argument(
        "--resamples", type=A.positive_int, default=2000, help="bootstrap resamples (2000)"
    )
    p.add_argument("--bootstrap-seed", type=A.seed, default=0, help="bootstrap seed (0)")
    p.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="folder for results.json/.md, trials.csv and the plots",
    )
    p.set_defaults(func=cmd_bench_search)

    def show_help(args: argparse.Namespace) -> int:
        b.print_help()
        return 2

    b.set_defaults(func=show_help)


def cmd_bench_search(args: argparse.Namespace) -> int:
    # numpy, torch and the field loader: imported when the command runs
    import dataclasses

    from quadgsl.experiments.bench_search import resolve_suite, run_bench
    from quadgsl.experiments.bench_search_report import markdown, write_bench
    from quadgsl.experiments.bench_search_stats import summarize_bench

    A.check_output(args.out, "--out", "dir")
    suite = resolve_suite(args.suite, args.scenarios)
    over: dict[str, Any] = {}
    if args.seeds is not None:
        over["seeds"] = tuple(args.seeds)
    if args.trials is not None:
        over["trials"] = args.trials
    suite = dataclasses.replace(suite, **over)
    run = run_bench(suite, args.policy, args.sensing, progress=not args.no_progress)
    summary = summarize_bench(run, args.resamples, args.bootstrap_seed)
    if args.out:
        summary["files"] = [str(p) for p in write_bench(run, summary, args.out)]
    if args.json:
        print_json(summary)
    else:
        print(markdown(summary), end="")
    return 0
