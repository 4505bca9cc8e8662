"""The robot model: every scene compiles and steps under noisy controls with no MuJoCo warning (the
Menagerie test), the compiled model agrees with RobotParams, and the robot stands on its servos."""

import mujoco
import numpy as np
import pytest

from quadgsl.robot.model import SCENE_XML, load_scene_model
from quadgsl.robot.params import DEFAULT_PARAMS, JOINT_NAMES, LEGS, RobotParams, ServoParams
from quadgsl.robot.world import ArenaParams, build_world
from quadgsl.terrain import MeshObstacle, TerrainSpec
from quadgsl.terrain.examples import EXAMPLE_STL


def _scenes():
    yield "scene.xml", load_scene_model()
    yield "world-flat", build_world().model
    rough = TerrainSpec(kind="rough", bump_height=0.05, seed=3).with_random_boxes(
        10, np.random.default_rng(0), keep_clear=(3, 3, 0.5)
    )
    yield "world-rough", build_world(rough).model
    mesh = TerrainSpec(kind="rough", meshes=(MeshObstacle(str(EXAMPLE_STL), x=1.0, y=1.0),))
    yield (
        "world-rough-mesh-textured",
        build_world(mesh, arena=ArenaParams(ground_texture=True)).model,
    )


@pytest.mark.parametrize("name_model", list(_scenes()), ids=lambda nm: nm[0])
def test_every_scene_steps_under_noisy_controls_without_warnings(name_model, step_noisy):
    name, model = name_model
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    else:
        mujoco.mj_resetData(model, data)
        data.qpos[2] = 0.25
        mujoco.mj_forward(model, data)
    warnings, finite = step_noisy(model, data, 4.0, np.random.default_rng(0))
    assert finite, name
    assert sum(warnings) == 0, f"{name}: MuJoCo warnings {warnings}"


def test_compiled_model_matches_robot_params():
    p = DEFAULT_PARAMS
    w = build_world()
    m = w.model
    assert m.nu == 12 and len(JOINT_NAMES) == 12
    assert abs(m.body_subtreemass[w.trunk_body_id] - p.total_mass) < 1e-9
    assert 2.0 <= p.total_mass <= 3.0
    for leg in LEGS:
        hip = m.body(w.body_id(f"{leg}_hip_link"))
        np.testing.assert_allclose(hip.pos, p.hip_position(leg))
        np.testing.assert_allclose(m.body(w.body_id(f"{leg}_thigh")).pos, p.thigh_offset(leg))
        np.testing.assert_allclose(m.body(w.body_id(f"{leg}_calf")).pos, [0, 0, -p.thigh_length])
        foot = m.geom(w.geom_id(f"{leg}_foot"))
        np.testing.assert_allclose(foot.pos, [0, 0, -p.shank_length])
        assert foot.size[0] == p.foot_radius and foot.friction[0] == p.foot_friction
        for kind in ("abduction", "hip", "knee"):
            j = m.joint(w._id(mujoco.mjtObj.mjOBJ_JOINT, f"{leg}_{kind}"))
            np.testing.assert_allclose(j.range, p.joint_range(kind))
            assert j.damping[0] == p.servo.damping and j.armature[0] == p.servo.armature
    np.testing.assert_allclose(m.actuator_gainprm[:, 0], p.servo.kp)
    np.testing.assert_allclose(
        m.actuator_forcerange, [[-p.servo.force_limit, p.servo.force_limit]] * 12
    )
    assert p.knee_range[1] <= 0 and p.hip_range[0] < p.stance_pose[1] < p.hip_range[1]
    # the stand-alone scene file has the same robot
    s = load_scene_model(SCENE_XML)
    np.testing.assert_allclose(s.actuator_gainprm[:, 0], m.actuator_gainprm[:, 0])
    np.testing.assert_allclose(s.jnt_range[1:], m.jnt_range[1:])


def test_robot_file_keeps_the_menagerie_element_order_and_classes():
    import xml.etree.ElementTree as ET

    from quadgsl.robot.model import ROBOT_XML

    root = ET.parse(ROBOT_XML).getroot()
    order = [child.tag for child in root]
    menagerie = "compiler option default asset worldbody actuator sensor keyframe"
    assert order == menagerie.split()
    assert root.find("option").get("integrator") == "Euler"
    assert root.find("option").get("timestep") == "0.002"
    classes = {d.get("class") for d in root.iter("default")}
    assert {"quadgsl_servo", "abduction", "hip", "knee", "visual", "collision", "foot"} <= classes
    # geoms either come from a visual or a collision class: no ad-hoc contact settings
    for geom in root.find("worldbody").iter("geom"):
        assert geom.get("class") in {"visual", "collision", "foot", "leg"}, geom.attrib
        assert "contype" not in geom.attrib and "conaffinity" not in geom.attrib


def test_forward_kinematics_of_the_model_matches_params():
    """The stance foot position computed from RobotParams equals MuJoCo's (the controller's IK
    relies on it)."""
    w = build_world()
    d = w.data
    for k, leg in enumerate(LEGS):
        foot_world = d.site_xpos[w.foot_site_ids[k]]
        trunk_R, trunk_p = w.trunk_rotation(), w.trunk_position()
        in_trunk = trunk_R.T @ (foot_world - trunk_p)
        expect = DEFAULT_PARAMS.hip_position(leg) + DEFAULT_PARAMS.stance_foot_in_leg() * [
            1,
            1 if leg[1] == "L" else -1,
            1,
        ]
        np.testing.assert_allclose(in_trunk, expect, atol=1e-9)


def test_robot_stands_with_less_than_1cm_sag_and_feet_in_contact():
    w = build_world()
    w.settle(3.0)
    sag = DEFAULT_PARAMS.stance_height - w.trunk_position()[2]
    assert -0.002 < sag < 0.01
    assert w.foot_contacts().all()
    # body weight carried by the four touch sensors
    load = sum(w.sensor(f"{leg}_contact")[0] for leg in LEGS)
    assert abs(load - DEFAULT_PARAMS.total_mass * 9.81) < 0.05 * DEFAULT_PARAMS.total_mass * 9.81
    # the IMU sees gravity (accelerometer reads +g up) and a level trunk
    np.testing.assert_allclose(w.sensor("imu_accel"), [0, 0, 9.81], atol=0.2)
    np.testing.assert_allclose(np.abs(w.sensor("imu_quat")), [1, 0, 0, 0], atol=0.01)


def test_weaker_servo_params_reach_the_model_and_sag_more():
    weak = RobotParams(servo=ServoParams(kp=8.0))
    w = build_world(params=weak)
    assert w.model.actuator_gainprm[0, 0] == 8.0
    w.settle(2.0)
    stiff = build_world()
    stiff.settle(2.0)
    assert w.trunk_position()[2] < stiff.trunk_position()[2]


def test_sensor_sites_sit_on_top_of_the_trunk():
    w = build_world()
    top = w.trunk_position()[2] + DEFAULT_PARAMS.trunk_size[2] / 2
    enose = w.data.site_xpos[w.site_id("enose")]
    anemo = w.data.site_xpos[w.site_id("anemometer")]
    assert enose[2] > top and anemo[2] > enose[2] + 0.05  # the anemometer stands on a mast
    assert enose[0] > w.trunk_position()[0]  # the gas sensor faces forward (yaw 0 = +x)
    np.testing.assert_allclose(w.data.site_xpos[w.site_id("imu")], w.trunk_position(), atol=1e-9)
