"""Replay speed: re-rendering and re-simulating a logged walk.

Measures, in one run, on a rough-ground walk of ``--seconds`` recorded with the replay data:
- re-render: ``render_replay`` at 640 x 480 and 30 fps (state from the log, ``mj_forward``,
  overlay, x264 encoding) — frames per second of wall time (target >= 30);
- render only: the same frames without the log, overlay and encoding, frames per second, and the
  ratio of the two;
- the re-render's CPU cost: frames per CPU second (this process + ffmpeg), which the machine's
  load does not change;
- re-simulation: ``resimulate`` from the logged initial state and servo targets — real-time
  factor and the largest trunk deviation from the log (m).
The machine's load average is printed with the figures.

    python benchmarks/bench_replay.py                 # 20 s walk (~40 s)
    python benchmarks/bench_replay.py --seconds 5     # quicker

Prints a table and, as the last line, one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


def _cpu() -> float:
    """CPU seconds of this process and its finished children (ffmpeg): the cost without the
    waiting that other jobs on the machine cause."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--seconds", type=float, default=20.0, help="walk length (s, default 20)")
    p.add_argument("--fps", type=float, default=30.0, help="video frame rate (default 30)")
    p.add_argument("--json", action="store_true", help="(the JSON line is always printed)")
    args = p.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    from quadgsl.sim.render import VideoRecorder
    from quadgsl.sim.replay import resimulate, run_from_arrays
    from quadgsl.sim.replay_video import ReplayVideoParams, frame_indices, render_replay
    from quadgsl.sim.walk import run_walk

    load0 = os.getloadavg()
    walk = run_walk("rough", (0.2, 0.0, 0.0), args.seconds, 0, replay=True)
    run = run_from_arrays(walk.logs)
    world = run.build_world()
    c0 = _cpu()
    with tempfile.TemporaryDirectory() as td:
        res = render_replay(run, Path(td) / "r.mp4", ReplayVideoParams(fps=args.fps), world=world)
    replay_cpu = _cpu() - c0
    idx = frame_indices(run.t, args.fps, 1.0)
    with VideoRecorder(world) as rec:
        rec.render()
        t0 = time.perf_counter()
        for i in idx:
            world.data.qpos[:] = run.qpos[i]
            rec.render()
        render_only = len(idx) / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    trunk = resimulate(run)[1]
    resim_wall = time.perf_counter() - t0
    logged = np.column_stack([walk.logs[k] for k in ("x", "y", "z")])
    out = {
        "walk_seconds": args.seconds,
        "frames": res["frames"],
        "replay_frames_per_wall_s": round(res["frames_per_wall_second"], 1),
        "render_only_frames_per_wall_s": round(render_only, 1),
        "replay_over_render_only": round(res["frames_per_wall_second"] / render_only, 3),
        "replay_frames_per_cpu_s": round(res["frames"] / replay_cpu, 1),
        "resim_realtime_factor": round(args.seconds / resim_wall, 1),
        "resim_max_trunk_error_m": float(np.abs(trunk - logged).max()),
        "loadavg_before": [round(v, 2) for v in load0],
        "loadavg_after": [round(v, 2) for v in os.getloadavg()],
        "cpus": os.cpu_count(),
    }
    print(
        f"replay {out['frames']} frames: {out['replay_frames_per_wall_s']} frames/s of wall time "
        f"(render only {out['render_only_frames_per_wall_s']}, ratio "
        f"{out['replay_over_render_only']}; {out['replay_frames_per_cpu_s']} frames per CPU "
        f"second); re-simulation {out['resim_realtime_factor']}x real "
        f"time, max trunk deviation {out['resim_max_trunk_error_m']:.3g} m; load "
        f"{out['loadavg_before']} -> {out['loadavg_after']}"
    )
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
