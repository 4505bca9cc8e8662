"""One grid gas-source search as a Gymnasium environment, stepped with scalar code (B = 1).

``GasSearchEnv(maps, config, obs_config, transforms=True)``: the rules (moves, time,
measurements, rewards, episode end) are those of the batched :class:`quadgsl.search.env.GridEnv`,
and for the same episode the observations, rewards and flags are the batched environment's
(a B = 1 ``GridEnv`` samples and starts the episodes; the steps run on Python scalars and write
the same observation planes). ``quadgsl.envs.GasSearchGridEnv`` (``quadgsl/GasSearchGrid-v0``)
builds it from scenario names and adds rendering.

Observation ``(5, N, N)`` of ``obs_config.dtype`` (float16 by default): the channels of
``quadgsl.search.obs`` (visits, obstacles, log concentration, wind x, wind y) around the robot,
which sits in the centre cell ``(N // 2, N // 2)``. Axis 1 (rows) points north (row ``i`` is
``i − N // 2`` cells north of the robot), axis 2 (columns) points east, in the episode's frame
(with ``transforms=True`` each episode sees the map through one of the 8 rotations/reflections,
wind rotated alike). Bounds: visits/obstacles in [0, 1], log concentration ≥ 0, wind any finite
value. Action: heading ``k`` in ``0..7``, ``k = 0`` east, counter-clockwise in 45° steps; heading
``k`` moves the robot to window cell ``(N // 2, N // 2) + HEADING_OFFSETS_RC[k]``
(``quadgsl.search.maps``). ``info`` carries ``success``, ``collision`` and ``action_mask`` (the
headings that do not collide, also :meth:`GasSearchEnv.action_masks`, sb3-contrib's protocol).

Sensing: with ``config.sensing == "ideal"`` the steps run on Python scalars (the fast path); with
``"robot"`` every step is the B = 1 batch's ``GridEnv.step`` (the sensors of
:mod:`quadgsl.search.sensing`: one implementation with training and evaluation; the batch's
speed), its sensor noise seeded by ``reset(seed=...)`` through the episode generator.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from quadgsl import QuadgslError
from quadgsl.search.env import N_ACTIONS, EnvConfig, GridEnv, MapStack
from quadgsl.search.maps import DIHEDRAL, HEADING_OFFSETS_RC, HEADING_STEPS, GridMaps
from quadgsl.search.obs import (
    CH_CONC,
    CH_VISITS,
    CH_WIND_X,
    CH_WIND_Y,
    N_CHANNELS,
    ObsConfig,
)

#: the default: ideal sensing (the scalar step reads the cell's field value).
_ENV = EnvConfig(sensing="ideal")
_OBS = ObsConfig()


def observation_space(obs: ObsConfig) -> gym.spaces.Box:
    """The Box of one window: visits/obstacles in [0, 1], log concentration ≥ 0, wind any."""
    n, dt = obs.window, obs.np_dtype
    low = np.zeros((N_CHANNELS, n, n), dtype=dt)
    high = np.ones((N_CHANNELS, n, n), dtype=dt)
    big = np.finfo(dt).max  # unbounded channels: any finite value of the dtype
    high[CH_CONC] = big
    low[[CH_WIND_X, CH_WIND_Y]] = -big
    high[[CH_WIND_X, CH_WIND_Y]] = big
    return gym.spaces.Box(low, high, dtype=dt)


def free_heading_table(stack: MapStack) -> np.ndarray:
    """``(M, 8, S, S, 8)`` bool: per map, transform and cell, the headings that do not collide."""
    s = stack.S
    occ = np.ones(stack.occ_tf.shape[:2] + (s + 2, s + 2), dtype=bool)
    occ[:, :, 1 : s + 1, 1 : s + 1] = stack.occ_tf
    out = np.stack(
        [~occ[:, :, 1 + dy : 1 + dy + s, 1 + dx : 1 + dx + s] for dy, dx in HEADING_OFFSETS_RC],
        axis=-1,
    )
    return np.ascontiguousarray(out)


class GasSearchEnv(gym.Env[np.ndarray, np.int64]):
    """One grid search over ``maps`` (see the module docstring)."""

    # gymnasium declares ``metadata`` an instance attribute with a class-level default
    metadata: dict[str, Any] = {"render_modes": [], "render_fps": 8}  # noqa: RUF012

    def __init__(
        self,
        maps: list[GridMaps],
        config: EnvConfig = _ENV,
        obs_config: ObsConfig = _OBS,
        transforms: bool = True,
        render_mode: str | None = None,
    ) -> None:
        super().__init__()
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise QuadgslError(
                f"render_mode: {render_mode!r} is not one of {self.metadata['render_modes']}"
            )
        cfg, oc = config, obs_config
        if not oc.plain:
            raise QuadgslError(
                "GasSearchEnv: the observation is the plain five-channel window (no coarse or "
                "blind ObsConfig)"
            )
        #: robot sensing: steps go through the B = 1 batch (its sensors), not the scalar path.
        self._robot = cfg.sensing == "robot"
        self.render_mode = render_mode
        self.observation_space = observation_space(oc)
        self.action_space = gym.spaces.Discrete(N_ACTIONS)
        # the B = 1 batched env samples and starts episodes; steps run on scalars below
        self._grid = GridEnv(
            list(maps), 1, np.random.default_rng(0), cfg, oc, transforms, autoreset=False
        )
        st = self._grid.stack
        self._cfg, self._n, self._S = cfg, oc.window, st.S
        self._planes = self._grid.planes[0]  # (5, P, P) view: the batch's planes, written here
        self._pl = self._planes.reshape(-1)
        self._P = p = self._planes.shape[-1]
        r = oc.radius
        #: flat plane index of cell (0, 0) per channel
        self._ch0 = [(ch * p + r) * p + r for ch in range(N_CHANNELS)]
        # observation values of every cell and frame, flat (M·T·S·S); float32, as the batch's
        self._conc_obs = oc.conc_value(st.conc).reshape(-1)
        self._wind = st.wind.reshape(-1)
        self._frame_cells = st.S * st.S
        self._n_times = st.conc.shape[1]
        self._visits_tab = [float(oc.visits_value(np.int16(k))) for k in range(oc.visit_cap + 1)]
        self._wind_scale = np.float32(oc.wind_scale)
        self._free = free_heading_table(st)
        self._free_lists: dict[tuple[int, int], list[list[list[bool]]]] = {}
        self._cnt: list[int] = []
        self._steps_rc = [(int(dy), int(dx)) for dy, dx in HEADING_OFFSETS_RC]
        cell = st.cell
        self._move_dt = [
            cell / cfg.speed * (math.sqrt(2) if dx and dy else 1.0) for dx, dy in HEADING_STEPS
        ]
        self._move_len = [math.sqrt(2) if dx and dy else 1.0 for dx, dy in HEADING_STEPS]
        self._rot = DIHEDRAL.tolist()
        self._started = False
        self._trail: list[tuple[int, int]] = []

    # ----------------------------------------------------------------------------- episode
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        g = self._grid
        g.rng = self.np_random
        g.reset()
        st = g.stack
        m, k = int(g.map_id[0]), int(g.tf[0])
        self._m, self._k = m, k
        self._y, self._x = int(g.pos[0, 0]), int(g.pos[0, 1])
        self._sy, self._sx = int(g.src[0, 0]), int(g.src[0, 1])
        self._t, self._t_start, self._path, self._ret = 0.0, float(g.t_start[0]), 0.0, 0.0
        self._steps = 0
        self._occ_free = self._free[m, k]
        if (m, k) not in self._free_lists:
            self._free_lists[m, k] = self._occ_free.tolist()
        self._free_list = self._free_lists[m, k]
        self._orig = st.orig_flat[k]
        self._orig_list = self._orig.tolist()
        self._cnt = [0] * (self._S * self._S)
        self._cnt[self._y * self._S + self._x] = 1  # the start cell, measured by the batch
        self._t0, self._dt = float(st.t0[m]), float(st.dt[m])
        self._nf, self._lf, self._lc = (
            int(st.n_frames[m]),
            int(st.loop_first[m]),
            int(st.loop_count[m]),
        )
        self._r_k = self._rot[k]
        self._started = True
        self._trail = [(self._y, self._x)]
        mask = self._occ_free[self._y, self._x].copy()
        info = {"success": False, "collision": False, "action_mask": mask}
        if self.render_mode == "human":
            self.render()
        return self._window(), info

    def _frame(self) -> int:
        """Field frame of the current time (the rule of ``MapStack.frame``)."""
        i = math.floor((self._t_start + self._t - self._t0) / self._dt + 1e-9)
        if i >= self._nf:
            i = self._lf + (i - self._lf) % self._lc
        return min(max(i, 0), self._nf - 1)

    def _measure(self) -> None:
        """Sample the field at the robot's cell and write the observation planes there (the
        values of ``GridEnv._measure``)."""
        y, x = self._y, self._x
        cell = y * self._S + x
        src = (self._m * self._n_times + self._frame()) * self._frame_cells + self._orig_list[cell]
        wx, wy = self._wind.item(2 * src), self._wind.item(2 * src + 1)
        (a, b), (c, d) = self._r_k
        wx, wy = a * wx + b * wy, c * wx + d * wy  # exact: the entries are 0 or ±1
        self._cnt[cell] += 1
        at = y * self._P + x
        pl, ch0 = self._pl, self._ch0
        pl[ch0[CH_VISITS] + at] = self._visits_tab[min(self._cnt[cell], len(self._visits_tab) - 1)]
        # float32 values (exact in a Python float) rounded once to the plane dtype
        pl[ch0[CH_CONC] + at] = self._conc_obs.item(src)
        if self._wind_scale == 1.0:
            pl[ch0[CH_WIND_X] + at], pl[ch0[CH_WIND_Y] + at] = wx, wy
        else:
            pl[ch0[CH_WIND_X] + at] = np.float32(wx) / self._wind_scale
            pl[ch0[CH_WIND_Y] + at] = np.float32(wy) / self._wind_scale

    def _window(self) -> np.ndarray:
        n = self._n
        out: np.ndarray = self._planes[:, self._y : self._y + n, self._x : self._x + n].copy()
        return out

    def step(
        self, action: int | np.integer[Any]
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self._started:
            raise QuadgslError("step() before reset()")
        a = int(action)
        if not 0 <= a < N_ACTIONS:
            raise QuadgslError(f"action {action!r} is not a heading index in 0..7")
        if self._robot:
            return self._batch_step(a)
        cfg = self._cfg
        collision = not self._free_list[self._y][self._x][a]
        success = False
        if collision:
            reward = cfg.collision
        else:
            dy, dx = self._steps_rc[a]
            self._y += dy
            self._x += dx
            self._t += self._move_dt[a]
            self._path += self._move_len[a]
            self._measure()
            self._trail.append((self._y, self._x))
            visits = float(self._cnt[self._y * self._S + self._x])
            reward = cfg.step + cfg.revisit * min(visits - 1, cfg.revisit_cap)
            success = max(abs(self._y - self._sy), abs(self._x - self._sx)) <= 1
            if success:
                reward = reward + cfg.success
        self._steps += 1
        self._ret += reward
        terminated = success or collision
        truncated = not terminated and self._steps >= cfg.max_steps
        mask = self._occ_free[self._y, self._x].copy()
        info = {"success": success, "collision": collision, "action_mask": mask}
        if self.render_mode == "human":
            self.render()
        return self._window(), float(reward), terminated, truncated, info

    def _batch_step(self, a: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One step of the B = 1 batch (robot sensing), the scalar state following it."""
        g = self._grid
        _, reward, term, trunc, binfo = g.step(np.array([a], dtype=np.int64), observe=False)
        success, collision = bool(binfo["success"][0]), bool(binfo["collision"][0])
        if not collision:
            self._y, self._x = int(g.pos[0, 0]), int(g.pos[0, 1])
            self._t, self._path = float(g.t[0]), float(g.path[0])
            self._trail.append((self._y, self._x))
        self._steps = int(g.steps[0])
        r = float(reward[0])
        self._ret += r
        mask = self._occ_free[self._y, self._x].copy()
        info = {"success": success, "collision": collision, "action_mask": mask}
        if self.render_mode == "human":
            self.render()
        return self._window(), r, bool(term[0]), bool(trunc[0]), info

    def action_masks(self) -> np.ndarray:
        """``(8,)`` bool: the headings that do not collide from the current cell."""
        if not self._started:
            raise QuadgslError("action_masks() before reset()")
        out: np.ndarray = self._occ_free[self._y, self._x].copy()
        return out

    # ----------------------------------------------------------------------------- drawing
    def render(self) -> np.ndarray | None:
        """Nothing to draw here (``quadgsl.envs.GasSearchGridEnv`` renders)."""
        return None
