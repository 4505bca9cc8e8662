"""``quadgsl train``, ``quadgsl eval`` and ``quadgsl export onnx`` (no torch at registration)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path
from typing import Any

from quadgsl import QuadgslError
from quadgsl.cli import args as A
from quadgsl.io import print_json

#: the ``--policy`` grammar (``quadgsl.search.policy_specs.FULL_GRAMMAR``, kept literal here so
#: that registering the commands imports nothing heavy).
POLICY_HELP = (
    "dqn[:CKPT] | onnx:PATH | sb3:PATH | python:MODULE:CALLABLE | gradient | surge-cast | "
    "surge-spiral | infotaxis | random | dqn-blind[:CKPT] | dqn-zeroed[:CKPT] | coverage"
)
SCENARIO_HELP = "shipped scenario names, field/scenario files, or synthetic:empty|boxes"
#: the ``--sensing`` modes (``quadgsl.search.sensing.SENSING_MODES``, literal: no import here).
SENSING_CHOICES = ("ideal", "robot")


def sensing_mode(text: str) -> str:
    """A ``--sensing`` value (``ideal | robot``); anything else is refused."""
    if text not in SENSING_CHOICES:
        raise argparse.ArgumentTypeError(
            f"unknown sensing mode {text!r}; expected {' | '.join(SENSING_CHOICES)}"
        )
    return text


def add_sensing(p: argparse.ArgumentParser, default: str | None) -> None:
    """The ``--sensing ideal|robot`` option of the grid-environment commands."""
    text = (
        "robot (default): the robot's sensors at e-nose height with noise and dynamics; ideal: "
        "the noise-free cell value at the source height"
        if default
        else "robot | ideal; default: the sensing mode the policies' checkpoints were trained "
        "with, robot when none has a checkpoint (a policy trained with another mode is refused)"
    )
    p.add_argument("--sensing", type=sensing_mode, default=default, metavar="MODE", help=text)


def _add_train(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "train",
        help="train the Dueling DQN on the grid environment",
        description="Train the Dueling DQN on scenario fields; writes checkpoint.pt, policy.pt, "
        "train.csv, eval.csv, curve.png and TensorBoard event files (when the tensorboard "
        "package is installed) under --out.",
    )
    A.add_list(
        p,
        "--scenarios",
        "NAME_OR_PATH",
        f"training scenarios: {SCENARIO_HELP} (with --families: added to the pool)",
        default=[],
    )
    _add_pool_flags(p)
    p.add_argument(
        "--eval-scenarios",
        nargs="*",
        default=[],
        metavar="NAME_OR_PATH",
        help="held-out scenarios evaluated periodically",
    )
    p.add_argument(
        "--steps", type=A.positive_int, default=2_000_000, help="total environment steps (2e6)"
    )
    p.add_argument("--out", required=True, metavar="DIR", help="run folder, e.g. runs/NAME")
    p.add_argument("--resume", action="store_true", help="continue from OUT/checkpoint.pt")
    p.add_argument("--seed", type=A.seed, default=0)
    p.add_argument(
        "--stop-after",
        type=A.positive_int,
        default=None,
        metavar="N",
        help="stop with a checkpoint after N steps (the schedule still spans --steps); "
        "--resume continues",
    )
    p.add_argument(
        "--log-every",
        type=A.positive_int,
        default=None,
        metavar="STEPS",
        help="environment steps between train.csv / TensorBoard rows (default 1000)",
    )
    for flag, kind, text in (
        ("--envs", A.positive_int, "parallel environments (default 32)"),
        ("--eval-every", A.non_negative_int, "steps between held-out evaluations (0: never)"),
        ("--eval-trials", A.positive_int, "trials per held-out scenario per evaluation"),
        ("--checkpoint-every", A.positive_int, "steps between checkpoints"),
        ("--learning-starts", A.non_negative_int, "random steps before learning"),
        ("--buffer", A.positive_int, "replay capacity (transitions)"),
    ):
        p.add_argument(flag, type=kind, default=None, help=text)
    p.add_argument(
        "--no-double-q", action="store_true", help="plain max-Q targets instead of double-Q"
    )
    p.add_argument("--force", action="store_true", help="overwrite a training run already in --out")
    p.add_argument(
        "--dilate", type=A.non_negative_float, default=0.0, help="obstacle dilation radius (m)"
    )
    add_sensing(p, "robot")
    p.set_defaults(func=cmd_train)


def _family_list(text: str) -> list[str]:
    """``--families a,b``: the comma-separated names (checked when the pool is drawn)."""
    names = [t.strip() for t in text.split(",") if t.strip()]
    if not names:
        raise argparse.ArgumentTypeError("expected family names separated by commas")
    return names


def _add_pool_flags(p: argparse.ArgumentParser) -> None:
    """The on-demand training pool, the observation options and the per-episode gain."""
    p.add_argument(
        "--families",
        type=_family_list,
        default=None,
        metavar="F1,F2",
        help="draw a training pool from these scenario families (classic, wide, large, "
        "gaden-like); scenarios are written to OUT/pool/, fields built once into the cache",
    )
    p.add_argument(
        "--pool", type=A.positive_int, default=48, help="scenarios in the pool (default 48)"
    )
    p.add_argument(
        "--pool-seed",
        type=A.seed,
        default=2000,
        help="seed of the first family (family j: +j), never a test or validation seed",
    )
    p.add_argument(
        "--pool-duration",
        type=A.positive_float,
        default=None,
        metavar="S",
        help="simulated time of the pool's scenarios (s; default the family's): cheaper builds",
    )
    p.add_argument(
        "--workers",
        type=A.positive_int,
        default=None,
        help="field-build processes of the pool (default: the cores available to this process)",
    )
    p.add_argument(
        "--coarse",
        type=A.non_negative_int,
        default=0,
        metavar="K",
        help="add a coarse window of K cells per pixel (0: none; 4 covers a 30 m map)",
    )
    p.add_argument(
        "--blind",
        action="store_true",
        help="train without the concentration and wind channels (the dqn-blind reference)",
    )
    p.add_argument(
        "--conc-gain",
        type=float,
        nargs=2,
        default=None,
        metavar=("LO", "HI"),
        help="per-episode concentration factor range, log-uniform (default 1 1: off)",
    )
    p.add_argument(
        "--noise-gain",
        type=float,
        nargs=2,
        default=None,
        metavar=("LO", "HI"),
        help="per-episode factor range on the sensors' noise, log-uniform (robot sensing; "
        "default 1 1: off)",
    )
    p.add_argument(
        "--shaping",
        type=float,
        default=None,
        metavar="KAPPA",
        help="potential-based reward shaping, kappa per decision nearer the goal (training "
        "only; default 0: off; 0.02 is the generalist recipe's)",
    )


def _add_eval(sub: argparse._SubParsersAction) -> None:
    e = sub.add_parser(
        "eval",
        help="evaluate a policy (success rate, steps, overhead rate)",
        description="Run random-start trials of one or more policies on scenarios. Overhead rate "
        "= path length / A* shortest path (successful trials).",
    )
    A.add_list(e, "--policy", "SPEC", f"{POLICY_HELP} (several allowed)", default=["dqn"])
    A.add_list(e, "--scenarios", "NAME_OR_PATH", SCENARIO_HELP)
    e.add_argument("--trials", type=A.positive_int, default=100, help="trials per scenario (100)")
    e.add_argument("--seed", type=A.seed, default=0)
    e.add_argument(
        "--unsafe", action="store_true", help="let policies pick headings into obstacles"
    )
    e.add_argument(
        "--dilate", type=A.non_negative_float, default=0.0, help="obstacle dilation radius (m)"
    )
    e.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="folder for results.csv/.md (one row per policy), trials.csv (one row per trial), "
        "overhead box plot and trajectory plots",
    )
    add_sensing(e, None)
    e.set_defaults(func=cmd_eval)


def _add_export(sub: argparse._SubParsersAction) -> None:
    x = sub.add_parser("export", help="export a trained policy (onnx)")
    xs = x.add_subparsers(dest="export_kind", metavar="KIND")
    o = xs.add_parser("onnx", help="export a DQN checkpoint to ONNX and check it against torch")
    o.add_argument(
        "checkpoint", nargs="?", default=None, help="policy checkpoint (default: the shipped one)"
    )
    o.add_argument("--out", required=True, metavar="FILE.onnx", help="output .onnx file")
    o.add_argument("--seed", type=A.seed, default=0, help="seed of the random check inputs")
    o.set_defaults(func=cmd_export_onnx)

    def show_help(args: argparse.Namespace) -> int:
        x.print_help()
        return 2

    x.set_defaults(func=show_help)


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``train``, ``eval`` and ``export``."""
    _add_train(sub)
    _add_eval(sub)
    _add_export(sub)


def _load_all(specs: list[str], dilate: float, sensing: str) -> list[Any]:
    """The grid maps of ``specs``, sampled at the height of the sensing mode."""
    # numpy and the field loader: imported when a command runs
    from quadgsl.search.maps import load_maps
    from quadgsl.search.sensing import sensing_height

    z = sensing_height(sensing)
    return [load_maps(s, dilate_radius=dilate, z=z) for s in specs]


def _pool_maps(args: argparse.Namespace) -> list[Any]:
    """The grid maps of the ``--families`` pool (none without it); fields built first."""
    if not args.families:
        return []
    # the pool pulls in the scenario generators and the plume builder: imported when asked
    from quadgsl.experiments.executor import default_workers
    from quadgsl.experiments.train_pool import PoolSpec, build_pool, write_pool
    from quadgsl.search.sensing import sensing_height

    spec = PoolSpec(tuple(args.families), args.pool, args.pool_seed, args.pool_duration)
    paths = write_pool(spec, Path(args.out) / "pool")
    maps, _ = build_pool(
        paths,
        args.dilate,
        sensing_height(args.sensing),
        default_workers() if args.workers is None else args.workers,
        not args.no_progress,
    )
    return maps


def cmd_train(args: argparse.Namespace) -> int:
    # torch: imported when the command runs
    from quadgsl.search.dqn import DQNConfig, train
    from quadgsl.search.env import EnvConfig
    from quadgsl.search.obs import ObsConfig
    from quadgsl.search.run_folder import check_run_folder, check_settings

    A.check_output(args.out, "--out", "dir")
    check_run_folder(args.out, args.resume, args.force)
    cfg = DQNConfig(total_steps=args.steps, seed=args.seed)
    over = {
        "num_envs": args.envs,
        "eval_every": args.eval_every,
        "eval_trials": args.eval_trials,
        "checkpoint_every": args.checkpoint_every,
        "learning_starts": args.learning_starts,
        "buffer_size": args.buffer,
        "log_every": args.log_every,
        "shaping": args.shaping,
    }
    cfg = dataclasses.replace(cfg, **{k: v for k, v in over.items() if v is not None})
    if args.no_double_q:
        cfg = dataclasses.replace(cfg, double_q=False)
    if args.conc_gain is not None:
        cfg = dataclasses.replace(cfg, conc_gain=tuple(args.conc_gain))
    if args.noise_gain is not None:
        cfg = dataclasses.replace(cfg, noise_gain=tuple(args.noise_gain))
    obs_cfg = ObsConfig(coarse=args.coarse, blind=args.blind)
    check_settings(cfg, obs_cfg.window, obs_cfg.n_channels)
    if not args.scenarios and not args.families:
        raise QuadgslError("train: give --scenarios, --families, or both")
    for spec in [*args.scenarios, *args.eval_scenarios]:
        A.check_scenario_file(spec, "--scenarios")
    eval_maps = _load_all(args.eval_scenarios, args.dilate, args.sensing)
    train_maps = _pool_maps(args) + _load_all(args.scenarios, args.dilate, args.sensing)
    res = train(
        train_maps,
        eval_maps,
        args.out,
        cfg,
        env_cfg=EnvConfig(sensing=args.sensing),
        obs_cfg=obs_cfg,
        resume=args.resume,
        progress=not args.no_progress,
        stop_after=args.stop_after,
        force=args.force,
    )
    summary = {
        "out": args.out,
        "steps": res.steps,
        "seconds": round(res.seconds, 1),
        "policy": res.policy_path,
        "curve": res.curve_path,
        "final_eval": res.final_eval,
    }
    if args.json:
        print_json(summary)
    else:
        print(json.dumps(summary, indent=1))
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    # torch (the DQN policy) and matplotlib: imported when the command runs
    from quadgsl.search.env import EnvConfig
    from quadgsl.search.eval_trials import write_trials_csv
    from quadgsl.search.evaluate import evaluate_policy
    from quadgsl.search.policies import make_batch_policy
    from quadgsl.search.sensing import resolve_sensing

    A.check_output(args.out, "--out", "dir")
    A.check_budget(
        args.trials * len(args.scenarios) * len(args.policy),
        A.MAX_EPISODES,
        "eval --trials x scenarios x policies",
        "run fewer trials",
    )
    policies = [make_batch_policy(s, seed=args.seed, safe=not args.unsafe) for s in args.policy]
    sensing = resolve_sensing(args.sensing, dict(zip(args.policy, policies)))
    for spec in args.scenarios:
        A.check_scenario_file(spec, "--scenarios", file_name=args.out is not None)
    maps = _load_all(args.scenarios, args.dilate, sensing)
    if args.out:
        for m in maps:
            A.check_file_name(m.name, "scenario")
    summaries, all_trials = [], {}
    for spec, pol in zip(args.policy, policies):
        t0 = time.perf_counter()
        env_cfg = dataclasses.replace(getattr(pol, "env_cfg", None) or EnvConfig(), sensing=sensing)
        s, trials = evaluate_policy(
            pol,
            maps,
            args.trials,
            seed=args.seed,
            env_cfg=env_cfg,
            progress=not args.no_progress,
            record=args.out is not None,
            return_trials=True,
        )
        s["policy"] = spec
        s["seconds"] = round(time.perf_counter() - t0, 2)
        s["scenarios"] = [m.name for m in maps]
        summaries.append(s)
        all_trials[spec] = trials
        if not args.json:
            print(
                f"{spec:14s} success {s['success_rate']:.3f}  mean steps {s['mean_steps']:.1f}  "
                f"overhead median {s['overhead_rate_median']:.2f}  "
                f"upwind success {s['upwind']['success_rate']:.3f}"
            )
    if args.out:
        # matplotlib: only when the plots are written
        from quadgsl.search.eval_report import write_eval_outputs

        write_eval_outputs(args.out, summaries, all_trials, maps)
        write_trials_csv(Path(args.out) / "trials.csv", all_trials, maps, args.seed)
    result = summaries[0] if len(summaries) == 1 else {**summaries[0], "results": summaries}
    if args.json:
        print_json(result)
    return 0


def cmd_export_onnx(args: argparse.Namespace) -> int:
    # torch and onnxruntime: imported when the command runs
    from quadgsl.search.export import export_onnx

    A.check_output(args.out, "--out", "file")
    res = export_onnx(args.checkpoint, args.out, seed=args.seed)
    if args.json:
        print_json(res)
    else:
        print(
            f"wrote {res['out']} (max |onnx − torch| = {res['max_abs_diff']:.2e}, "
            f"same actions: {res['same_actions']})"
        )
    return 0
