"""Re-rendering a recorded run offscreen (``quadgsl replay LOG --video FILE``).

The world is rebuilt from the log's meta (:meth:`quadgsl.sim.replay.ReplayRun.build_world`); each
video frame takes the logged state nearest its time (``qpos``, ``qvel``, then ``mj_forward``: no
physics is stepped), so a replay shows exactly what was logged even where the model has changed
since. The overlay gives the run's time, the trunk speed and the feet in contact.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl import QuadgslError
from quadgsl.sim.overlay import draw_panel
from quadgsl.sim.replay import ReplayRun

LEGS = ("FL", "FR", "RL", "RR")


@dataclass(frozen=True)
class ReplayVideoParams:
    """Size, rate and pace of a replay video."""

    width: int = 640  # px
    height: int = 480  # px
    fps: float = 30.0  # video frames per second
    #: Simulated seconds per video second (1 = real time; a mission log plays faster at 5).
    speed: float = 1.0


def frame_indices(t: np.ndarray, fps: float, speed: float) -> np.ndarray:
    """Indices into the logged times ``t (N,)`` of each video frame: the last logged tick at or
    before the frame's time (frames every ``speed / fps`` simulated seconds from ``t[0]``)."""
    if len(t) == 0:
        return np.zeros(0, dtype=int)
    n = int(np.floor((t[-1] - t[0]) * fps / speed + 1e-9)) + 1
    times = t[0] + np.arange(n) * speed / fps
    return np.clip(np.searchsorted(t, times + 1e-9, side="right") - 1, 0, len(t) - 1)


def render_replay(
    run: ReplayRun,
    path: str | Path,
    params: ReplayVideoParams = ReplayVideoParams(),
    world: Any = None,
) -> dict[str, Any]:
    """Write the MP4 of ``run`` to ``path`` (atomically); returns ``{"video", "frames",
    "render_seconds", "frames_per_wall_second", "model_matches"}`` (render time excludes the world
    build)."""
    import mujoco  # local: after quadgsl.robot.world chose the GL backend (see there)

    from quadgsl.sim.render import VideoRecorder  # local: an OpenGL context, only for a video

    if params.fps <= 0 or params.speed <= 0:
        raise QuadgslError(f"replay fps and speed must be positive, got {params}")
    if len(run.t) == 0:
        raise QuadgslError(f"{run.path or 'log'}: no logged state to replay")
    world = run.build_world() if world is None else world
    m, d = world.model, world.data
    if run.qpos.shape[1] != m.nq:
        raise QuadgslError(
            f"{run.path}: logged qpos has {run.qpos.shape[1]} entries, the rebuilt model {m.nq}"
        )
    matches = run.same_model(world)
    idx = frame_indices(run.t, params.fps, params.speed)
    kind = run.meta.get("kind", "run")
    t_launch = float(run.meta.get("launch_t", 0.0))
    state = {"i": 0}

    def overlay(frame: np.ndarray) -> None:
        i = state["i"]
        feet = " ".join(leg if c else "--" for leg, c in zip(LEGS, run.touch[i] > 0.0))
        v = run.qvel[i, :2]
        draw_panel(
            frame,
            [
                f"replay of a {kind}: t = {run.t[i] - t_launch:7.2f} s",
                f"trunk speed {float(np.hypot(*v)):.2f} m/s",
                f"stance: {feet}",
            ],
        )

    rec = VideoRecorder(world, params.width, params.height, fps=params.fps)
    rec.overlay(overlay)
    try:
        t0 = time.perf_counter()
        for i in idx:
            state["i"] = int(i)
            d.qpos[:] = run.qpos[i]
            d.qvel[:] = run.qvel[i]
            mujoco.mj_forward(m, d)
            rec.capture()
        rec.save(path)
        wall = time.perf_counter() - t0
    finally:
        rec.close()
    return {
        "video": str(path),
        "frames": int(len(idx)),
        "render_seconds": wall,
        "frames_per_wall_second": len(idx) / wall if wall > 0 else float("inf"),
        "model_matches": bool(matches),
    }
