"""``quadgsl sweep`` (controller-tuning sweeps) and ``quadgsl campaign`` (many searches)."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from quadgsl import QuadgslError
from quadgsl.cli import args as A
from quadgsl.cli.search import add_sensing
from quadgsl.io import print_json

#: The campaign's table and summary inside its ``--out`` folder.
CAMPAIGN_CSV = "results.csv"

_SWEEP_EPILOG = """\
examples:
  quadgsl sweep --set gait.swing_height=0.02:0.06:3 --set raibert.kv=0.0,0.03,0.1 \\
      --terrain rough --command 0.2,0,0 --command -0.15,0,0 --seeds 0-2 --seconds 10 \\
      --out results/sweep
  quadgsl sweep --set body.kp=0:2 --set gait.period=0.25:0.4 --samples 20 --out results/random
  quadgsl sweep ... --resume          # continue an interrupted sweep (same arguments)
  quadgsl sweep --list-params         # every dotted parameter with its type, range, default
"""


def parse_seeds(text: str, prog: str) -> tuple[int, ...]:
    """A ``--seeds`` text as a list (:func:`quadgsl.cli.args.seed_list`); the deprecated ``xN``
    (= ``0..N-1``) still works, with a deprecation line."""
    text = str(text).strip()
    m = re.fullmatch(r"x(\d+)", text)
    if m and int(m.group(1)) >= 1:
        n = int(m.group(1))
        A.deprecated(prog, f"--seeds {text}", f"--seeds 0-{n - 1}")
        return tuple(range(n))
    try:
        return A.seed_list(text)
    except argparse.ArgumentTypeError as exc:
        raise QuadgslError(f"--seeds: {exc}") from None


def _sweep_seeds(args: argparse.Namespace) -> tuple[int, int]:
    """``(first seed, number of seeds)`` of a sweep's consecutive seeds. The deprecated bare count
    ``--seeds N`` still works (seeds ``--seed`` .. ``--seed+N-1``), with a deprecation line."""
    first = 0 if args.seed is None else args.seed
    text = str(args.seeds).strip()
    if re.fullmatch(r"\d+", text):
        n = int(text)
        if n < 1:
            raise QuadgslError(f"--seeds {text}: a count of seeds must be at least 1")
        A.deprecated(args.cli_prog, f"--seeds {text} (a count)", f"--seeds {first}-{first + n - 1}")
        return first, n
    seeds = parse_seeds(text, args.cli_prog)
    if list(seeds) != list(range(seeds[0], seeds[0] + len(seeds))):
        raise QuadgslError(f"--seeds {text}: a sweep runs consecutive seeds, e.g. 0-4")
    if args.seed is not None and args.seed != seeds[0]:
        raise QuadgslError(f"--seed {args.seed} and --seeds {text}: give the first seed once")
    return seeds[0], len(seeds)


def _add_sweep(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "sweep",
        help="controller-tuning sweep: walking runs over a grid or random sample of parameters",
        description=(
            "Run one walking episode per parameter point x command x terrain seed, in parallel, "
            "and write DIR/results.csv (one row per finished run), DIR/summary.{csv,md} (means "
            "over seeds) and plots (metric vs each parameter; heat maps for two parameters)."
        ),
        epilog=_SWEEP_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="NAME=VALUES",
        help="a swept controller parameter by dotted name: NAME=V1,V2,... (list), NAME=LO:HI:N "
        "(N evenly spaced values) or NAME=LO:HI (range, with --samples); repeatable",
    )
    p.add_argument(
        "--config",
        default=None,
        metavar="FILE.toml",
        help="fixed controller settings ([gait] period = 0.4 is --set gait.period=0.4); a --set "
        "of the same name wins",
    )
    _add_sweep_grid(p)
    p.set_defaults(func=cmd_sweep)


def _add_sweep_grid(p: argparse.ArgumentParser) -> None:
    """The sweep's point, seed, run-length and output options."""
    p.add_argument(
        "--samples",
        type=A.positive_int,
        default=None,
        metavar="K",
        help="random sampling: K points uniform within the ranges/lists (seeded by the first "
        "seed) instead of the full grid",
    )
    p.add_argument(
        "--terrain",
        default="rough",
        metavar="flat|rough",
        help="terrain kind (or a comma list, e.g. flat,rough); default rough",
    )
    p.add_argument(
        "--command",
        dest="commands",
        action="append",
        default=[],
        metavar="VX,VY,WZ",
        help="velocity command (m/s, m/s, rad/s; body frame); repeatable; default 0.2,0,0",
    )
    p.add_argument(
        "--seeds",
        default="0-2",
        metavar="LIST",
        help="consecutive terrain/run seeds per point, e.g. 0-4 (default 0-2)",
    )
    p.add_argument("--seed", type=A.seed, default=None, help=argparse.SUPPRESS)
    p.add_argument("--seconds", type=A.seconds, default=10.0, metavar="S", help="per run (10)")
    p.add_argument(
        "--bump-height",
        type=A.positive_float,
        default=None,
        metavar="H",
        help="peak bump height (m) of rough terrain (default: the terrain default, 0.03)",
    )
    p.add_argument(
        "--no-body-control", action="store_true", help="run without the body roll/pitch PID"
    )
    p.add_argument("--out", metavar="DIR", help="output folder (required unless --list-params)")
    _add_executor(p)
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the sweep in DIR: run only the runs missing from results.csv "
        "(refused if the arguments differ from DIR/sweep.json)",
    )
    p.add_argument(
        "--max-runs",
        type=A.positive_int,
        default=None,
        metavar="M",
        help="run at most M of the missing runs now (finish later with --resume)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument(
        "--list-params", action="store_true", help="list the sweepable parameters and exit"
    )
    p.add_argument(
        "--report",
        action="store_true",
        help="only rewrite DIR's summary and plots from DIR/sweep.json + results.csv",
    )


def _add_executor(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--executor",
        choices=("local", "ray", "serial"),
        default="local",
        help="local worker processes (default), Ray (pip install 'quadgsl[ray]') or serial",
    )
    p.add_argument("--workers", type=A.positive_int, default=None, metavar="W", help=A.WORKERS_HELP)


def _list_params() -> int:
    # the controller configuration pulls in numpy: only when listing
    from quadgsl.control.config import ControllerConfig

    docs = ControllerConfig.describe()
    for name, typ, (lo, hi), default in ControllerConfig.field_names():
        print(f"{name:28s} {typ.__name__:5s} [{lo}, {hi}] default {default}  {docs.get(name, '')}")
    return 0


def _sweep_sets(args: argparse.Namespace) -> list[str]:
    """The swept ``--set`` texts plus one single-value axis per ``--config`` name not swept."""
    if not args.config:
        return list(args.sets)
    fixed = A.controller_only(A.read_config(args.config), "sweep")
    swept = {s.partition("=")[0].strip() for s in args.sets}
    return list(args.sets) + [f"{k}={v}" for k, v in fixed.items() if k not in swept]


def cmd_sweep(args: argparse.Namespace) -> int:
    if args.list_params:
        return _list_params()
    # the sweep engine, numpy and matplotlib: imported when the command runs
    from quadgsl.experiments.sweep import SweepSpec, report_sweep, run_sweep

    if not args.out:
        raise QuadgslError("--out DIR is required")
    A.check_output(args.out, "--out", "dir")
    if args.report:
        n = report_sweep(args.out, plots=not args.no_plots)
        what = "" if args.no_plots else " and plots"
        print(f"sweep {args.out}: summary{what} rewritten from {n} runs")
        if args.json:
            print_json({"out": args.out, "rows": n})
        return 0
    first, count = _sweep_seeds(args)
    spec = SweepSpec.from_args(
        _sweep_sets(args),
        args.commands,
        terrain=args.terrain,
        seeds=count,
        seconds=args.seconds,
        samples=args.samples,
        seed=first,
        body_control=not args.no_body_control,
        bump_height=args.bump_height,
    )
    report = run_sweep(
        spec,
        args.out,
        executor=args.executor,
        workers=args.workers,
        resume=args.resume,
        max_runs=args.max_runs,
        progress=not args.no_progress,
        plots=not args.no_plots,
    )
    print(
        f"sweep {report.out}: {report.total} runs, {report.skipped} already done, "
        f"{report.executed} run now, {report.failed} failed, {report.remaining} left; "
        f"{report.elapsed_s:.1f} s elapsed for {report.sum_run_wall_s:.1f} s of runs"
    )
    if report.failed:
        print(
            f"first error: {report.first_error} (tracebacks in {report.out}/errors.log; "
            "--resume retries)"
        )
    if args.json:
        print_json(report.to_json())
    return 1 if report.failed else 0


def _add_campaign(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "campaign",
        help="many end-to-end (or grid) gas-source searches in parallel → CSV + summary per policy",
        description=(
            "Run every combination of scenarios × policies × starts × seeds as end-to-end missions "
            "(the policy drives the walking robot) and/or grid-environment episodes on the same "
            "maps and starts, in parallel on worker processes or Ray. Writes one CSV row per "
            f"episode to DIR/{CAMPAIGN_CSV} and a summary per policy (success rate, mean overhead "
            "rate, falls) to DIR/results.summary.json."
        ),
    )
    A.add_list(p, "--scenarios", "NAME_OR_PATH", "scenario names or paths")
    A.add_list(p, "--policy", "SPEC", "policy specs (default dqn)", default=["dqn"])
    p.add_argument(
        "--policies",
        dest="policy",
        action=A.DeprecatedAlias,
        new="--policy",
        split=True,
        help=argparse.SUPPRESS,
    )
    p.add_argument(
        "--starts",
        default="all",
        help="comma-separated start names, 'all' (each scenario's named starts), 'random:N' (N "
        "random free start cells per scenario, the same for every policy and mode) or X,Y pairs "
        "separated by ';' (default all)",
    )
    p.add_argument(
        "--seeds", default="0", metavar="LIST", help="seeds: 0-4, 0,3,7 or 2 (default 0)"
    )
    A.add_list(p, "--mode", "MODE", "e2e and/or grid (both: paired episodes; default e2e)", ["e2e"])
    p.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help=f"output folder: {CAMPAIGN_CSV} (one row per episode) and results.summary.json",
    )
    _add_executor(p)
    p.add_argument(
        "--max-steps", type=A.positive_int, default=None, help="decision budget (default 450)"
    )
    p.add_argument(
        "--rough",
        action="store_true",
        help="give scenarios without a [terrain] table rough ground (bumps everywhere)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="keep the episodes already in DIR's table and run only the missing ones",
    )
    A.add_config_options(p, "a mission setting: mission.max_steps=N or mission.rough_default=true")
    add_sensing(p, None)
    p.set_defaults(func=cmd_campaign)


def _campaign_csv(args: argparse.Namespace) -> Path:
    """The CSV path of ``--out``: DIR/results.csv, or the deprecated ``--out FILE.csv``."""
    out = Path(args.out)
    if out.suffix.lower() == ".csv" and not out.is_dir():
        A.deprecated(args.cli_prog, f"--out {out} (a CSV file)", f"--out {out.with_suffix('')}")
        A.check_output(out, "--out", "file")
        return out
    A.check_output(out, "--out", "dir")
    return out / CAMPAIGN_CSV


def _campaign_mission(args: argparse.Namespace) -> tuple[int | None, bool]:
    """``(max_steps, rough)`` from the flags, over ``--config`` / ``--set`` mission settings."""
    # the mission module pulls in numpy: only when the command runs
    from quadgsl.sim.report import mission_config

    controller, mission = A.split_mission(A.settings(args))
    if controller:
        raise QuadgslError(f"{next(iter(controller))}: campaign takes [mission] settings only")
    unsupported = sorted(set(mission) - {"max_steps", "rough_default"})
    if unsupported:
        raise QuadgslError(
            f"mission.{unsupported[0]}: campaign takes mission.max_steps and mission.rough_default"
        )
    cfg = mission_config(mission, args.max_steps, args.rough)
    max_steps = cfg.max_steps if ("max_steps" in mission or args.max_steps is not None) else None
    return max_steps, cfg.rough_default


def _campaign_sensing(args: argparse.Namespace) -> str:
    """The grid episodes' sensing mode: ``--sensing``, checked against the policies' checkpoints
    (``quadgsl.search.sensing.resolve_sensing``; e2e missions sense with the robot's sensors)."""
    if "grid" not in args.mode:
        return args.sensing or "robot"
    # the policies (torch for a DQN): only when the command runs
    from quadgsl.search.policies import make_batch_policy
    from quadgsl.search.sensing import resolve_sensing

    return resolve_sensing(
        args.sensing, {s: make_batch_policy(s) for s in dict.fromkeys(args.policy)}
    )


def cmd_campaign(args: argparse.Namespace) -> int:
    # the campaign engine, mujoco and torch: imported when the command runs
    from quadgsl.experiments.campaign import (
        format_summary,
        make_tasks,
        parse_starts,
        run_campaign,
        validate_tasks,
    )

    csv_path = _campaign_csv(args)
    for spec in args.scenarios:
        A.check_scenario_file(spec, "--scenarios")
    max_steps, rough = _campaign_mission(args)
    tasks = make_tasks(
        args.scenarios,
        args.policy,
        parse_starts(args.starts),
        list(parse_seeds(args.seeds, args.cli_prog)),
        args.mode,
        max_steps,
        rough,
        _campaign_sensing(args),
    )
    A.check_budget(len(tasks), A.MAX_TASKS, "campaign episodes", "use fewer seeds or starts")
    validate_tasks(tasks)
    rows, summary = run_campaign(
        tasks,
        csv_path,
        args.executor,
        args.workers,
        progress=not args.no_progress,
        resume=args.resume,
    )
    print(format_summary(summary))
    print(f"wrote {csv_path} ({len(rows)} episodes) and {csv_path.with_suffix('.summary.json')}")
    if args.json:
        print_json(summary)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``sweep`` and ``campaign``."""
    _add_sweep(subparsers)
    _add_campaign(subparsers)
