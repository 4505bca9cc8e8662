"""A mission as a task with dm_control-like hooks (:class:`Mission`): ``reset(seed)``,
``step(heading)``, ``result()``; the episode itself is described in :mod:`quadgsl.sim.mission`.

With ``MissionConfig.state == "estimated"`` the mission logic reads the believed pose
(:class:`~quadgsl.sim.localization.PoseError`): the reading radius, the arrival test, the approach
and the dwell commands; the robot's cell is the cell it believes it reached. The walker's controller
reads a :class:`~quadgsl.control.estimator.StateEstimator`. Success is judged on the true trunk
position (its cell is the source cell or a neighbour); the logs, path length and final distance
are the truth.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl import QuadgslError, ensure_gl_backend
from quadgsl.control.config import ControllerConfig
from quadgsl.control.estimator import ImuNoise, StateEstimator
from quadgsl.robot.world import World, build_world
from quadgsl.search.maps import free_headings
from quadgsl.sim.localization import PoseError
from quadgsl.sim.mission_cells import (
    cell_centre,
    cell_of,
    grid_step_length,
    is_success_cell,
    neighbour_cell,
    path_length,
    velocity_command,
)
from quadgsl.sim.mission_result import MissionResult
from quadgsl.sim.mission_sensing import FoldedField, MissionSensors
from quadgsl.sim.mission_setup import (
    HeadingPolicy,
    MissionSetup,
    policy_act,
    reset_policy,
    terrain_for_scenario,
)
from quadgsl.sim.mission_video import MissionVideo
from quadgsl.sim.replay import mission_recorder
from quadgsl.sim.walk import LOG_FIELDS, Walker, WalkParams

#: End reasons that end the episode inside the task (Gymnasium ``terminated``).
TERMINAL_REASONS = frozenset({"success", "collision", "fell", "stuck"})
#: End reasons of a budget running out (Gymnasium ``truncated``).
TRUNCATION_REASONS = frozenset({"max_steps", "time_limit"})


@dataclass(frozen=True)
class CellObservation:
    """What the policy is given at a decision: the reading recorded at the robot's cell.

    ``cell`` ``(iy, ix)``; ``position (2,)`` m: the cell centre (world frame); ``t`` s since launch
    (arrival after the dwell); ``concentration`` ppm above background; ``wind (2,)`` m/s, world
    frame."""

    cell: tuple[int, int]
    position: np.ndarray
    t: float
    concentration: float
    wind: np.ndarray


class Mission:
    """One mission as a task with dm_control-like hooks; see the module docstring.

    ``Mission(setup, policy=None, video=None, controller_config=None, reward=None)``:

    - ``policy``: a :class:`HeadingPolicy` reset at each :meth:`reset` and asked by
      :meth:`policy_heading`; ``None`` when the headings come from outside (e.g. a Gymnasium
      agent; ``setup.policy`` is then not used). ``run_mission`` passes ``setup.policy``.
    - ``video``: an MP4 path written by :meth:`close` (plume filaments, source, trunk trail).
    - ``reward``: ``reward(info) -> float`` evaluated after each :meth:`step`; without it the step
      reward is ``None``.

    :meth:`reset` ``(seed) -> (obs, info)`` builds the world, settles the robot for
    ``cfg.settle_s`` and records the start cell's reading; :meth:`step` ``(heading) -> (obs,
    reward, terminated, truncated, info)`` walks to the neighbouring cell (or ends on a collision);
    :meth:`result` gives the :class:`MissionResult` so far. ``obs`` is a
    :class:`CellObservation`; ``info`` holds ``reason`` ("" while running, else a
    :data:`TERMINAL_REASONS` / :data:`TRUNCATION_REASONS` member), ``cell``, ``t``, ``steps``,
    ``success``, ``collision``, ``fell``, ``visits`` (arrivals at the current cell, this one
    included) and ``action_mask`` (:meth:`action_mask`). A mission may be over right after
    :meth:`reset` (start next to the source, a fall while settling): check :attr:`done`.
    Same seed → same mission (sensor noise and policy generators are spawned from it).
    """

    #: Time (s) since launch; negative while settling.
    t: float
    #: Why the episode ended ("" while it runs).
    reason: str
    #: The robot's current decision cell ``(iy, ix)``.
    cell: tuple[int, int]
    #: The centre ``(2,)`` m of the cell being walked to.
    target_xy: np.ndarray
    fell: bool
    collision: bool
    #: Cell-to-cell path (m) so far, as the grid environment counts it.
    grid_length_m: float
    #: Per reached cell (the start cell first): the cell, arrival time (s), gas (ppm above
    #: background) and world wind ``(2,)`` m/s recorded there; ``actions``: the headings so far.
    cells: list[tuple[int, int]]
    cell_t: list[float]
    cell_gas: list[float]
    cell_wind: list[np.ndarray]
    actions: list[int]

    def __init__(
        self,
        setup: MissionSetup,
        policy: HeadingPolicy | None = None,
        video: str | Path | None = None,
        controller_config: ControllerConfig | None = None,
        reward: Callable[[dict[str, Any]], float] | None = None,
    ) -> None:
        self.setup = setup
        self.cfg = setup.cfg
        self.policy = policy
        self.video = video
        self.controller_config = controller_config
        self.reward = reward
        self.terrain = terrain_for_scenario(setup.scenario, rough_default=self.cfg.rough_default)
        self._folded = FoldedField(
            setup.field, float(setup.maps.warmup_s), float(setup.maps.times[-1])
        )
        self._source = np.asarray(setup.field.source, dtype=float)
        self._i_roll, self._i_pitch, self._i_yaw = (
            LOG_FIELDS.index(k) for k in ("roll", "pitch", "yaw")
        )
        self._recorder: MissionVideo | None = None
        self._started = False

    # ------------------------------------------------------------------ task hooks
    def reset(self, seed: int = 0) -> tuple[CellObservation, dict[str, Any]]:
        """Start a new episode (a fresh world) with ``seed``; returns ``(obs, info)``."""
        self.close()
        ensure_gl_backend()
        setup, cfg = self.setup, self.cfg
        self._wall0 = time.perf_counter()
        self.seed = int(seed)
        # children 0 and 1 are the same whatever the count: the ideal state's streams are unchanged
        sensor_rng, policy_rng, imu_rng, pose_rng = np.random.default_rng(seed).spawn(4)
        x0, y0 = setup.start_xy
        self.world: World = self._start_world()
        # falls: the Walker's rule (trunk < 8 cm above ground or tilt > 60°); the mission reads no
        # power or slip, so the walker does not compute them in its control loop
        dt = (self.controller_config or ControllerConfig()).dt
        estimated = cfg.state == "estimated"
        self.body = Walker(
            self.world,
            self.controller_config,
            params=WalkParams(log_power_slip=False),
            estimator=StateEstimator(ImuNoise(), dt, imu_rng) if estimated else None,
        )
        #: the believed pose's error (None: the mission reads the truth)
        self.pose_error = (
            PoseError(cfg.pose_sigma_xy, cfg.pose_sigma_yaw, cfg.pose_tau_s, dt, pose_rng)
            if estimated
            else None
        )
        self.body.recorder = mission_recorder(self.body, (x0, y0, 0.0), cfg, setup.scenario.name)
        lim = self.body.config.limits
        self._limits = (float(lim.max_vx), float(lim.max_vy))
        self._data = self.world.data
        self._trunk = self.world.trunk_body_id
        self.sensors = MissionSensors(
            self.world, setup.scenario, self._folded, cfg.launch_offset_s, sensor_rng
        )
        if self.policy is not None:
            reset_policy(self.policy, policy_rng, setup)
        if self.video:
            self._recorder = MissionVideo(self.world, self.video, setup, cfg, mission=self)
        self._reset_state()
        self._started = True
        self._settle()
        return self.observation, self._info()

    def step(
        self, heading: int
    ) -> tuple[CellObservation, float | None, bool, bool, dict[str, Any]]:
        """Walk to the neighbouring cell in ``heading`` (0..7) and record its reading; a heading
        into an obstacle or off the map ends the mission as a collision (no move). Returns
        ``(obs, reward, terminated, truncated, info)`` (class docstring)."""
        if not self._started:
            raise QuadgslError("Mission.step() before reset()")
        if self.reason:
            raise QuadgslError(
                f"Mission.step() after the mission ended ({self.reason}); call reset()"
            )
        if isinstance(heading, bool) or not isinstance(heading, (int, np.integer)):
            raise QuadgslError(f"heading must be an integer 0..7, got {heading!r}")
        a = int(heading)
        if not 0 <= a < 8:
            raise QuadgslError(f"heading {a} is not one of 0..7")
        self.actions.append(a)
        nxt = neighbour_cell(self.cell, a)
        if not self.setup.move_allowed(self.cell, a):  # off the map, blocked, or no clearance
            self.collision = True
            self.reason = "collision"
            return self._transition()
        self.target_xy = self.setup.waypoint(nxt)
        arrived = self._approach()
        if arrived:
            self._dwell()
        if not arrived or self.fell:
            stuck = "stuck" if self.t < self.cfg.time_limit_s else "time_limit"
            self.reason = "fell" if self.fell else stuck
            return self._transition()
        self.cell = nxt
        self.grid_length_m += grid_step_length(a) * self.cfg.cell
        self._record_cell()
        self.reason = self._end_reason()
        return self._transition()

    def policy_heading(self) -> int:
        """The heading the mission's own policy picks from the current observation."""
        if self.policy is None:
            raise QuadgslError("this Mission has no policy: pass headings to step()")
        obs = self.observation
        a = policy_act(self.policy, obs.cell, obs.t, obs.concentration, obs.wind, self.setup)
        if not 0 <= a < 8:
            raise QuadgslError(
                f"policy {self.setup.policy_spec!r} returned heading {a}, expected 0..7"
            )
        return a

    @property
    def observation(self) -> CellObservation:
        """The reading recorded at the current cell (what the policy is given)."""
        return CellObservation(
            cell=self.cell,
            position=cell_centre(self.cell, self.cfg.cell),
            t=float(self.cell_t[-1]),
            concentration=float(self.cell_gas[-1]),
            wind=np.asarray(self.cell_wind[-1], dtype=float),
        )

    def action_mask(self) -> np.ndarray:
        """``(8,)`` bool: the headings whose next cell is on the map and free."""
        return free_headings(self.setup.occupancy, self.cell, self.setup.maps.moves)

    @property
    def field_time(self) -> float:
        """The plume field's time (s) at the current mission time (launch offset added, folded
        into the field's stationary part as the sensors see it)."""
        return float(self._folded.fold(self.cfg.launch_offset_s + self.t))

    @property
    def trunk_log(self) -> list[np.ndarray]:
        """The trunk world positions ``(3,)`` m logged at ``cfg.log_hz`` since launch."""
        return self._log_xyz

    def path_length_m(self) -> float:
        """The walked trunk path (m) so far, as :attr:`MissionResult.path_length_m` counts it."""
        xy = np.asarray(self._log_xyz, dtype=float).reshape(-1, 3)[:, :2]
        return path_length(xy, round(self.cfg.path_smoothing_s * self.cfg.log_hz))

    @property
    def done(self) -> bool:
        """Whether the episode has ended (:attr:`reason` is set)."""
        return bool(self.reason)

    def close(self, write_video: bool = True) -> None:
        """Write the video of the episode so far (when recording; ``write_video=False``: drop it,
        as after a failed episode) and release the renderer."""
        if self._recorder is not None:
            recorder, self._recorder = self._recorder, None
            if write_video:
                recorder.close(self.t)
            else:
                recorder.rec.close()

    def result(self) -> MissionResult:
        """The outcome and logs of the episode so far (:class:`MissionResult`)."""
        if not self._started:
            raise QuadgslError("Mission.result() before reset()")
        setup, body = self.setup, self.body
        x0, y0 = setup.start_xy
        res = MissionResult(
            scenario=setup.scenario.name,
            policy=setup.policy_spec if self.policy is not None else "external",
            start=(float(x0), float(y0)),
            seed=self.seed,
            source_xyz=self._source,
        )
        res.start_name = setup.start_name
        res.gas_unit = self.sensors.gas_unit
        res.fell = self.fell
        res.collision = self.collision
        res.success = self.reason == "success"
        res.reason = self.reason
        res.steps = len(self.actions)
        res.sim_seconds = float(self.t)
        res.physics_steps = body.steps * body.substeps
        res.log_t = np.asarray(self._log_t, dtype=float)
        res.log_xyz = np.asarray(self._log_xyz, dtype=float).reshape(-1, 3)
        res.log_rpy = np.asarray(self._log_rpy, dtype=float).reshape(-1, 3)
        res.sample_t = np.asarray(self.sensors.sample_t, dtype=float)
        res.sample_gas = np.asarray(self.sensors.sample_gas, dtype=float)
        res.sample_xyz = np.asarray(self.sensors.sample_xyz, dtype=float).reshape(-1, 3)
        res.cells = np.asarray(self.cells, dtype=int).reshape(-1, 2)
        res.cell_t = np.asarray(self.cell_t, dtype=float)
        res.cell_gas = np.asarray(self.cell_gas, dtype=float)
        res.cell_wind = np.asarray(self.cell_wind, dtype=float).reshape(-1, 2)
        res.actions = np.asarray(self.actions, dtype=int)
        res.replay = body.recorder.arrays()
        res.path_length_m = self.path_length_m()
        res.grid_path_length_m = float(self.grid_length_m)
        res.shortest_m = setup.shortest_m
        if setup.shortest_m > 0:
            res.overhead_rate = res.path_length_m / setup.shortest_m
            res.overhead_rate_grid = res.grid_path_length_m / setup.shortest_m
        end = self._data.xpos[self._trunk]
        src = self._source
        res.final_distance_m = float(np.hypot(end[0] - src[0], end[1] - src[1]))
        res.wall_seconds = time.perf_counter() - self._wall0
        return res

    # ------------------------------------------------------------------ the episode
    def _start_world(self) -> World:
        """The world with the robot standing at the start: the compiled world of the previous
        episode (``self.world``: same terrain and robot) reset in place, else a new build.
        Compiling is most of a reset's cost; ``mj_resetData`` restores every state a new
        ``MjData`` starts from, so the episode is the same either way."""
        x0, y0 = self.setup.start_xy
        world: World | None = getattr(self, "world", None)
        if (
            world is None
            or world.terrain != self.terrain
            or world.params != self.setup.robot_params
        ):
            return build_world(self.terrain, start=(x0, y0, 0.0), params=self.setup.robot_params)
        world.reset((x0, y0, 0.0))
        return world

    def _reset_state(self) -> None:
        self.t = -self.cfg.settle_s  # s since launch; negative while settling
        self.fell = False
        self.collision = False
        self.reason = ""
        self.target_xy = np.array([*self.setup.start_xy])
        self.yaw_ref = 0.0  # the start yaw, held by the yaw-rate feedback
        self.grid_length_m = 0.0
        self._log_period = 1.0 / self.cfg.log_hz
        self._next_log = -self.cfg.settle_s
        self._log_t: list[float] = []
        self._log_xyz: list[np.ndarray] = []
        self._log_rpy: list[tuple[float, float, float]] = []
        self.cell = self.setup.start_cell
        self.cells = []
        self.cell_t = []
        self.cell_gas = []
        self.cell_wind = []
        self.actions = []
        self._visits: dict[tuple[int, int], int] = {}

    def _settle(self) -> None:
        """Stand before launch (the sensors run: field time before launch), then log the launch
        pose and record the start cell's reading."""
        zero = (0.0, 0.0, 0.0)
        body = self.body
        t = -self.cfg.settle_s
        while t < -1e-9:
            self._tick(zero, t)
            t += body.dt
        self.t = 0.0
        row = body.log.buf[body.log.n - 1]
        self._log_t.append(0.0)
        self._log_xyz.append(self._data.xpos[self._trunk].copy())
        self._log_rpy.append((row[self._i_roll], row[self._i_pitch], row[self._i_yaw]))
        self._next_log = self._log_period
        self._record_cell()
        self.reason = self._end_reason()

    def _tick(self, command: tuple[float, float, float], t_launch: float) -> None:
        """One control period from time ``t_launch`` (s since launch; negative while settling)."""
        body, cfg = self.body, self.cfg
        body.step(command)
        t = t_launch + body.dt
        xyz = self._data.xpos[self._trunk]
        target = self.target_xy
        if self.pose_error is None:
            near = math.hypot(xyz[0] - target[0], xyz[1] - target[1]) <= cfg.reading_radius
        else:
            self.pose_error.step()
            bx, by, _ = self._pose()
            near = math.hypot(bx - target[0], by - target[1]) <= cfg.reading_radius
        self.sensors.sense(t, near)
        if t >= self._next_log - 1e-9 and t >= 0.0:
            row = body.log.buf[body.log.n - 1]
            self._log_t.append(t)
            self._log_xyz.append(xyz.copy())
            self._log_rpy.append((row[self._i_roll], row[self._i_pitch], row[self._i_yaw]))
            self._next_log = t + self._log_period
        self.fell = self.fell or body.fallen
        if self._recorder is not None:
            t_field = self._folded.fold(cfg.launch_offset_s + t)
            self._recorder.maybe_capture(t, t_field, self._log_xyz)

    def _approach(self) -> bool:
        """Walk toward :attr:`target_xy` until within ``arrive_tolerance`` (True), or a fall, the
        cell timeout or the time limit (False)."""
        body, cfg = self.body, self.cfg
        t_cell = self.t
        while not self.fell:
            x, y, yaw = self._pose()
            target = self.target_xy
            if math.hypot(x - target[0], y - target[1]) <= cfg.arrive_tolerance:
                return True
            if self.t - t_cell > cfg.cell_timeout_s or self.t >= cfg.time_limit_s:
                return False
            cmd = velocity_command(np.array((x, y)), yaw, target, self.yaw_ref, cfg, self._limits)
            self._tick(cmd, self.t)
            self.t += body.dt
        return False

    def _dwell(self) -> None:
        """Hold the target centre (stepping in place) for ``dwell_s`` before the next decision."""
        body, cfg = self.body, self.cfg
        t_dwell = self.t + cfg.dwell_s
        while not self.fell and self.t < t_dwell - 1e-9:
            x, y, yaw = self._pose()
            cmd = velocity_command(
                np.array((x, y)), yaw, self.target_xy, self.yaw_ref, cfg, self._limits, hold=True
            )
            self._tick(cmd, self.t)
            self.t += body.dt

    def _pose(self) -> tuple[float, float, float]:
        """The trunk's ``(x, y, yaw)`` (m, m, rad; world frame) as the mission logic knows it: the
        truth, or the believed pose with ``state = "estimated"``."""
        x, y, _ = self._data.xpos[self._trunk].tolist()
        yaw = float(self.body.log.buf[self.body.log.n - 1, self._i_yaw])
        if self.pose_error is None:
            return x, y, yaw
        return self.pose_error.believed(x, y, yaw)

    def true_cell(self) -> tuple[int, int]:
        """The cell ``(iy, ix)`` the true trunk position lies in."""
        return cell_of(self._data.xpos[self._trunk][:2], self.cfg.cell)

    def _record_cell(self) -> None:
        """Record the reading of the cell just reached (the start cell after settling)."""
        gas, wind = self.sensors.take_reading()
        self.cells.append(self.cell)
        self.cell_t.append(self.t)
        self.cell_gas.append(gas)
        self.cell_wind.append(wind)
        self._visits[self.cell] = self._visits.get(self.cell, 0) + 1

    def _end_reason(self) -> str:
        """Why the mission ends before the next decision ("" when it goes on)."""
        if self.fell:
            return "fell"
        # judged on the truth: with the ideal state the robot's cell holds the true trunk position
        cell = self.cell if self.pose_error is None else self.true_cell()
        if is_success_cell(cell, self.setup.source_cell):
            return "success"
        if len(self.actions) >= self.cfg.max_steps:
            return "max_steps"
        if self.t >= self.cfg.time_limit_s:
            return "time_limit"
        return ""

    def _info(self) -> dict[str, Any]:
        return {
            "reason": self.reason,
            "cell": self.cell,
            "t": float(self.t),
            "steps": len(self.actions),
            "success": self.reason == "success",
            "collision": self.collision,
            "fell": self.fell,
            "visits": self._visits.get(self.cell, 0),
            "action_mask": self.action_mask(),
        }

    def _transition(self) -> tuple[CellObservation, float | None, bool, bool, dict[str, Any]]:
        info = self._info()
        reward = None if self.reward is None else float(self.reward(info))
        terminated = self.reason in TERMINAL_REASONS
        truncated = self.reason in TRUNCATION_REASONS
        return self.observation, reward, terminated, truncated, info
