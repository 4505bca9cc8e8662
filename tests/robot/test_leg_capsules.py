"""Leg collision capsules: shins and thighs meet blocks (on by default, switchable), and a start
inside an obstacle is refused."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.robot.params import LEGS, RobotParams
from quadgsl.robot.world import build_world
from quadgsl.terrain import TerrainSpec
from quadgsl.terrain.placed import PlacedMesh


def _push_into_block(
    leg_collisions: bool,
    block: tuple[float, float, float, float, float] = (0.75, 1.0, 0.06, 0.6, 0.0),
    height: float = 0.12,
    force: tuple[int, float] = (0, -15.0),
    steps: int = 400,
) -> tuple[set[str], np.ndarray]:
    """Push the standing robot (start (1, 1), facing +x) with ``force = (axis, N)`` on the trunk
    for ``steps`` physics steps into a block (default: 0.12 m behind its rear knees); the robot
    geoms that touched the block and the final trunk position."""
    t = TerrainSpec(size=(2, 2), boxes=(block,), box_heights=(height,))
    w = build_world(t, start=(1.0, 1.0, 0.0), params=RobotParams(leg_collisions=leg_collisions))
    w.settle(0.3)
    box = w.geom_id("box0")
    touched: set[str] = set()
    for _ in range(steps):
        w.data.xfrc_applied[w.trunk_body_id, force[0]] = force[1]
        mujoco.mj_step(w.model, w.data)
        for c in w.data.contact[: w.data.ncon]:
            if box in (c.geom1, c.geom2):
                other = c.geom2 if c.geom1 == box else c.geom1
                touched.add(mujoco.mj_id2name(w.model, mujoco.mjtObj.mjOBJ_GEOM, other))
    return touched, w.trunk_position()


def test_a_leg_pushed_into_a_block_makes_contact_and_stops_the_robot():
    touched, trunk = _push_into_block(leg_collisions=True)
    assert any(n.endswith(("RL_thigh_capsule", "RR_thigh_capsule")) for n in touched), touched
    assert trunk[0] > 0.9  # held by the block in front of its knees
    assert trunk[2] < 0.22  # still standing on the floor


def test_without_leg_capsules_the_legs_pass_through_the_block():
    touched, trunk = _push_into_block(leg_collisions=False)
    assert not any("capsule" in n for n in touched)
    assert trunk[0] < 0.85  # pushed over the block: only the trunk met it


def test_shins_pushed_sideways_into_a_low_block_meet_it():
    """12 N to the left for 1 s into a 9 cm block 3.5 cm beyond the left feet: the shanks meet it
    and hold the robot; without capsules the feet climb onto it and the robot is pushed over."""

    def low(legs: bool) -> tuple[set[str], np.ndarray]:
        return _push_into_block(legs, (1.0, 1.195, 0.8, 0.1, 0.0), 0.09, (1, 12.0), 500)

    touched, trunk = low(True)
    assert {n.split("/")[-1] for n in touched} >= {"FL_shank_capsule", "RL_shank_capsule"}
    assert trunk[1] < 1.08
    touched, trunk = low(False)
    assert not any("capsule" in n for n in touched) and trunk[1] > 1.2


def test_leg_capsules_are_in_the_world_only_when_on():
    on = build_world(params=RobotParams())
    off = build_world(params=RobotParams(leg_collisions=False))
    for leg in LEGS:
        for part in ("thigh", "shank"):
            g = on.geom_id(f"{leg}_{part}_capsule")
            assert on.model.geom_contype[g] == 0 and on.model.geom_conaffinity[g] == 1
            with pytest.raises(QuadgslError):
                off.geom_id(f"{leg}_{part}_capsule")
    assert on.model.ngeom == off.model.ngeom + 8


def test_standing_capsules_do_not_touch_the_ground():
    w = build_world(TerrainSpec(size=(4, 4), kind="rough", seed=2))
    w.settle(1.0)
    names = {
        mujoco.mj_id2name(w.model, mujoco.mjtObj.mjOBJ_GEOM, g)
        for c in w.data.contact[: w.data.ncon]
        for g in (c.geom1, c.geom2)
    }
    assert not any("capsule" in str(n) for n in names)
    assert w.foot_contacts().all()


def test_a_start_inside_a_block_or_a_mesh_is_refused_naming_both(tmp_path):
    t = TerrainSpec(size=(3, 3), boxes=((1.5, 1.5, 0.05, 0.4, 0.0),), box_heights=(0.3,))
    with pytest.raises(QuadgslError, match=r"start \(1.5, 1.5.*inside box 0"):
        build_world(t, start=(1.5, 1.5, 0.0))
    build_world(t, start=(0.6, 1.5, 0.0))  # clear of it
    stl = tmp_path / "post.stl"
    _write_box_stl(stl, (1.45, 1.45, 0.0), (1.55, 1.55, 0.5))
    t = TerrainSpec(size=(3, 3), meshes=(PlacedMesh(str(stl), size=(3, 3)),))
    with pytest.raises(QuadgslError, match=r"inside mesh .*post\.stl"):
        build_world(t, start=(1.5, 1.4, 0.0))


def _write_box_stl(path, lo, hi) -> None:
    """An ASCII STL of the axis-aligned box ``lo``–``hi`` (m)."""
    import trimesh  # local: test helper only

    box = trimesh.creation.box(bounds=np.array([lo, hi]))
    box.export(path, file_type="stl_ascii")
