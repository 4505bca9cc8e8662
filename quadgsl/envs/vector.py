"""``GridVectorEnv``: the batched grid environment as a ``gymnasium.vector.VectorEnv``.

``gymnasium.make_vec("quadgsl/GasSearchGrid-v0", num_envs=N, vectorization_mode=
"vector_entry_point")`` builds it with the single environment's kwargs (``grid.ENV_KWARGS``
except ``render_mode``). Observations ``(N, 5, W, W)`` and actions ``(N,)`` as in
:mod:`quadgsl.envs.grid`; ``info`` holds ``success``, ``collision`` ``(N,)`` and ``action_mask``
``(N, 8)`` with their ``_key`` masks, as ``SyncVectorEnv`` would merge them.

Autoreset: ``AutoresetMode.NEXT_STEP`` (Gymnasium's default): the step after an episode ends
resets that environment instead of moving it, returning the new episode's first observation,
reward 0 and ``terminated = truncated = False``. Sub-environment ``i`` has its own random
generator, seeded with ``seed + i`` by ``reset(seed=seed)`` (as ``SyncVectorEnv`` seeds its
environments), so it plays the same episodes as ``GasSearchGridEnv`` reset with ``seed + i``
(map, transform, start, field time). With ``sensing="robot"`` the sensor noise of all envs comes
from one generator of the batch (seeded from the reset's seeds), so the readings are not those
of the single environment: same seeds, same run.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from quadgsl import QuadgslError
from quadgsl.envs.grid import DEFAULT_SCENARIOS, check_kwargs, grid_setup
from quadgsl.search.env import N_ACTIONS, EnvConfig, GridEnv
from quadgsl.search.gym_env import free_heading_table, observation_space
from quadgsl.search.maps import GridMaps
from quadgsl.search.obs import ObsConfig


class GridVectorEnv(gym.vector.VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """``num_envs`` grid searches stepped together (see the module docstring)."""

    # gymnasium declares ``metadata`` an instance attribute with a class-level default
    metadata: dict[str, Any] = {  # noqa: RUF012
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": [],
    }

    def __init__(
        self,
        num_envs: int = 1,
        scenarios: str | GridMaps | Sequence[str | GridMaps] = DEFAULT_SCENARIOS,
        sensing: str = "ideal",
        obs_dtype: str = "float32",
        max_steps: int = EnvConfig().max_steps,
        transforms: bool = True,
        window: int = ObsConfig().window,
        **unknown: Any,
    ) -> None:
        if unknown.get("render_mode") is not None:
            raise QuadgslError("render_mode: the vector environment does not render")
        unknown.pop("render_mode", None)
        check_kwargs(unknown)
        if int(num_envs) < 1:
            raise QuadgslError(f"num_envs: must be ≥ 1, got {num_envs}")
        self.setup = setup = grid_setup(
            scenarios, sensing, obs_dtype, max_steps, transforms, window
        )
        self.num_envs = n = int(num_envs)
        self.single_observation_space = observation_space(setup.obs_config)
        self.single_action_space = gym.spaces.Discrete(N_ACTIONS)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self.grid = GridEnv(
            setup.maps,
            n,
            np.random.default_rng(0),
            setup.config,
            setup.obs_config,
            setup.transforms,
            autoreset=False,
        )
        self._free = free_heading_table(self.grid.stack)  # (M, 8, S, S, 8)
        self._rngs: list[np.random.Generator] = [seeding.np_random(None)[0] for _ in range(n)]
        self._autoreset = np.zeros(n, dtype=bool)
        self._all = np.ones(n, dtype=bool)
        self._started = False

    def _start(self, idx: np.ndarray) -> None:
        """New episodes in envs ``idx``, each sampled from its own generator.

        Each generator makes the draws of ``GridEnv.sample_episodes(1)`` in the same order and
        form (map, transform, start, field time); the arithmetic on them runs once for all envs.
        """
        g = self.grid
        st = g.stack
        n = len(idx)
        multi = len(st.maps) > 1
        m = np.zeros(n, dtype=np.int64)
        tf = np.zeros(n, dtype=np.int64)
        u = np.empty((n, 2))
        for j, i in enumerate(idx.tolist()):
            rng = self._rngs[i]
            if multi:
                m[j] = rng.choice(len(st.maps), size=1)[0]
            if g.transforms:
                tf[j] = rng.integers(0, 8, size=1)[0]
            u[j] = rng.random(2)  # the start's and the field time's draws
        k = np.floor(u[:, 0] * st.n_starts[m]).astype(np.int64)
        first = st.t0[m] + st.loop_first[m] * st.dt[m]
        t0 = first + u[:, 1] * (st.loop_count[m] * st.dt[m])
        g.reset_envs(idx, m, tf, st.starts[m, k], t0)

    def _info(self, success: np.ndarray, collision: np.ndarray) -> dict[str, Any]:
        return {
            "success": success,
            "_success": self._all.copy(),
            "collision": collision,
            "_collision": self._all.copy(),
            "action_mask": self.action_masks(),
            "_action_mask": self._all.copy(),
        }

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset all envs, or those of ``options["reset_mask"] (N,) bool``; ``seed`` an int
        (env ``i`` gets ``seed + i``) or one seed per env."""
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, int | np.integer):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise QuadgslError(f"reset: {len(seeds)} seeds for {n} environments")
        mask = self._all if options is None else options.get("reset_mask", self._all)
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != (n,):
            raise QuadgslError(f"reset: reset_mask must be ({n},) bool, got shape {mask.shape}")
        if not self._started and not mask.all():
            raise QuadgslError("reset: the first reset must reset every environment")
        idx = np.flatnonzero(mask)
        for i in idx:
            if seeds[i] is not None:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        sensors = self.grid.sensors
        given = [int(s) for s in (seeds[i] for i in idx) if s is not None]
        if sensors is not None and given:
            # robot sensing: the batch's sensor noise, one generator for all envs, from the seeds
            sensors.rng = np.random.default_rng(given)
        self._start(idx)
        self._autoreset[idx] = False
        self._started = True
        z = np.zeros(n, dtype=bool)
        return self.grid.observe(), self._info(z, z.copy())

    def step(
        self, actions: np.ndarray | Sequence[int]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._started:
            raise QuadgslError("step() before reset()")
        a = np.asarray(actions, dtype=np.int64)
        ar = self._autoreset
        # envs due for an autoreset are stepped too (any valid heading), then restarted
        _, reward, terminated, truncated, info = self.grid.step(a, observe=False)
        success, collision = info["success"], info["collision"]
        if ar.any():
            idx = np.flatnonzero(ar)
            self._start(idx)
            reward[idx] = 0.0
            terminated[idx] = truncated[idx] = False
            success[idx] = collision[idx] = False
        self._autoreset = terminated | truncated
        return (
            self.grid.observe(),
            reward,
            terminated,
            truncated,
            self._info(success, collision),
        )

    def action_masks(self) -> np.ndarray:
        """``(N, 8)`` bool: the headings that do not collide, per environment."""
        g = self.grid
        out: np.ndarray = self._free[g.map_id, g.tf, g.pos[:, 0], g.pos[:, 1]]
        return out
