"""One campaign episode: an end-to-end mission on the walking robot, or the matching grid episode.

Modes:

- ``e2e``: :func:`quadgsl.sim.mission.run_mission` — the policy drives the full-body robot.
- ``grid``: the same map (occupancy dilated by the robot's footprint), the same start cell, the same
  field time at launch, the same policy, played on the batched grid environment
  (:class:`quadgsl.search.env.GridEnv`, one environment, no dihedral transform).

Each episode gives one row of the campaign's CSV table (:data:`COLUMNS`).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from quadgsl.search.env import EnvConfig, GridEnv
from quadgsl.search.maps import GridMaps
from quadgsl.search.obs import ObsConfig
from quadgsl.search.sensing import env_sensor_kind, sensed_params, sensing_height
from quadgsl.sim.mission import (
    MissionConfig,
    MissionSetup,
    grid_step_length,
    is_success_cell,
    policy_act,
    prepare_mission,
    reset_policy,
    run_mission,
)

MODES = ("e2e", "grid")

#: CSV columns, in order.
COLUMNS = (
    "mode", "scenario", "policy", "start", "seed", "success", "fell", "collision", "reason",
    "steps", "sim_seconds", "wall_seconds", "path_length_m", "grid_path_length_m", "shortest_m",
    "overhead_rate", "overhead_rate_grid", "final_distance_m", "error",
)  # fmt: skip


@dataclasses.dataclass(frozen=True)
class EpisodeTask:
    """One episode of a campaign (plain data: picklable for worker processes)."""

    mode: str
    scenario: str
    policy: str
    start: str
    seed: int
    max_steps: int | None = None
    #: impose rough ground on scenarios without a ``[terrain]`` table (MissionConfig.rough_default)
    rough: bool = False
    #: the grid episodes' sensing (``EnvConfig.sensing``); an e2e mission always senses with the
    #: robot's sensors.
    sensing: str = "robot"


def run_episode(task: EpisodeTask) -> dict[str, Any]:
    """Run one episode (module-level: the executor's worker function) → a CSV row dict."""
    cfg = MissionConfig(rough_default=task.rough)
    if task.max_steps is not None:
        cfg = dataclasses.replace(cfg, max_steps=int(task.max_steps))
    setup = prepare_mission(task.scenario, task.policy, task.start, cfg)
    if task.mode == "e2e":
        m = run_mission(setup, seed=task.seed).metrics()
    else:
        m = run_grid_episode(setup, seed=task.seed, sensing=task.sensing)
    row = {k: m.get(k) for k in COLUMNS}
    row.update(
        mode=task.mode,
        scenario=task.scenario,
        policy=task.policy,
        start=task.start,
        seed=task.seed,
        error="",
    )
    return row


def run_grid_episode(setup: MissionSetup, seed: int = 0, sensing: str = "robot") -> dict[str, Any]:
    """The grid-environment episode matching a mission setup: same occupancy, start cell, launch
    field time and policy (no dihedral transform), sensing ``ideal`` or ``robot`` (the field at
    e-nose height; a baseline then takes the sensor's detection threshold). Returns the metrics a
    mission reports (the walked path = the grid path; no falls)."""
    wall0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    _, policy_rng = rng.spawn(2)
    cfg = setup.cfg
    obs_cfg = _obs_config_of(setup)
    env = GridEnv(
        [_maps_at(setup, sensing_height(sensing))],
        1,
        np.random.default_rng(seed),
        EnvConfig(speed=cfg.speed, max_steps=cfg.max_steps, sensing=sensing),
        obs_cfg,
        transforms=False,
        autoreset=False,
    )
    env.reset_envs([0], [0], [0], np.array([setup.start_cell]), [cfg.launch_offset_s])
    reset_policy(setup.policy, policy_rng, setup)
    restore = _use_sensed_params(setup, env)
    reason, steps, grid_len = "", 0, 0.0
    collision = False
    if is_success_cell(setup.start_cell, setup.source_cell):
        reason = "success"
    while not reason:
        cell = (int(env.pos[0, 0]), int(env.pos[0, 1]))
        a = policy_act(
            setup.policy, cell, float(env.t[0]), float(env.last_conc[0]), env.last_wind[0], setup
        )
        _, _, _, trunc, info = env.step(np.array([a]), observe=False)
        steps += 1
        if info["collision"][0]:
            collision, reason = True, "collision"
        else:
            grid_len += grid_step_length(a) * cfg.cell
            if info["success"][0]:
                reason = "success"
            elif trunc[0]:
                reason = "max_steps"
    restore()
    shortest = setup.shortest_m
    ov = grid_len / shortest if shortest > 0 else None
    end = env.pos[0]
    src = np.asarray(setup.field.source, dtype=float)
    final = float(np.hypot((end[1] + 0.5) * cfg.cell - src[0], (end[0] + 0.5) * cfg.cell - src[1]))
    return dict(
        success=reason == "success",
        fell=False,
        collision=collision,
        reason=reason,
        steps=steps,
        sim_seconds=float(env.t[0]),
        wall_seconds=time.perf_counter() - wall0,
        path_length_m=grid_len,
        grid_path_length_m=grid_len,
        shortest_m=shortest,
        overhead_rate=ov,
        overhead_rate_grid=ov,
        final_distance_m=final,
    )


def _use_sensed_params(setup: MissionSetup, env: GridEnv) -> Callable[[], None]:
    """Give a baseline policy the detection threshold of the env's sensor (robot sensing);
    returns the function that puts its own constants back."""
    kind = env_sensor_kind(env, 0)
    params = getattr(setup.policy, "baseline_params", None)
    if kind is None or params is None:
        return lambda: None
    move_s = (float(env.move_dt[0]), float(env.move_dt[1]))
    policy: Any = setup.policy
    policy.baseline_params = sensed_params(params, kind, move_s, env.cfg.reading_s)

    def restore() -> None:
        policy.baseline_params = params

    return restore


def _maps_at(setup: MissionSetup, z: float | None) -> GridMaps:
    """The setup's grid maps, with the field resampled at height ``z`` m when given."""
    if z is None:
        return setup.maps
    at = GridMaps.from_field(setup.field, cell=setup.maps.cell, z=z)
    return dataclasses.replace(
        setup.maps, concentration=at.concentration, wind=at.wind, times=at.times, z=at.z
    )


def _obs_config_of(setup: MissionSetup) -> ObsConfig:
    """The policy's observation settings (a learned policy carries its own), else the defaults."""
    cfg = getattr(setup.policy, "obs_cfg", None)
    return cfg if isinstance(cfg, ObsConfig) else ObsConfig()
