"""The walking robot as a Gymnasium environment: ``quadgsl/GasSearchBody-v0``.

One episode is one end-to-end mission (:mod:`quadgsl.sim.mission`, the same code as
``quadgsl run``): at each decision the agent picks one of 8 headings
(:data:`quadgsl.search.maps.HEADING_STEPS`: 0 = east, counter-clockwise in 45° steps); ``step``
walks the MuJoCo robot to the centre of the neighbouring cell under the three-layer controller
while the gas sensor and the anemometer sample the plume field at the sensor sites, then dwells
there and records the cell's reading.

- **Observation**: the ``(5, N, N)`` window the DQN sees (:mod:`quadgsl.search.obs`), built from the
  robot's cell history and readings by the deployment
  :class:`~quadgsl.search.deploy.ObservationBuilder` exactly as the ``dqn`` policy of
  ``quadgsl run`` builds it (one record per reached cell, at the cell centre). The values are those
  of ``obs_config`` (rounded to its storage dtype, float16 by default, as the grid environment
  stores them); ``obs_dtype`` is the dtype of the returned array (float32 by default: the
  network's input).
- **Action**: ``Discrete(8)``; :meth:`GasSearchBodyEnv.action_masks` gives the headings whose next
  cell is on the map and free.
- **Reward**: the grid environment's terms (:class:`quadgsl.search.env.EnvConfig`): ``step`` +
  ``revisit · min(P − 1, revisit_cap)`` per reached cell (P = arrivals there, this one included),
  plus ``success`` on reaching the source cell or a neighbour; ``collision`` alone on a move into
  an obstacle / off the map and also when the move fails physically (a fall or a stuck robot).
- **End**: ``terminated`` on success, collision, fall or stuck (the mission's
  :data:`~quadgsl.sim.mission.TERMINAL_REASONS`); ``truncated`` when the decision budget
  ``max_steps`` or the mission's time limit runs out.
- **info**: the mission's ``reason``, ``cell`` ``(iy, ix)``, ``t`` (s since launch), ``steps``,
  ``success``, ``collision``, ``fell``, ``visits``, ``action_mask (8,)`` bool, plus the physical
  metrics ``path_length_m`` (walked trunk path, sway-averaged), ``grid_path_length_m`` (cell to
  cell), ``sim_seconds`` (since launch) and ``shortest_m`` (A* from the start to the goal).
- **Render**: ``render_mode="rgb_array"`` → the mission video's frame ``(H, W, 3)`` uint8 (follow
  camera, plume filaments, source marker, trunk trail; :mod:`quadgsl.envs.body_render`).

Options (``gymnasium.make("quadgsl/GasSearchBody-v0", **options)``): ``scenario`` (a name, a TOML /
field path, or a scenario object given with its ``field``), ``start`` (a named start of the
scenario, ``"X,Y"`` m, ``(x, y)``, or ``"random"``: a free start cell that can reach the source,
drawn at each reset from the env's generator), ``max_steps`` (decision budget, default
``MissionConfig.max_steps``), ``obs_dtype`` (``"float32"`` | ``"float16"``), ``rough`` (rough ground
on a scenario without ``[terrain]``), ``render_mode``, and ``mission_config`` /
``obs_config`` / ``reward_config`` / ``controller_config`` for the full parameter sets. The seed
of ``reset(seed=s)`` is the mission seed (sensor noise): ``reset(seed=s)`` replays
``quadgsl run --seed s``; ``reset()`` draws a fresh mission seed from the env's generator.
"""

from __future__ import annotations

import dataclasses
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np

from quadgsl import QuadgslError
from quadgsl.control.config import ControllerConfig
from quadgsl.envs.body_render import BodyFrameRenderer
from quadgsl.envs.registration import BODY_ENV_ID, register_envs
from quadgsl.robot.params import RobotParams
from quadgsl.search.deploy import ObservationBuilder
from quadgsl.search.env import N_ACTIONS, EnvConfig
from quadgsl.search.obs import CH_CONC, CH_WIND_X, CH_WIND_Y, N_CHANNELS, OBS_DTYPES, ObsConfig
from quadgsl.sim.mission import (
    TERMINAL_REASONS,
    CellObservation,
    Mission,
    MissionConfig,
    MissionField,
    MissionScenario,
    MissionSetup,
    cell_centre,
    grid_maps,
    load_navigation,
    prepare_mission,
)

#: The Gymnasium id of the full-body environment.
ENV_ID = BODY_ENV_ID
#: The keyword options :class:`GasSearchBodyEnv` accepts.
OPTIONS = (
    "scenario",
    "start",
    "max_steps",
    "obs_dtype",
    "rough",
    "render_mode",
    "field",
    "mission_config",
    "obs_config",
    "reward_config",
    "controller_config",
)
#: The policy spec handed to ``prepare_mission``: the env's agent picks the headings, so the
#: set-up's own policy is never asked; a baseline needs neither torch nor a checkpoint.
_SETUP_POLICY = "random"


def register_body_env() -> None:
    """Register :data:`ENV_ID` with Gymnasium (idempotent; :func:`register_envs` does it on
    ``import quadgsl.envs``)."""
    register_envs()


def body_reward(info: dict[str, Any], cfg: EnvConfig) -> float:
    """The grid environment's reward (module docstring) of a mission step's ``info``."""
    if info["collision"] or info["reason"] in TERMINAL_REASONS - {"success"}:
        return float(cfg.collision)
    reward = cfg.step + cfg.revisit * min(int(info["visits"]) - 1, cfg.revisit_cap)
    if info["success"]:
        reward += cfg.success
    return float(reward)


def observation_space(obs_cfg: ObsConfig, dtype: np.dtype[Any]) -> gym.spaces.Box:
    """The ``(5, N, N)`` Box of the window: visits and obstacles in [0, 1], log concentration
    ≥ 0, wind unbounded (any finite value of ``dtype``)."""
    n = obs_cfg.window
    low = np.zeros((N_CHANNELS, n, n), dtype=dtype)
    high = np.ones((N_CHANNELS, n, n), dtype=dtype)
    big = np.finfo(dtype).max
    high[CH_CONC] = big
    low[[CH_WIND_X, CH_WIND_Y]] = -big
    high[[CH_WIND_X, CH_WIND_Y]] = big
    return gym.spaces.Box(low, high, dtype=dtype)


class GasSearchBodyEnv(gym.Env):
    """The full-body gas-source search as a Gymnasium environment (see the module docstring)."""

    # gymnasium declares ``metadata`` an instance attribute with a class-level default
    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 4}  # noqa: RUF012

    def __init__(self, **options: Any) -> None:
        super().__init__()
        unknown = sorted(set(options) - set(OPTIONS))
        if unknown:
            raise QuadgslError(
                f"{ENV_ID}: unknown option(s) {', '.join(unknown)}; expected any of "
                f"{', '.join(OPTIONS)}"
            )
        self.render_mode = _render_mode(options.get("render_mode"))
        dtype = options.get("obs_dtype", "float32")
        if dtype not in OBS_DTYPES:
            raise QuadgslError(f"{ENV_ID}: obs_dtype must be one of {OBS_DTYPES}, got {dtype!r}")
        self.obs_cfg: ObsConfig = _option(options, "obs_config", ObsConfig, ObsConfig())
        self.reward_cfg: EnvConfig = _option(options, "reward_config", EnvConfig, EnvConfig())
        self.controller_config: ControllerConfig | None = _option(
            options, "controller_config", ControllerConfig, None
        )
        self.mission_cfg = _mission_config(options)
        self.scenario: str | MissionScenario = options.get("scenario", "lab")
        self.field: MissionField | None = options.get("field")
        start = options.get("start", "random")
        self.random_start = isinstance(start, str) and start.strip().lower() == "random"
        # validated now (bad scenario, start in an obstacle): a random start has one per reset
        self.setup = self._prepare(start if not self.random_start else _any_start(self))
        self._obs_dtype = np.dtype(dtype)
        self.observation_space = observation_space(self.obs_cfg, self._obs_dtype)
        self.action_space = gym.spaces.Discrete(N_ACTIONS)
        self.mission: Mission | None = None
        self._builder: ObservationBuilder | None = None
        self._renderer: BodyFrameRenderer | None = None
        self._n_cells = 0

    # ------------------------------------------------------------------ gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """A new mission; ``seed`` is the mission seed (module docstring)."""
        super().reset(seed=seed)
        mission_seed = int(seed) if seed is not None else int(self.np_random.integers(2**31))
        if self.random_start:
            self.setup = self._prepare(self._random_start())
        self._close_mission()
        self.mission = self._next_mission()
        obs, info = self.mission.reset(mission_seed)
        self._builder = ObservationBuilder(
            self.setup.occupancy, self.mission_cfg.cell, self.obs_cfg
        )
        self._n_cells = 0
        return self._observe(obs), self._info(info)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Walk one cell along heading ``action`` (0..7)."""
        mission = self._running()
        a = int(np.asarray(action).item()) if isinstance(action, np.ndarray) else action
        obs, reward, terminated, truncated, info = mission.step(a)
        assert reward is not None  # the env passes its reward to the mission
        return self._observe(obs), reward, terminated, truncated, self._info(info)

    def action_masks(self) -> np.ndarray:
        """``(8,)`` bool: the headings whose next cell is on the map and free."""
        return self._running(ended_ok=True).action_mask()

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """The current frame ``(H, W, 3)`` uint8 with ``render_mode="rgb_array"``, else None."""
        if self.render_mode is None:
            return None
        mission = self._running(ended_ok=True)
        if self._renderer is None:
            self._renderer = BodyFrameRenderer(mission.world, self.setup, self.mission_cfg)
        return self._renderer.frame(mission.field_time, mission.trunk_log)

    def close(self) -> None:
        self._close_mission()
        super().close()

    # ------------------------------------------------------------------ helpers
    def _prepare(self, start: str | tuple[float, float]) -> MissionSetup:
        if not isinstance(self.scenario, str) and self.field is None:
            raise QuadgslError(f"{ENV_ID}: a scenario object needs its field (option field=...)")
        return prepare_mission(
            self.scenario, _SETUP_POLICY, start, self.mission_cfg, field=self.field
        )

    def _next_mission(self) -> Mission:
        """The mission of the next episode: the current one while the set-up is unchanged, else a
        new one on :attr:`setup` that inherits the compiled world (``Mission.reset`` reuses a
        world of the same terrain and robot instead of compiling one: most of a reset's cost)."""
        old = self.mission
        if old is not None and old.setup is self.setup:
            return old
        mission = Mission(
            self.setup,
            controller_config=self.controller_config,
            reward=partial(body_reward, cfg=self.reward_cfg),
        )
        if old is not None:
            mission.world = old.world
        return mission

    def _random_start(self) -> tuple[float, float]:
        starts = self.setup.maps.free_starts()
        iy, ix = starts[int(self.np_random.integers(len(starts)))]
        x, y = cell_centre((int(iy), int(ix)), self.mission_cfg.cell)
        return float(x), float(y)

    def _observe(self, obs: CellObservation) -> np.ndarray:
        """Add the readings of newly reached cells to the builder and build the window."""
        mission, builder = self.mission, self._builder
        assert mission is not None and builder is not None
        for k in range(self._n_cells, len(mission.cells)):
            pos = cell_centre(mission.cells[k], self.mission_cfg.cell)
            builder.add(pos, mission.cell_t[k], mission.cell_gas[k], mission.cell_wind[k])
        self._n_cells = len(mission.cells)
        window = builder.build(obs.position)
        return window if window.dtype == self._obs_dtype else window.astype(self._obs_dtype)

    def _info(self, info: dict[str, Any]) -> dict[str, Any]:
        mission = self.mission
        assert mission is not None
        return {
            **info,
            "path_length_m": mission.path_length_m(),
            "grid_path_length_m": float(mission.grid_length_m),
            "sim_seconds": float(mission.t),
            "shortest_m": float(self.setup.shortest_m),
        }

    def _running(self, ended_ok: bool = False) -> Mission:
        if self.mission is None:
            raise QuadgslError(f"{ENV_ID}: call reset() first")
        if not ended_ok and self.mission.done:
            raise QuadgslError(
                f"{ENV_ID}: step() after the episode ended ({self.mission.reason}); call reset()"
            )
        return self.mission

    def _close_mission(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self.mission is not None:
            self.mission.close()


def _render_mode(mode: Any) -> str | None:
    if mode not in (None, "rgb_array"):
        raise QuadgslError(f"{ENV_ID}: render_mode must be 'rgb_array' or None, got {mode!r}")
    return None if mode is None else "rgb_array"


def _option(options: dict[str, Any], name: str, kind: type, default: Any) -> Any:
    value = options.get(name, default)
    if value is not None and not isinstance(value, kind):
        raise QuadgslError(f"{ENV_ID}: {name} must be a {kind.__name__}, got {value!r}")
    return value


def _mission_config(options: dict[str, Any]) -> MissionConfig:
    """``mission_config`` (default ``MissionConfig()``) with ``max_steps`` and ``rough``."""
    cfg: MissionConfig = _option(options, "mission_config", MissionConfig, MissionConfig())
    changes: dict[str, Any] = {}
    if options.get("max_steps") is not None:
        steps = options["max_steps"]
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise QuadgslError(f"{ENV_ID}: max_steps must be a positive integer, got {steps!r}")
        changes["max_steps"] = int(steps)
    if options.get("rough") is not None:
        changes["rough_default"] = bool(options["rough"])
    return dataclasses.replace(cfg, **changes) if changes else cfg


def _any_start(env: GasSearchBodyEnv) -> tuple[float, float]:
    """A start for validating the scenario of a random-start env: its first free start cell."""
    cell, radius = env.mission_cfg.cell, RobotParams().footprint_radius
    if isinstance(env.scenario, str):
        maps = load_navigation(env.scenario, cell, radius, env.mission_cfg.nav_grid)[2]
    elif env.field is None:
        raise QuadgslError(f"{ENV_ID}: a scenario object needs its field (option field=...)")
    else:
        maps = grid_maps(env.field, cell, radius, env.mission_cfg.nav_grid)
    starts = maps.free_starts()
    if len(starts) == 0:
        raise QuadgslError(
            f"{ENV_ID}: scenario {maps.name!r} has no free start cell that can reach the source"
        )
    x, y = cell_centre((int(starts[0][0]), int(starts[0][1])), cell)
    return float(x), float(y)
