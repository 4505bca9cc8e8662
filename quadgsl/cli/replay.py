"""``quadgsl replay`` (re-render or re-simulate a recorded run) and ``quadgsl view`` (MuJoCo's
interactive viewer on a scenario's world)."""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import Any

from quadgsl import QuadgslError, ensure_gl_backend
from quadgsl.cli import args as A
from quadgsl.io import print_json


def default_video(log: str) -> Path:
    """``replay LOG`` writes ``LOG``'s stem + ``_replay.mp4`` beside it unless ``--video``."""
    p = Path(log)
    return p.with_name(p.stem + "_replay.mp4")


def cmd_replay(args: argparse.Namespace) -> int:
    ensure_gl_backend()  # before mujoco is first imported: offscreen EGL
    # mujoco and the replay modules: imported when the command runs
    from quadgsl.sim.replay import load_run, resimulate
    from quadgsl.sim.replay_video import ReplayVideoParams, render_replay

    run = load_run(args.log)
    out: dict[str, Any] = {"log": str(args.log), "kind": run.meta.get("kind"), "ticks": len(run.t)}
    if args.check:
        qpos, _ = resimulate(run)
        err = float(abs(qpos[:, :3] - run.qpos[:, :3]).max()) if len(qpos) else 0.0
        out["resim_max_trunk_error_m"] = err
        print(f"re-simulated {len(run.ctrl)} control periods: max trunk deviation {err:.3g} m")
    if args.check and args.video is None:
        if args.json:
            print_json(out)
        return 0
    video = Path(args.video) if args.video else default_video(args.log)
    A.check_output(video, "--video", "file", suffix=".mp4")
    speed = args.speed if args.speed else (5.0 if run.meta.get("kind") == "mission" else 1.0)
    res = render_replay(run, video, ReplayVideoParams(fps=args.fps, speed=speed))
    out.update(res)
    note = "" if res["model_matches"] else " (the model differs from the recorded one)"
    print(
        f"replay: wrote {video} ({res['frames']} frames, "
        f"{res['frames_per_wall_second']:.1f} frames/s of wall time){note}"
    )
    if args.json:
        print_json(out)
    return 0


def view_world(spec: str) -> tuple[Any, Any]:
    """The world ``quadgsl view`` shows: ``flat`` / ``rough`` (a 6 m map), a scenario (its map
    and obstacles, the robot at its first named start) or a replay log (its recorded world)."""
    from quadgsl.robot.world import build_world  # local: mujoco
    from quadgsl.terrain.spec import TerrainSpec

    if spec in ("flat", "rough"):
        return build_world(TerrainSpec(kind=spec)), None
    if spec.endswith(".npz"):
        from quadgsl.sim.replay import load_run  # local: mujoco

        run = load_run(spec)
        return run.build_world(), run
    from quadgsl.scenario import load_scenario  # local: TOML parsing on demand
    from quadgsl.sim.mission_setup import terrain_for_scenario  # local: mujoco

    A.check_scenario_file(spec, "SCENARIO")
    scenario = load_scenario(spec)
    starts = dict(getattr(scenario, "starts", {}) or {})
    lx, ly = scenario.size
    x, y = next(iter(starts.values())) if starts else (lx / 2, ly / 2)
    return build_world(terrain_for_scenario(scenario), start=(float(x), float(y), 0.0)), None


def cmd_view(args: argparse.Namespace) -> int:
    from quadgsl.envs.render import has_display  # local: numpy, only when the command runs

    if not has_display():
        raise QuadgslError(
            "quadgsl view needs a display (DISPLAY / WAYLAND_DISPLAY is not set); on a headless "
            "machine render offscreen instead: quadgsl replay LOG --video FILE"
        )
    os.environ.setdefault("MUJOCO_GL", "glfw")  # the viewer's window, not the offscreen EGL
    import mujoco  # local: heavy, and only with a display
    import mujoco.viewer  # local: the interactive viewer (GLFW)

    world, run = view_world(args.scenario)
    m, d = world.model, world.data
    with mujoco.viewer.launch_passive(m, d) as viewer:
        i = 0
        while viewer.is_running():
            t0 = time.perf_counter()
            if run is not None and len(run.t):
                d.qpos[:] = run.qpos[i % len(run.t)]
                mujoco.mj_forward(m, d)
                i += 1
                dt = float(run.meta.get("dt", 0.01)) * int(run.meta.get("state_every", 1))
            else:
                mujoco.mj_step(m, d)  # the robot stands at its servo targets
                dt = float(m.opt.timestep)
            viewer.sync()
            time.sleep(max(0.0, dt - (time.perf_counter() - t0)))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``replay`` and ``view``."""
    p = subparsers.add_parser(
        "replay",
        help="re-render a recorded walk or mission offscreen (or re-simulate it: --check)",
        description="Read the replay data of a walk log (quadgsl walk --log) or a mission.npz "
        "(quadgsl run --out), rebuild its world and render the logged states to an MP4 "
        "offscreen (EGL); --check re-simulates the run from its initial state and recorded servo "
        "targets and reports the largest trunk deviation.",
    )
    p.add_argument("log", metavar="LOG", help="walk log or mission.npz with replay data")
    p.add_argument(
        "--video", default=None, metavar="FILE.mp4", help="output (default LOG_replay.mp4)"
    )
    p.add_argument("--fps", type=A.positive_float, default=30.0, help="frames/s (default 30)")
    p.add_argument(
        "--speed",
        type=A.positive_float,
        default=None,
        help="simulated seconds per video second (default 1 for a walk, 5 for a mission)",
    )
    p.add_argument(
        "--check", action="store_true", help="re-simulate and report the trunk deviation"
    )
    p.set_defaults(func=cmd_replay)
    v = subparsers.add_parser(
        "view",
        help="open MuJoCo's interactive viewer on a scenario's world (needs a display)",
        description="Open MuJoCo's passive viewer on SCENARIO's world: flat, rough, a scenario "
        "name / TOML (its map, blocks and rough ground, the robot standing at its first start) or "
        "a replay log (.npz: the logged run played back). Exits non-zero without a display.",
    )
    v.add_argument("scenario", metavar="SCENARIO", help="flat | rough | scenario | LOG.npz")
    v.set_defaults(func=cmd_view)


def add_video_option(parser: argparse.ArgumentParser) -> None:
    """``--video FILE.mp4`` (and ``--video-from`` / ``--video-to`` field seconds) for ``fields
    show``: the plume alone over time (:func:`write_field_video`)."""
    parser.add_argument(
        "--video",
        default=None,
        metavar="FILE.mp4",
        help="write a top-down MP4 of the field's filaments over time",
    )
    parser.add_argument(
        "--video-from", type=A.non_negative_float, default=0.0, help="first field second (0)"
    )
    parser.add_argument(
        "--video-to", type=A.positive_float, default=None, help="last field second (its end)"
    )


def write_field_video(field: Any, args: argparse.Namespace) -> dict[str, Any] | None:
    """Write ``args.video`` for ``field`` (a loaded Field) when asked; returns the video's summary
    (:func:`quadgsl.sim.plume_video.write_plume_video`) or None."""
    if not getattr(args, "video", None):
        return None
    A.check_output(args.video, "--video", "file", suffix=".mp4")
    # the video writer (mediapy, Pillow): only when a video is asked for
    from quadgsl.sim.plume_video import write_plume_video

    return write_plume_video(field, args.video, args.video_from, args.video_to)
