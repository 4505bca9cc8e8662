"""World composition with dm_control's PyMJCF: an arena (floor plane or bump heightfield, box and
STL obstacles, lights, cameras) with the robot attached by a free joint, compiled into MuJoCo.

World frame: x east, y north, z up, origin at the map's south-west corner; the lowest ground is
z = 0. Names inside the compiled model carry the attachment prefix ``quadgsl_servo/``; use the
:class:`World` helpers (``site_id``, ``sensor``, ``actuator_ids`` …) instead of hard-coded names.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from quadgsl import QuadgslError, ensure_gl_backend
from quadgsl.robot.arena import (
    DEFAULT_ARENA,
    MAX_TIMESTEP,
    ArenaParams,
    build_arena,
    check_timestep,
)
from quadgsl.robot.model import ROBOT_MODEL_NAME, robot_mjcf
from quadgsl.robot.params import DEFAULT_PARAMS, JOINT_NAMES, LEGS, RobotParams
from quadgsl.robot.spawn import check_spawn_clear, spawn_height
from quadgsl.terrain.spec import TerrainSpec

ensure_gl_backend()

import mujoco  # noqa: E402  (after choosing the GL backend)

__all__ = [
    "MAX_TIMESTEP",
    "ArenaParams",
    "World",
    "build_arena",
    "build_world",
    "check_timestep",
    "leg_capsules",
]

#: Name suffixes of the leg collision capsules in robot.xml (``{LEG}_thigh_capsule`` ...).
LEG_CAPSULES = ("thigh_capsule", "shank_capsule")


def leg_capsules(robot: Any) -> list[Any]:
    """The leg collision capsule geoms of a robot ``dm_control.mjcf`` element (LEGS order, thigh
    then shank)."""
    return [robot.find("geom", f"{leg}_{part}") for leg in LEGS for part in LEG_CAPSULES]


class World:
    """A compiled world: ``model``, ``data`` (mujoco) and index helpers.

    Attributes (arrays in ``data.ctrl`` order FL, FR, RL, RR × abduction, hip, knee):
    ``actuator_ids (12,)``, ``joint_ids (12,)``, ``joint_qpos_adr (12,)``, ``joint_qvel_adr (12,)``,
    ``root_qpos_adr`` (7 entries from there: x, y, z, qw, qx, qy, qz), ``root_qvel_adr`` (6),
    ``trunk_body_id``, ``foot_geom_ids (4,)``, ``foot_site_ids (4,)`` in LEGS order.
    """

    def __init__(self, model, terrain: TerrainSpec, params: RobotParams, mjcf_root=None):
        self.model = model
        self.data = mujoco.MjData(model)
        self.terrain = terrain
        self.params = params
        self.mjcf_root = mjcf_root
        self.prefix = f"{ROBOT_MODEL_NAME}/"
        obj = mujoco.mjtObj
        self.actuator_ids = np.array([self._id(obj.mjOBJ_ACTUATOR, n) for n in JOINT_NAMES])
        self.joint_ids = np.array([self._id(obj.mjOBJ_JOINT, n) for n in JOINT_NAMES])
        self.joint_qpos_adr = model.jnt_qposadr[self.joint_ids].copy()
        self.joint_qvel_adr = model.jnt_dofadr[self.joint_ids].copy()
        self.trunk_body_id = self._id(obj.mjOBJ_BODY, "trunk")
        # the free joint sits on the attachment frame, the trunk's parent (at the trunk's pose)
        free = np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_FREE)
        if len(free) != 1:
            raise QuadgslError(f"world must have one free joint (the robot's), found {len(free)}")
        root_joint = int(free[0])
        self.root_qpos_adr = int(model.jnt_qposadr[root_joint])
        self.root_qvel_adr = int(model.jnt_dofadr[root_joint])
        self.foot_geom_ids = np.array([self._id(obj.mjOBJ_GEOM, f"{leg}_foot") for leg in LEGS])
        self.foot_site_ids = np.array([self._id(obj.mjOBJ_SITE, f"{leg}_foot") for leg in LEGS])
        self.camera_id = self._id(obj.mjOBJ_CAMERA, "track")
        self._write_heightfield()

    # -- names -------------------------------------------------------------------------------------
    def _id(self, objtype, name: str) -> int:
        for candidate in (self.prefix + name, name):
            i = mujoco.mj_name2id(self.model, objtype, candidate)
            if i >= 0:
                return int(i)
        raise QuadgslError(
            f"no {mujoco.mjtObj(objtype).name[6:].lower()} named {name!r} in the world"
        )

    def site_id(self, name: str) -> int:
        """Id of a robot site (``imu``, ``enose``, ``anemometer``, ``{LEG}_foot``) or a world
        site."""
        return self._id(mujoco.mjtObj.mjOBJ_SITE, name)

    def body_id(self, name: str) -> int:
        return self._id(mujoco.mjtObj.mjOBJ_BODY, name)

    def geom_id(self, name: str) -> int:
        return self._id(mujoco.mjtObj.mjOBJ_GEOM, name)

    def sensor(self, name: str) -> np.ndarray:
        """A live view of ``data.sensordata`` for sensor ``name`` (e.g. ``imu_quat`` (4,),
        ``imu_gyro`` (3,), ``imu_accel`` (3,), ``trunk_pos`` (3,), ``trunk_vel`` (3, trunk frame),
        ``FL_contact`` (1,), ``FL_hip_pos`` / ``FL_hip_vel`` (1,))."""
        i = self._id(mujoco.mjtObj.mjOBJ_SENSOR, name)
        adr, dim = self.model.sensor_adr[i], self.model.sensor_dim[i]
        return self.data.sensordata[adr : adr + dim]

    # -- state -------------------------------------------------------------------------------------
    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    def joint_positions(self) -> np.ndarray:
        """(12,) joint angles (rad) in ctrl order."""
        return self.data.qpos[self.joint_qpos_adr].copy()

    def joint_velocities(self) -> np.ndarray:
        """(12,) joint velocities (rad/s) in ctrl order."""
        return self.data.qvel[self.joint_qvel_adr].copy()

    def set_ctrl(self, q: np.ndarray) -> None:
        """Servo targets ``q (12,)`` (rad, ctrl order)."""
        self.data.ctrl[self.actuator_ids] = q

    def trunk_position(self) -> np.ndarray:
        """(3,) trunk centre in the world frame."""
        return self.data.xpos[self.trunk_body_id].copy()

    def trunk_rotation(self) -> np.ndarray:
        """(3, 3) trunk-to-world rotation matrix."""
        return self.data.xmat[self.trunk_body_id].reshape(3, 3).copy()

    def foot_contacts(self) -> np.ndarray:
        """(4,) bool: foot touching anything (touch sensor > 0), LEGS order."""
        return np.array([self.sensor(f"{leg}_contact")[0] > 0 for leg in LEGS])

    def spawn_height(self, x: float, y: float, yaw: float = 0.0) -> float:
        """Trunk-centre height (m) of a spawn at ``(x, y, yaw)``
        (:func:`quadgsl.robot.spawn.spawn_height`)."""
        return spawn_height(self.terrain, self.params, x, y, yaw)

    def reset(
        self, pose: Sequence[float] | None = None, joint_angles: np.ndarray | None = None
    ) -> None:
        """Reset the simulation and stand the robot at ``pose = (x, y, yaw)`` (default: map centre,
        yaw 0) on the terrain, joints and servo targets at the stance pose (or ``joint_angles``)."""
        if pose is None:
            pose = (self.terrain.size[0] / 2, self.terrain.size[1] / 2, 0.0)
        if len(pose) != 3 or not np.all(np.isfinite(pose)):
            raise QuadgslError(f"start pose must be (x, y, yaw), got {pose!r}")
        x, y, yaw = (float(v) for v in pose)
        lx, ly = self.terrain.size
        if not (0 <= x <= lx and 0 <= y <= ly):
            raise QuadgslError(f"start ({x}, {y}) is outside the {lx} x {ly} m map")
        check_spawn_clear(self.terrain, self.params, x, y, yaw)
        q = (
            self.params.stance_joint_angles()
            if joint_angles is None
            else np.asarray(joint_angles, float)
        )
        if q.shape != (12,):
            raise QuadgslError(f"joint_angles must have 12 entries, got shape {q.shape}")
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        a = self.root_qpos_adr
        d.qpos[a : a + 3] = (x, y, self.spawn_height(x, y, yaw))
        d.qpos[a + 3 : a + 7] = (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))
        d.qpos[self.joint_qpos_adr] = q
        d.ctrl[self.actuator_ids] = q
        mujoco.mj_forward(m, d)

    def settle(self, seconds: float = 0.5) -> None:
        """Step with the current servo targets for ``seconds`` (the robot lands and comes to
        rest). QuadgslError when the physics fails on the way (:meth:`check_physics`)."""
        warned = int(self.data.warning.number.sum())
        for _ in range(int(round(seconds / self.timestep))):
            mujoco.mj_step(self.model, self.data)
        self.check_physics(warned, "while settling")

    def check_physics(self, warned: int = 0, when: str = "") -> None:
        """QuadgslError when the state holds NaN/inf or MuJoCo's warning counters total more than
        ``warned``: after a bad acceleration, velocity or position (``mjWARN_BADQACC`` ...)
        MuJoCo resets the state by itself, which would restart the robot without a sign."""
        d = self.data
        if np.isfinite(d.qvel).all() and int(d.warning.number.sum()) <= warned:
            return
        names = [mujoco.mjtWarning(i).name for i, n in enumerate(d.warning.number) if n > 0]
        raise QuadgslError(
            f"the physics simulation failed {when} at t={d.time:.3f} s "
            f"({', '.join(names) or 'NaN/inf in the state'}); MuJoCo reset the state by itself"
        )

    def replace_terrain(self, terrain: TerrainSpec, pose: Sequence[float] | None = None) -> None:
        """Swap in another rough ground of the same layout without recompiling (dm_control style:
        new bumps per episode): same size, heightfield shape, boxes and meshes, peak not above the
        compiled one. Writes ``model.hfield_data`` and resets to ``pose``. A renderer made earlier
        needs ``VideoRecorder.refresh_terrain()``. Anything else needs ``build_world``."""
        old = self.terrain
        same = (
            terrain.is_rough
            and old.is_rough
            and terrain.size == old.size
            and terrain.heights().shape == old.heights().shape
            and terrain.boxes == old.boxes
            and terrain.box_heights == old.box_heights
            and terrain.meshes == old.meshes
        )
        if not same:
            raise QuadgslError(
                "replace_terrain needs the same map layout (size, samples, boxes, meshes); "
                "use build_world for a different one"
            )
        hf = self.model.geom_dataid[self.geom_id("terrain")]
        if terrain.peak_height > self.model.hfield_size[hf, 2] + 1e-9:
            raise QuadgslError(
                f"new bumps ({terrain.peak_height:.3f} m) exceed the compiled heightfield "
                f"({self.model.hfield_size[hf, 2]:.3f} m); use build_world"
            )
        self.terrain = terrain
        self._write_heightfield()
        self.reset(pose)

    # -- internals ---------------------------------------------------------------------------------
    def _write_heightfield(self) -> None:
        if not self.terrain.is_rough:
            return
        h = self.terrain.heights()
        hf = self.model.geom_dataid[self.geom_id("terrain")]
        elevation = self.model.hfield_size[hf, 2]  # the compiled peak: data are heights / elevation
        adr = self.model.hfield_adr[hf]
        n = self.model.hfield_nrow[hf] * self.model.hfield_ncol[hf]
        # MuJoCo's hfield row 0 is at -y (south), matching heights (iy, ix) with iy = 0 at y = 0.
        self.model.hfield_data[adr : adr + n] = (h / elevation).ravel()


def build_world(
    terrain: TerrainSpec | None = None,
    start: Sequence[float] | None = None,
    params: RobotParams = DEFAULT_PARAMS,
    arena: ArenaParams = DEFAULT_ARENA,
    timestep: float | None = None,
) -> World:
    """Compose and compile a world: ``terrain`` (default: a flat 6 × 6 m map) with the robot
    attached by a free joint, reset to stand at ``start = (x, y, yaw)`` (default: the map centre).
    ``timestep`` (s) overrides ``arena.timestep`` (the physics step; the walker's control period
    must be a whole multiple of it)."""
    terrain = TerrainSpec() if terrain is None else terrain
    if timestep is not None:
        arena = replace(arena, timestep=check_timestep(timestep))
    else:
        check_timestep(arena.timestep)
    root = build_arena(terrain, arena)
    robot = robot_mjcf(params)
    if not params.leg_collisions:
        for geom in leg_capsules(robot):
            geom.remove()
    # attaching merges the robot file's <option> into the arena's, the robot's values winning:
    # make them the arena's so that ArenaParams / ``timestep`` decide
    robot.option.timestep = arena.timestep
    robot.option.integrator = arena.integrator
    robot.option.flag.island = "enable" if arena.islands else "disable"
    root.attach(robot).add("freejoint", name="root")
    xml = root.to_xml_string()
    try:
        model = mujoco.MjModel.from_xml_string(xml, root.get_assets())
    except ValueError as exc:  # pragma: no cover - a bug in the composition, not a user mistake
        raise QuadgslError(f"world does not compile: {exc}") from exc
    world = World(model, terrain, params, mjcf_root=root)
    world.reset(start)
    return world
