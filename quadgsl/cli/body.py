"""``quadgsl walk`` and ``quadgsl posture``: the full-body walking commands."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from quadgsl import QuadgslError, ensure_gl_backend
from quadgsl.cli import args as A
from quadgsl.experiments.executor import default_workers
from quadgsl.io import atomic_path, print_json

SET_HELP = "override a controller parameter, e.g. --set gait.period=0.4 (repeatable)"
#: ``--state``'s choices (quadgsl.sim.localization.STATES, without importing numpy here).
STATE_CHOICES = ("ideal", "estimated")


def add_state_option(p: argparse.ArgumentParser, default: str | None = "estimated") -> None:
    """``--state ideal|estimated``: the truth, or the estimated IMU, velocity (and pose)."""
    shown = default or "the mission config's, estimated"
    p.add_argument(
        "--state",
        default=default,
        choices=STATE_CHOICES,
        help="what the robot knows of itself: ideal (the simulator's truth) or estimated (IMU "
        f"noise and bias, a noisy body velocity and, on missions, a localization error; default "
        f"{shown})",
    )


def _check_terrain(name: str) -> str:
    if name not in ("flat", "rough"):
        raise QuadgslError(f"unknown --terrain {name!r}; choose flat or rough")
    return name


def _walk_seconds(value: float) -> float:
    # the walk module imports numpy and the controller: only when a handler runs
    from quadgsl.sim.walk import WalkParams, check_seconds

    return check_seconds(value, "--seconds", WalkParams().max_seconds)


def controller_config(args: argparse.Namespace, command: str) -> Any:
    """The ControllerConfig of ``--config`` and ``--set`` (``--set`` wins)."""
    # the controller configuration pulls in numpy: only when a handler runs
    from quadgsl.control.config import ControllerConfig

    return ControllerConfig().with_values(A.controller_only(A.settings(args), command))


def add_leg_collisions_option(p: argparse.ArgumentParser) -> None:
    """``--no-leg-collisions``: the robot without its thigh and shank collision capsules."""
    p.add_argument(
        "--no-leg-collisions",
        action="store_true",
        help="drop the legs' collision capsules (thigh, shank): only the feet and the trunk "
        "collide, and the legs pass through obstacles",
    )


def robot_params(args: argparse.Namespace) -> Any:
    """The RobotParams of ``--no-leg-collisions`` (None: the default robot)."""
    if not getattr(args, "no_leg_collisions", False):
        return None
    # the robot parameters pull in numpy: only when a handler runs
    from quadgsl.robot.params import RobotParams

    return RobotParams(leg_collisions=False)


def cmd_walk(args: argparse.Namespace) -> int:
    ensure_gl_backend()  # before mujoco is first imported (the video needs the EGL context)
    # mujoco and the controller: imported when the command runs, not at registration
    from quadgsl.sim.walk import run_walk

    _check_terrain(args.terrain)
    seconds = _walk_seconds(args.seconds)
    A.check_output(args.video, "--video", "file", suffix=".mp4")
    A.check_output(args.log, "--log", "file")
    config = controller_config(args, "walk")
    res = run_walk(
        args.terrain,
        args.command,
        seconds,
        args.seed,
        config=config,
        body_control=not args.no_body_control,
        video=args.video,
        progress=not args.no_progress,
        robot_params=robot_params(args),
        replay=bool(args.log),
        state=args.state,
    )
    m = res.metrics
    if args.log:
        _write_log(args.log, res.logs)
        m["log"] = str(args.log)
        contacts = _write_contact_plot(args.log, res.logs)
        m["files"] = {"log": str(args.log), "contacts": str(contacts)}
    print(
        f"walk {m['terrain']} command {m['commanded']} for {m['sim_seconds']:.1f} s: achieved "
        f"[{m['achieved'][0]:.3f}, {m['achieved'][1]:.3f}, {m['achieved'][2]:.3f}], roll/pitch RMS "
        f"{m['roll_rms_deg']:.2f}/{m['pitch_rms_deg']:.2f} deg, fell={m['fell']}, "
        f"{m['realtime_factor']:.1f}x real time"
    )
    if args.json:
        print_json(m)
    return 0


def _write_log(path: str, logs: dict[str, Any]) -> None:
    # numpy: only when a log is written
    import numpy as np

    with atomic_path(path, suffix=".npz") as tmp:
        np.savez(tmp, **logs)


def contact_plot_path(log: str) -> Path:
    """Where ``walk --log LOG`` writes its contact-schedule plot: ``LOG``'s stem +
    ``_contacts.png``."""
    p = Path(log)
    return p.with_name(p.stem + "_contacts.png")


def _write_contact_plot(log: str, logs: dict[str, Any]) -> Path:
    # matplotlib: only when a log is written
    from quadgsl.sim.plots import plot_contact_schedule

    return plot_contact_schedule(
        contact_plot_path(log),
        logs["replay_t"],
        logs["replay_touch"] > 0.0,
        title="contact schedule (stance bars; duty factor at the right)",
    )


def cmd_posture(args: argparse.Namespace) -> int:
    # mujoco and matplotlib: imported when the command runs
    from quadgsl.sim.posture import run_posture

    seconds = _walk_seconds(args.seconds)
    _check_terrain(args.terrain)
    A.check_output(args.out, "--out", "dir")
    out = run_posture(
        args.out,
        seconds=seconds,
        seed=args.seed,
        config=controller_config(args, "posture"),
        terrain=args.terrain,
        workers=default_workers() if args.workers is None else args.workers,
        progress=not args.no_progress,
    )
    print(f"posture test: wrote {out['png']}, {out['csv']}, {out['json']}")
    for row in out["rows"]:
        print(
            f"  {row['motion']:>8}: roll RMS {row['roll_rms_deg_on']:.2f} vs "
            f"{row['roll_rms_deg_off']:.2f} deg, pitch RMS {row['pitch_rms_deg_on']:.2f} vs "
            f"{row['pitch_rms_deg_off']:.2f} deg (with vs without body control)"
        )
    if args.json:
        print_json(out)
    return 0


def _add_walk(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "walk",
        help="walk the full-body robot with a constant velocity command",
        description="Walk the MuJoCo quadruped under the three-layer controller with a constant "
        "body-frame command; prints metrics (--json: one JSON object as the last line).",
    )
    p.add_argument("--terrain", default="flat", metavar="flat|rough", help="ground (default flat)")
    p.add_argument(
        "--command",
        default=(0.2, 0.0, 0.0),
        type=A.command_vector,
        metavar="VX,VY,WZ",
        help="body-frame command: forward m/s, left m/s, yaw rad/s (default 0.2,0,0; a negative "
        "one as --command -0.15,0,0)",
    )
    p.add_argument("--seconds", default=10.0, type=A.seconds, help="simulated seconds (default 10)")
    p.add_argument(
        "--seed", default=0, type=A.seed, help="terrain bumps and start jitter (default 0)"
    )
    p.add_argument("--no-body-control", action="store_true", help="disable the roll/pitch body PID")
    p.add_argument("--video", default=None, metavar="PATH.mp4", help="write an .mp4 of the walk")
    p.add_argument(
        "--log",
        default=None,
        metavar="PATH",
        help="write the per-step logs and the replay data (.npz; quadgsl replay reads it) and "
        "a contact-schedule plot beside it (LOG_contacts.png)",
    )
    add_leg_collisions_option(p)
    add_state_option(p)
    A.add_config_options(p, SET_HELP)
    p.set_defaults(func=cmd_walk)


def _add_posture(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "posture",
        help="the paper's motion test: roll/pitch with vs without the body controller",
        description="Walk forward, backward, left, right, counter-clockwise and clockwise on rough "
        "ground, each with and without the body controller; writes a six-panel PNG of "
        "roll and pitch over time and CSV/JSON tables of the RMS values.",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--seconds", default=15.0, type=A.seconds, help="simulated seconds per run (default 15)"
    )
    p.add_argument("--seed", default=0, type=A.seed, help="terrain seed (default 0)")
    p.add_argument(
        "--terrain", default="rough", metavar="flat|rough", help="ground (default rough)"
    )
    p.add_argument("--workers", default=None, type=A.positive_int, help=A.WORKERS_HELP)
    A.add_config_options(p, SET_HELP)
    p.set_defaults(func=cmd_posture)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``walk`` and ``posture``."""
    _add_walk(subparsers)
    _add_posture(subparsers)
