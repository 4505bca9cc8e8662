"""The robot model as a Menagerie user loads it: the `home` keyframe in robot.xml stands, the
LICENSE, CHANGELOG, thumbnail and the README's MuJoCo requirement are there."""

from __future__ import annotations

import mujoco
import numpy as np

from quadgsl.robot.model import MJCF_DIR, ROBOT_XML, SCENE_XML
from quadgsl.robot.world import build_world


def test_home_keyframe_stands_for_one_second():
    m = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    z0 = float(d.qpos[2])
    trunk = m.body("trunk").id
    lowest = z0
    for _ in range(int(round(1.0 / m.opt.timestep))):
        mujoco.mj_step(m, d)
        lowest = min(lowest, float(d.xpos[trunk, 2]))
    tilt = np.degrees(np.arccos(np.clip(d.xmat[trunk][8], -1, 1)))
    assert lowest > z0 - 0.01  # < 1 cm sag
    assert tilt < 1.0
    assert np.abs(d.qvel).max() < 0.05  # at rest
    touch = [m.sensor(f"{leg}_contact").adr[0] for leg in ("FL", "FR", "RL", "RR")]
    assert np.all(d.sensordata[touch] > 0)  # four feet down


def test_the_robot_file_alone_has_the_keyframe():
    m = mujoco.MjModel.from_xml_path(str(ROBOT_XML))
    assert m.nkey == 1 and m.key("home").qpos.shape == (m.nq,)
    np.testing.assert_allclose(m.key("home").ctrl, np.tile([0.0, 0.8, -1.5], 4))


def test_build_world_keeps_the_keyframe_consistent():
    w = build_world()
    assert w.model.nkey == 1 and w.model.key_qpos.shape == (1, w.model.nq)


def test_menagerie_files():
    for name in ("LICENSE", "CHANGELOG.md", "thumbnail.png", "README.md"):
        assert (MJCF_DIR / name).is_file(), name
    png = (MJCF_DIR / "thumbnail.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) < 100_000
    assert "Requires MuJoCo ≥" in (MJCF_DIR / "README.md").read_text()
