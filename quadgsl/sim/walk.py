"""The walking loop: the three-layer controller on the MuJoCo world, with logs and metrics.

* :class:`Walker` — the low-level stepping API: ``step(command)`` runs ONE control period (the
  controller once, then ``config.dt / timestep`` raw ``mujoco.mj_step`` calls; 100 Hz control over
  2 ms physics = 5 substeps by default) and appends one row to the log. Used by ``run_walk`` and by
  the end-to-end mission (it drives the robot cell to cell).
* :func:`run_walk` — one walk with a constant body-frame command; returns a :class:`WalkResult`
  (metrics of ``quadgsl walk --json`` + the per-control-step logs).

State the controller reads (``state``): ``"ideal"`` gives it the simulator's truth: roll/pitch from
the ``imu_quat`` sensor (ZYX Euler), body rates from ``imu_gyro`` and the body-frame linear velocity
from the ``trunk_vel`` velocimeter; ``"estimated"`` (the default of :func:`run_walk`) passes the
``imu_gyro``, ``imu_accel`` and ``trunk_vel`` signals through a
:class:`~quadgsl.control.estimator.StateEstimator` (IMU noise and bias, complementary attitude
filter, noisy body velocity). The logs and metrics always record the truth.

Logs: one row per control period with the columns of :data:`quadgsl.sim.walk_log.LOG_FIELDS`;
metrics: :mod:`quadgsl.sim.walk_metrics`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from math import asin, atan2, isfinite
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from quadgsl import QuadgslError
from quadgsl.control.config import ControllerConfig
from quadgsl.control.controller import Controller, RobotState, check_command
from quadgsl.control.estimator import ImuNoise, StateEstimator
from quadgsl.robot.params import DEFAULT_PARAMS, RobotParams
from quadgsl.robot.world import World, build_world
from quadgsl.sim.faults import apply_initial_velocity, trunk_speed_fault
from quadgsl.sim.localization import check_state, make_estimator
from quadgsl.sim.replay import replay_arrays, walk_recorder
from quadgsl.sim.walk_energy import EnergyMeter
from quadgsl.sim.walk_log import LOG_FIELDS, WalkLog, record_period
from quadgsl.sim.walk_metrics import WalkResult, walk_metrics
from quadgsl.sim.walk_params import WalkParams, check_seconds, make_terrain, start_pose
from quadgsl.terrain.spec import TerrainSpec

__all__ = [
    "LOG_FIELDS",
    "WalkLog",
    "WalkParams",
    "WalkResult",
    "Walker",
    "check_seconds",
    "make_terrain",
    "record_period",
    "run_walk",
    "walk_metrics",
]


class Walker:
    """The controller driving ``world`` one control period at a time (module docstring).

    ``step(command)``: ``command = (vx, vy, wz)`` in the trunk frame (m/s, m/s, rad/s), checked
    against the gait's limits. Raises QuadgslError when the simulation diverges (NaN state or a
    MuJoCo warning counter rising). ``fallen`` is set once the robot falls (it keeps stepping).
    ``estimator``: the controller reads its estimate of the IMU and velocity signals (module
    docstring); ``None``: the truth.
    """

    def __init__(
        self,
        world: World,
        config: ControllerConfig | None = None,
        body_control: bool = True,
        params: WalkParams = WalkParams(),
        log_capacity: int = 1024,
        estimator: StateEstimator | None = None,
    ) -> None:
        import mujoco  # local: after quadgsl.robot.world chose the GL backend (see there)

        self._mj_step = mujoco.mj_step
        #: sensors are evaluated on the last substep only, where the controller reads them: the
        #: physics does not depend on them, so the trajectory is bit-identical (tested) and each
        #: earlier substep skips the sensor pipeline (accelerometer → rnePostConstraint, touch).
        self._no_sensor_bit = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
        self.world = world
        self.model, self.data = world.model, world.data
        self.config = config or ControllerConfig()
        self.params = params
        self.controller = Controller(self.config, world.params, body_control=body_control)
        self.dt = float(self.config.dt)
        self.substeps = int(round(self.dt / world.timestep))
        if self.substeps < 1 or abs(self.substeps * world.timestep - self.dt) > 1e-9:
            raise QuadgslError(
                f"controller period {self.dt} s (loop.rate_hz={self.config.loop.rate_hz}) must be "
                f"a whole multiple of the physics step {world.timestep} s"
            )
        # the true IMU signals (views of the sensor data); the controller reads them or the estimate
        self._gyro, self._vel = world.sensor("imu_gyro"), world.sensor("trunk_vel")
        self._accel = world.sensor("imu_accel")
        self.estimator = est = estimator
        g, v = (self._gyro, self._vel) if est is None else (est.gyro, est.velocity)
        self.state = RobotState(gyro=g, velocity=v)
        self._quat = world.sensor("imu_quat")
        m, d = self.model, self.data
        self._act = _as_slice(world.actuator_ids)
        self._dof = _as_slice(world.joint_qvel_adr)
        self._feet = _as_slice(world.foot_site_ids)
        self._touch = _as_slice(
            np.array(
                [
                    m.sensor_adr[world._id(mujoco.mjtObj.mjOBJ_SENSOR, f"{leg}_contact")]
                    for leg in ("FL", "FR", "RL", "RR")
                ]
            )
        )
        self._body = world.trunk_body_id
        # the hot loop reads through cached views of the MjData buffers (fixed for its lifetime)
        self._ctrl, self._xpos_trunk, self._opt = d.ctrl, d.xpos[self._body], m.opt
        self._xmat_trunk = d.xmat[self._body].reshape(3, 3)
        # views of the MjData buffers that record_period reads (slices: no copy per period)
        self._rec = (
            d.actuator_force[self._act],
            d.qvel[self._dof],
            d.site_xpos[self._feet],
            d.sensordata[self._touch],
        )
        if not all(isinstance(i, slice) for i in (self._act, self._dof, self._feet, self._touch)):
            raise QuadgslError(
                "the robot's actuators, joints, foot sites and touch sensors must be "
                "contiguous in the model"
            )  # pragma: no cover - build_world's order
        self._warning_counts = d.warning.number
        self._lim = self.config.limits
        self._cos_fall = math.cos(math.radians(params.fall_tilt_deg))
        self._log_power_slip = bool(params.log_power_slip)
        self._ground_top_of: tuple = (None, None)  # (terrain, upper bound of its ground height)
        self.log = WalkLog(log_capacity)
        #: an optional replay recorder (quadgsl.sim.replay.RunRecorder), ticked once per period
        self.recorder: Any = None
        self.energy = EnergyMeter(world, world.params.servo, self._dof, self._act, log_capacity)
        if self._log_power_slip:  # the energetics sample the physics steps within a period
            self._mj_step = self.energy.stepping(
                mujoco.mj_step, self.substeps, params.energy_every_step
            )
        self._warn0 = 0
        self.reset_log()

    # ------------------------------------------------------------------ lifecycle
    def reset(self, pose: Sequence[float] | None = None) -> None:
        """Reset the world (``World.reset(pose)``), the controller and the log."""
        self.world.reset(pose)
        self.controller.reset()
        if self.estimator is not None:
            self.estimator.restart()
        self.reset_log()

    def reset_log(self) -> None:
        self.t = self.t0 = 0.0
        self.steps = 0
        self.fallen = False
        self.log.n = 0
        self.energy.clear()
        apply_initial_velocity(self.world)  # a test hook; no effect unless its variable is set
        self._feet_prev = self._rec[2].copy()
        self._contact_prev = self._rec[3].copy()
        self._warn0 = self._warnings()

    def _warnings(self) -> int:
        return sum(self._warning_counts.tolist())

    # ------------------------------------------------------------------ one control period
    def step(self, command: Sequence[float]) -> None:
        """One control period with the body-frame command ``(vx, vy, wz)``."""
        # check_command's fast path: a plain, finite, in-limit command (the common case)
        try:
            c0, c1, c2 = command
            cmd = float(c0), float(c1), float(c2)
        except (TypeError, ValueError):
            cmd = check_command(command, self.config)  # its error message
        lim = self._lim
        if not (
            abs(cmd[0]) <= lim.max_vx + 1e-12
            and abs(cmd[1]) <= lim.max_vy + 1e-12
            and abs(cmd[2]) <= lim.max_wz + 1e-12
        ):  # also False for NaN
            cmd = check_command(command, self.config)
        self._step(cmd)

    def _step(self, cmd: tuple[float, float, float]) -> None:
        d = self.data
        st = self.state
        qw, qx, qy, qz = self._quat.tolist()
        st.roll = roll = atan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy))
        sp = 2.0 * (qw * qy - qz * qx)
        st.pitch = pitch = asin(1.0 if sp > 1.0 else (-1.0 if sp < -1.0 else sp))
        if roll != roll or pitch != pitch:
            raise QuadgslError(
                f"simulation diverged at t={self.t:.3f} s: NaN in the trunk orientation"
            )
        est = self.estimator
        if est is not None:
            if not est.started:
                est.start(roll, pitch)
            rec = self._rec
            est.update(
                self._gyro, self._accel, rec[2], self._xpos_trunk, self._xmat_trunk, rec[3], rec[1]
            )
            st.roll, st.pitch = est.roll, est.pitch
        self._ctrl[self._act] = self.controller.step(self.t, st, cmd)
        m, step, dt = self.model, self._mj_step, self.dt
        t_expect = d.time + 0.5 * dt
        if self.substeps > 1:
            opt = self._opt
            flags = opt.disableflags
            opt.disableflags = flags | self._no_sensor_bit
            try:
                step(m, d, self.substeps - 1)
            finally:
                opt.disableflags = flags
        step(m, d)
        if d.time < t_expect:  # MuJoCo resets the state (and its clock) on a bad qpos/qvel/qacc
            self._diverged("the simulation reset itself")
        self.steps = n = self.steps + 1
        self.t = t = self.t0 + n * dt  # no drift from summing dt
        yaw = atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        log = self.log
        if log.n == len(log.buf):
            log.grow()
        force, dof_vel, feet, touch = self._rec
        record_period(
            log.buf,
            log.n,
            t,
            self._xpos_trunk,
            self._vel,
            self._gyro,
            yaw,
            roll,
            pitch,
            self._log_power_slip,
            force,
            dof_vel,
            feet,
            touch,
            self._feet_prev,
            self._contact_prev,
            dt,
        )
        if self._log_power_slip:
            self.energy.record(log.n)
        log.n += 1
        if self.recorder is not None:
            self.recorder.tick(t)
        if n % self.params.check_every == 0:
            self.check()

    def check(self) -> None:
        """Divergence and fall checks (called every ``check_every`` periods by :meth:`step`)."""
        d = self.data
        if not (all(map(isfinite, d.qpos.tolist())) and all(map(isfinite, d.qvel.tolist()))):
            raise QuadgslError(f"simulation diverged at t={self.t:.3f} s: NaN/inf in the state")
        if self._warnings() > self._warn0:
            self._diverged("MuJoCo warning counters rose")
        fault = trunk_speed_fault(self.world)
        if fault:
            self._diverged(fault)
        px, py, pz = self._xpos_trunk.tolist()
        zz = d.xmat[self._body][8]
        fall_h = self.params.fall_height
        # the exact ground height below the trunk (~50 µs on a heightfield) only when the trunk is
        # low enough for it to matter: never below the terrain's highest point + fall_height
        terrain = self.world.terrain
        if self._ground_top_of[0] is not terrain:
            self._ground_top_of = (terrain, _ground_upper_bound(terrain))
        top = self._ground_top_of[1]
        low = top is None or pz - top < fall_h
        if low and pz - float(terrain.ground_height(px, py)) < fall_h:
            self.fallen = True
        if zz < self._cos_fall:
            self.fallen = True

    def _diverged(self, what: str) -> None:
        d = self.data
        names = [mujoco_warning_name(i) for i, n in enumerate(d.warning.number) if n > 0]
        raise QuadgslError(
            f"simulation diverged at t={self.t:.3f} s: {what} "
            f"({', '.join(names) or 'no warning recorded'})"
        )

    # ------------------------------------------------------------------ summaries
    def metrics(
        self,
        command: Sequence[float],
        startup_s: float | None = None,
        wall_seconds: float | None = None,
    ) -> dict[str, Any]:
        """Metrics over the logged run (module docstring of :class:`WalkResult`)."""
        return walk_metrics(
            self, command, self.params.startup_s if startup_s is None else startup_s, wall_seconds
        )


def mujoco_warning_name(i: int) -> str:
    """The name of MuJoCo warning ``i``."""
    import mujoco  # local: after quadgsl.robot.world chose the GL backend (see there)

    try:
        return mujoco.mjtWarning(i).name
    except ValueError:  # pragma: no cover
        return f"warning {i}"


def _ground_upper_bound(terrain: TerrainSpec) -> float | None:
    """Highest ground point (m) of a terrain without boxes or meshes (0 when flat); None otherwise
    (the fall check then always evaluates the exact ground height)."""
    if len(terrain.boxes) or len(terrain.meshes):
        return None
    return float(terrain.heights().max()) if terrain.is_rough else 0.0


def _as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """A slice when the indices are contiguous (no fancy-index copy in the hot loop)."""
    idx = np.asarray(idx)
    if len(idx) and np.all(np.diff(idx) == 1):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


def _drive(
    walker: Walker,
    cmd: tuple[float, float, float],
    n: int,
    recorder: Any,
    video: str | Path | None,
    progress: bool,
    stop_on_fall: bool,
) -> None:
    """Step ``walker`` ``n`` control periods with ``cmd`` (capturing video frames into
    ``recorder`` and saving them to ``video``), stopping early on a fall if ``stop_on_fall``."""
    bar = None
    if progress:
        bar = tqdm(total=n, desc="walk", unit="step", leave=False, mininterval=0.5)
    try:
        if recorder is not None:
            recorder.maybe_capture(0.0)
        for k in range(n):
            walker._step(cmd)
            if recorder is not None:
                recorder.maybe_capture(walker.t)
            if bar is not None and k % 50 == 49:
                bar.update(50)
            if walker.fallen and stop_on_fall:
                break
        walker.check()
        if recorder is not None and video:
            recorder.save(video)
    finally:
        if bar is not None:
            bar.close()
        if recorder is not None:
            recorder.close()


def run_walk(
    terrain: Any = "flat",
    command: Sequence[float] = (0.2, 0.0, 0.0),
    seconds: float = 10.0,
    seed: int = 0,
    config: ControllerConfig | None = None,
    body_control: bool = True,
    video: str | Path | None = None,
    params: WalkParams = WalkParams(),
    progress: bool = False,
    stop_on_fall: bool = True,
    timestep: float | None = None,
    robot_params: RobotParams | None = None,
    replay: bool = False,
    state: str = "estimated",
    imu: ImuNoise | None = None,
) -> WalkResult:
    """Walk for ``seconds`` of simulated time with the constant trunk-frame ``command (vx, vy, wz)``
    on ``terrain`` (``"flat"``, ``"rough"`` or a TerrainSpec); ``seed`` draws the rough bumps and
    the start jitter (same seed → same result). ``config``: controller parameters
    (``ControllerConfig().with_values({...})``); ``body_control=False`` disables the body PID;
    ``video``: an .mp4 path. Stops early when the robot falls (``stop_on_fall``). ``timestep``:
    the physics step (s; default ``ArenaParams.timestep``), the control period a whole multiple of
    it. ``robot_params``: the robot (default ``RobotParams()``; e.g. ``leg_collisions=False``).
    ``replay``: also record the run for replay (``quadgsl.sim.replay``; its ``replay_*``
    arrays join ``logs``). ``state``: ``"estimated"`` (the controller reads a
    :class:`StateEstimator` with ``imu`` noise, default :class:`ImuNoise`, seeded from ``seed``) or
    ``"ideal"`` (the truth). Raises QuadgslError for bad input or a diverged simulation."""
    wall0 = time.perf_counter()
    config = config or ControllerConfig()
    if not isinstance(config, ControllerConfig):
        raise QuadgslError(f"config must be a ControllerConfig, got {type(config).__name__}")
    cmd = check_command(command, config)
    seconds = check_seconds(seconds, "seconds", params.max_seconds)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise QuadgslError(f"seed must be a non-negative integer, got {seed!r}")
    check_state(state)
    rng = np.random.default_rng(int(seed))
    spec = make_terrain(terrain, cmd, seconds, int(seed), params)
    pose = start_pose(spec, cmd, seconds, rng, params)
    world = build_world(spec, start=pose, params=robot_params or DEFAULT_PARAMS, timestep=timestep)
    n = int(round(seconds / config.dt))
    estimator = make_estimator(state, config.dt, rng, imu)
    walker = Walker(world, config, body_control, params, log_capacity=n + 1, estimator=estimator)
    if replay:
        walker.recorder = walk_recorder(
            walker, pose, n + 1, seed=int(seed), command=list(cmd), body_control=body_control
        )
    recorder = None
    if video:
        from quadgsl.sim.render import VideoRecorder  # local: mujoco rendering

        recorder = VideoRecorder(world, *params.video_size, fps=params.video_fps)
    _drive(walker, cmd, n, recorder, video, progress, stop_on_fall)
    wall = time.perf_counter() - wall0
    metrics = walker.metrics(cmd, wall_seconds=wall)
    terrain_name = spec.kind if not isinstance(terrain, str) else terrain
    metrics = {
        "terrain": terrain_name,
        "seed": int(seed),
        "body_control": bool(body_control),
        "video": str(video) if video else None,
        **metrics,
    }
    logs = {**walker.log.as_dict(), **walker.energy.as_dict(walker.log.n), **replay_arrays(walker)}
    return WalkResult(metrics=metrics, logs=logs)
