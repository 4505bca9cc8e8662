"""``quadgsl run`` and ``quadgsl demo``: the end-to-end gas-source search from the command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from quadgsl.cli import args as A
from quadgsl.cli.body import add_leg_collisions_option, add_state_option, robot_params
from quadgsl.cli.search import POLICY_HELP
from quadgsl.io import print_json

#: The README's main job: the shipped rugged lab (the paper's real experiment re-created).
DEMO_SCENARIO = "lab"
#: The shipped Dueling DQN checkpoint.
DEMO_POLICY = "dqn"
#: The lab start the demo searches from: the paper's Exp. 1 (downwind corner, across the rough
#: ground to the source) shows the walking robot on uneven ground and the plume tracking.
DEMO_START = "exp1"

SET_HELP = (
    "override a mission parameter (mission.speed=0.15, mission.dwell_s=1) or a controller "
    "parameter (gait.period=0.35) of the walking robot; repeatable"
)


def _add_run(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "run",
        help="end-to-end gas-source search: a policy drives the walking robot on a rugged map",
        description=(
            "Run one end-to-end search: the robot stands at START on the scenario's rugged map, "
            "the policy picks a heading per cell from the robot's own sensor history and the robot "
            "walks to the next cell centre under the full-body controller while the gas sensor and "
            "anemometer sample the plume field at the sensor sites. Writes a video (--video) and "
            "plots + metrics (--out)."
        ),
    )
    p.add_argument(
        "--scenario",
        required=True,
        help="scenario name (scenarios/NAME.toml) or a TOML / field .npz path",
    )
    p.add_argument("--policy", default="dqn", help=f"{POLICY_HELP} (default dqn)")
    p.add_argument(
        "--start", required=True, help="X,Y in metres or a named start of the scenario (e.g. exp1)"
    )
    p.add_argument(
        "--seed", type=A.seed, default=0, help="seed of sensor noise and policy randomness"
    )
    p.add_argument("--video", default=None, metavar="PATH.mp4", help="write an MP4 of the run here")
    p.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="folder for plots (trajectory, distance, concentration), mission.npz and metrics.json",
    )
    p.add_argument(
        "--max-steps",
        type=A.positive_int,
        default=None,
        help="decision budget (default 450, the grid environment's)",
    )
    p.add_argument(
        "--rough",
        action="store_true",
        help="give a scenario without a [terrain] table rough ground (bumps everywhere)",
    )
    _add_sensing(p)
    add_leg_collisions_option(p)
    add_state_option(p, default=None)
    A.add_config_options(p, SET_HELP)
    p.set_defaults(func=cmd_run)


def _add_sensing(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--sensing",
        choices=("robot", "ideal"),
        default=None,
        help="the baselines' sensor constants: robot (default: detection threshold from the "
        "robot's gas sensor, infotaxis's plume model from the scenario, as in the grid "
        "environment) | ideal (the fixed 0.2 ppm threshold); the same as --set "
        "mission.sensing=MODE",
    )


def _add_demo(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="the main job: the shipped policy finds the gas source in the rugged lab",
        description=(
            f"Load the default rugged scenario ({DEMO_SCENARIO}) and the shipped {DEMO_POLICY} "
            f"policy, run the end-to-end search from start {DEMO_START}, write the video, plots "
            "and metrics to --out and print where they are."
        ),
    )
    p.add_argument(
        "--out", default="results", metavar="DIR", help="output folder (default results/)"
    )
    p.add_argument(
        "--start", default=DEMO_START, help=f"lab start (exp1..exp4 or X,Y; default {DEMO_START})"
    )
    p.add_argument("--policy", default=DEMO_POLICY, help=f"{POLICY_HELP} (default {DEMO_POLICY})")
    p.add_argument("--seed", type=A.seed, default=0, help="seed (default 0)")
    p.add_argument("--no-video", action="store_true", help="skip the video (faster)")
    add_state_option(p, default=None)
    _add_sensing(p)
    p.set_defaults(func=cmd_demo)


def _mission_settings(args: argparse.Namespace) -> tuple[dict[str, Any], Any]:
    """``(mission overrides, ControllerConfig or None)`` from ``--config`` and ``--set``."""
    controller, mission = A.split_mission(A.settings(args))
    for name in ("state", "sensing"):  # --state / --sensing win over mission.state / .sensing
        if getattr(args, name, None) is not None:
            mission[name] = getattr(args, name)
    if not controller:
        return mission, None
    # the controller configuration pulls in numpy: only when a handler runs
    from quadgsl.control.config import ControllerConfig

    return mission, ControllerConfig().with_values(controller)


def cmd_run(args: argparse.Namespace) -> int:
    # mujoco, the plume field and matplotlib: imported when the command runs
    from quadgsl.sim.report import run_and_save

    A.check_output(args.out, "--out", "dir")
    A.check_output(args.video, "--video", "file", suffix=".mp4")
    A.check_scenario_file(args.scenario, "--scenario")
    mission, controller = _mission_settings(args)
    _, metrics, files = run_and_save(
        args.scenario,
        args.policy,
        args.start,
        args.seed,
        args.out,
        args.video,
        args.max_steps,
        progress=not args.no_progress,
        rough=args.rough,
        mission=mission,
        controller_config=controller,
        robot_params=robot_params(args),
    )
    _print_summary(metrics, files)
    if args.json:
        print_json(metrics)
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    # mujoco, the plume field and matplotlib: imported when the command runs
    from quadgsl.sim.report import run_and_save

    out = A.check_output(args.out, "--out", "dir") or Path(args.out)
    video = None if args.no_video else out / "demo.mp4"
    mission, _ = _mission_settings(args)
    print(
        f"quadgsl demo: scenario {DEMO_SCENARIO}, policy {args.policy}, start {args.start} "
        f"(video, plots and metrics → {out}/)",
        file=sys.stderr,
    )
    _, metrics, files = run_and_save(
        DEMO_SCENARIO,
        args.policy,
        args.start,
        args.seed,
        out,
        video,
        progress=not args.no_progress,
        prefix="demo_",
        mission=mission,
    )
    _print_summary(metrics, files)
    if args.json:
        print_json(metrics)
    return 0


def _print_summary(m: dict[str, Any], files: dict[str, str]) -> None:
    def fmt(v: Any, spec: str) -> str:
        return "n/a" if v is None else format(v, spec)

    status = "FOUND the source" if m["success"] else f"did not find the source ({m['reason']})"
    print(
        f"{m['scenario']} / {m['policy']} / start {m['start_name']}: {status} after {m['steps']} "
        f"decisions, {fmt(m['sim_seconds'], '.1f')} s simulated in "
        f"{fmt(m['wall_seconds'], '.1f')} s; path {fmt(m['path_length_m'], '.2f')} m, overhead "
        f"rate {fmt(m['overhead_rate'], '.2f')}, final distance "
        f"{fmt(m['final_distance_m'], '.2f')} m, fell: {m['fell']}"
    )
    for kind, path in files.items():
        print(f"  {kind:13s} {path}")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``run`` and ``demo``."""
    _add_run(subparsers)
    _add_demo(subparsers)
