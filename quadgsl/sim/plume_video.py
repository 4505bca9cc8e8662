"""The plume alone over time: a top-down MP4 of a field's stored filaments (``fields show
--video``).

Each frame is the room seen from above (:class:`quadgsl.sim.minimap.Minimap`: walls, obstacles,
inlet blue, outlet orange, source red) with every filament the field stores at the frame's time
(``Field.filaments(t)``, a snapshot every ``snapshot_dt``; evenly subsampled past
``max_filaments``) and a panel with the field time and the filament count. No MuJoCo is needed.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl import QuadgslError
from quadgsl.io import atomic_path
from quadgsl.sim.minimap import Minimap, MinimapStyle
from quadgsl.sim.overlay import draw_panel


@dataclass(frozen=True)
class PlumeVideoParams:
    """Size and pace of a plume video."""

    width: int = 640  # px of the map's longest side (even: x264 needs even sizes)
    fps: float = 20.0  # video frames per second
    speed: float = 10.0  # field seconds per video second
    max_filaments: int = 5000  # drawn per frame (evenly subsampled beyond)
    cell: float = 0.05  # m: the obstacle raster of the map
    dot_px: int = 2  # filament squares are 2·dot_px + 1 px


def plume_frames_times(duration_s: float, t0: float, t1: float | None, p: PlumeVideoParams) -> Any:
    """The field times (s) of the frames from ``t0`` to ``t1`` (default the field's duration)."""
    end = float(duration_s) if t1 is None else float(t1)
    if not (0.0 <= t0 < end):
        raise QuadgslError(f"plume video: need 0 <= start < end, got start {t0}, end {end}")
    n = int(np.floor((end - t0) * p.fps / p.speed + 1e-9)) + 1
    return t0 + np.arange(n) * p.speed / p.fps


def write_plume_video(
    field: Any,
    path: str | Path,
    t0: float = 0.0,
    t1: float | None = None,
    params: PlumeVideoParams = PlumeVideoParams(),
) -> dict[str, Any]:
    """Write the top-down MP4 of ``field``'s filaments (a :class:`quadgsl.plume.field.Field`)
    from field time ``t0`` to ``t1`` s (default: its duration) to ``path`` (atomically); returns
    ``{"video", "frames", "fps", "field_seconds", "max_filaments_in_a_frame"}``."""
    import mediapy  # local: optional video dependency

    from quadgsl.sim.render import ffmpeg_ready  # local: pulls in mujoco; only for a video

    if params.fps <= 0 or params.speed <= 0 or params.width < 16:
        raise QuadgslError(f"plume video: fps, speed must be positive and width >= 16: {params}")
    if Path(path).suffix.lower() != ".mp4":
        raise QuadgslError(f"plume video {path}: expected a .mp4 file name")
    sc = field.scenario
    times = plume_frames_times(field.duration_s, t0, t1, params)
    mm = Minimap(
        sc.size,
        field.occupancy(params.cell, 0.0),
        params.cell,
        getattr(sc, "inlet", None),
        getattr(sc, "outlet", None),
        np.asarray(field.source, dtype=float)[:2],
        MinimapStyle(width=params.width, margin=0, opening_px=6),
    )
    w, h = mm.w - mm.w % 2, mm.h - mm.h % 2
    ffmpeg_ready()
    most = 0
    tmpdir = tempfile.mkdtemp(prefix="quadgsl_plume_video_")
    try:
        tmp = Path(tmpdir) / "plume.mp4"
        with mediapy.VideoWriter(tmp, shape=(h, w), fps=params.fps) as writer:
            for t in times:
                fil = np.asarray(field.filaments(float(t)), dtype=float).reshape(-1, 4)
                if len(fil) > params.max_filaments:
                    pick = np.linspace(0, len(fil) - 1, params.max_filaments).round().astype(int)
                    fil = fil[pick]
                most = max(most, len(fil))
                frame = np.array(mm.image(fil[:, :2], dot_px=params.dot_px))[:h, :w]
                draw_panel(frame, [f"field time {t:6.1f} s", f"{len(fil)} filaments"])
                writer.add_image(frame)
        with atomic_path(path) as out:
            shutil.move(str(tmp), out)
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)
    return {
        "video": str(path),
        "frames": int(len(times)),
        "fps": float(params.fps),
        "field_seconds": [float(times[0]), float(times[-1])],
        "max_filaments_in_a_frame": int(most),
    }
