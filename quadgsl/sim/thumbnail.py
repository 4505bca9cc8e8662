"""The robot model's thumbnail: ``scene.xml`` at the ``home`` keyframe, settled, rendered offscreen.

python -m quadgsl.sim.thumbnail assets/mjcf/quadgsl_servo/thumbnail.png
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from quadgsl import ensure_gl_backend
from quadgsl.io import atomic_path
from quadgsl.robot.model import SCENE_XML


def render_thumbnail(
    path: str | Path, width: int = 320, height: int = 240, settle_s: float = 0.5
) -> Path:
    """Write a PNG of the stand-alone scene standing at ``home`` after ``settle_s`` seconds."""
    ensure_gl_backend()
    import mujoco  # local: after choosing the GL backend
    from PIL import Image  # local: Pillow (matplotlib's dependency), only for the PNG

    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_step(model, data, int(round(settle_s / model.opt.timestep)))
    cam = mujoco.MjvCamera()
    cam.lookat[:] = data.xpos[model.body("trunk").id] - np.array([0.0, 0.0, 0.05])
    cam.distance, cam.azimuth, cam.elevation = 0.75, 145.0, -20.0
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        renderer.update_scene(data, cam)
        frame = renderer.render()
    with atomic_path(path, suffix=".png") as tmp:
        Image.fromarray(frame).save(tmp, format="PNG", optimize=True)
    return Path(path)


if __name__ == "__main__":  # pragma: no cover - a maintenance command
    print(render_thumbnail(sys.argv[1] if len(sys.argv) > 1 else "thumbnail.png"))
