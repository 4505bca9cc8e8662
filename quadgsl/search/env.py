"""The batched grid environment: B gas-source searches stepped at once with array operations.

Each environment holds one of the scenario maps (all padded to one square ``S × S`` grid whose
extra cells count as obstacles, i.e. "outside the map"), seen through one of the 8 dihedral
transforms (``maps.DIHEDRAL``; the wind vectors are rotated with the grid). A step moves the
robot one cell along a heading (0 = east, counter-clockwise in 45° steps, in the transformed
frame) and measures concentration and wind at the new cell from the field frame at the current
time. Time advances by the travel time: ``cell / speed`` orthogonally, ``√2`` times that
diagonally (0.5 m at 0.2 m/s → 2.5 s / 3.54 s). Field time = a random start time in the
stationary part of the field + the episode time, looped as described in ``maps``.

Episode end: success when the robot is in the source cell or one of its 8 neighbours; collision
when the chosen move would enter a blocked cell or leave the map (the robot does not move); or
truncation after ``max_steps``. Reward per step: ``step`` + ``revisit · min(P − 1, revisit_cap)``
(P = visits of the new cell, counting this one), ``success`` on reaching the goal, ``collision``
(instead of the others) on a collision. Finished environments reset in the same call
(``autoreset``): the returned observation is then the first one of the new episode and ``info``
holds the finished episode's figures.

Observation windows (``obs.py``, ``ObsConfig.dtype``, float16 by default) are cut from per-env
padded channel planes ``(B, 5, S+2r, S+2r)`` (``r = N // 2``, padding = outside the map) that
change only where a measurement lands (the robot's cell) and at a reset; a step copies each env's
window out of its planes (one fancy-indexing gather).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import ArrayLike

from quadgsl import QuadgslError
from quadgsl.io import DictRoundTrip
from quadgsl.search import env_coarse as ec
from quadgsl.search.maps import (
    DIHEDRAL,
    HEADING_OFFSETS_RC,
    HEADING_STEPS,
    GridMaps,
    transform_grid,
)
from quadgsl.search.obs import (
    CH_CONC,
    CH_OBSTACLE,
    CH_VISITS,
    CH_WIND_X,
    CH_WIND_Y,
    N_CHANNELS,
    ObsConfig,
)
from quadgsl.search.sensing import GAS_SENSORS, GridSensors, check_sensing, gas_sensor_kind

N_ACTIONS = 8


@dataclass(frozen=True)
class EnvConfig(DictRoundTrip):
    """Grid-environment constants (see the module docstring for how they are used)."""

    #: walking speed (m/s): the servo quadruped's comfortable trot.
    speed: float = 0.2
    #: step limit of an episode: the paper's 450.
    max_steps: int = 450
    #: reward on reaching the source cell or a neighbour: the only positive reward.
    success: float = 1.0
    #: reward of a move into an obstacle / off the map (ends the episode): as bad as success is
    #: good.
    collision: float = -1.0
    #: reward of every move: a small cost so that short searches score higher.
    step: float = -0.01
    #: reward per earlier visit of the new cell: discourages circling (the paper's P_t penalty).
    revisit: float = -0.01
    #: the revisit penalty stops growing after this many earlier visits (bounded reward scale).
    revisit_cap: int = 3
    #: ``robot``: the robot's sensors at e-nose height, with noise and dynamics
    #: (:mod:`quadgsl.search.sensing`); ``ideal``: the cell's field value, noise- and lag-free.
    sensing: str = "robot"
    #: robot sensing's gas sensor: ``auto`` (the scenario's gas: CO2 → NDIR, else PID) | ``pid``
    #: | ``co2`` | ``mox`` (TGS2620).
    gas_sensor: str = "auto"
    #: robot sensing: a cell's reading averages the samples within this distance (m) of the
    #: cell centre on the final approach (``MissionConfig.reading_radius``).
    reading_radius: float = 0.15

    def __post_init__(self) -> None:
        check_sensing(self.sensing, "sensing mode")
        if self.gas_sensor not in GAS_SENSORS:
            raise QuadgslError(
                f"unknown gas sensor {self.gas_sensor!r} (one of {', '.join(GAS_SENSORS)})"
            )
        if not (self.speed > 0 and 0 < self.reading_radius <= 1.0):
            raise QuadgslError(
                f"EnvConfig: speed must be > 0 m/s and reading_radius in (0, 1] m, got "
                f"{self.speed}, {self.reading_radius}"
            )

    @property
    def reading_s(self) -> float:
        """The final-approach time (s) a robot-sensing cell reading averages over."""
        return self.reading_radius / self.speed

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> EnvConfig:
        """A stored config (checkpoint, ONNX metadata); one stored without a ``sensing`` entry
        was made with ``ideal`` sensing."""
        return super().from_dict({"sensing": "ideal", **d})


def _child(rng: np.random.Generator) -> np.random.Generator:
    """An independent generator derived from ``rng`` (spawned; drawn from it when it has no seed
    sequence)."""
    try:
        return rng.spawn(1)[0]
    except (TypeError, ValueError):
        return np.random.default_rng(int(rng.integers(2**63)))


def _json_bytes(value: Any) -> np.ndarray:
    """``value`` as JSON in a uint8 array (a generator state among the state arrays)."""
    return np.frombuffer(json.dumps(value).encode(), dtype=np.uint8).copy()


class MapStack:
    """The maps of a batch padded to one square ``S × S`` grid (extra cells blocked), plus their
    8 transformed occupancy grids and observation templates (built once)."""

    def __init__(self, maps: list[GridMaps], obs: ObsConfig, size: int | None = None) -> None:
        if not maps:
            raise QuadgslError("no scenario maps given")
        cells = {m.cell for m in maps}
        if len(cells) != 1:
            raise QuadgslError(f"maps of different cell sizes in one batch: {sorted(cells)}")
        self.maps = list(maps)
        self.cell = cells.pop()
        s = max(max(m.shape) for m in maps)
        self.S = s = max(s, size or 0)
        r = obs.pad
        M = len(maps)
        T = max(len(m.times) for m in maps)
        self.occ = np.ones((M, s, s), dtype=bool)
        self.conc = np.zeros((M, T, s, s), dtype=np.float32)
        self.wind = np.zeros((M, T, s, s, 2), dtype=np.float32)
        self.t0 = np.zeros(M)
        self.dt = np.zeros(M)
        self.loop_first = np.zeros(M, dtype=np.int64)
        self.loop_count = np.zeros(M, dtype=np.int64)
        self.n_frames = np.zeros(M, dtype=np.int64)
        self.source = np.zeros((M, 2), dtype=np.int64)
        starts = [m.free_starts() for m in maps]
        self.n_starts = np.array([len(st) for st in starts], dtype=np.int64)
        if (self.n_starts == 0).any():
            bad = maps[int(np.argmin(self.n_starts))].name
            raise QuadgslError(f"scenario {bad}: no free start cell can reach the source")
        self.starts = np.zeros((M, self.n_starts.max(), 2), dtype=np.int64)
        for i, m in enumerate(maps):
            ny, nx = m.shape
            self.occ[i, :ny, :nx] = m.occupancy
            nt = len(m.times)
            self.conc[i, :nt, :ny, :nx] = m.concentration
            self.wind[i, :nt, :ny, :nx] = m.wind
            self.t0[i], self.dt[i], self.n_frames[i] = m.times[0], m.frame_dt, nt
            self.loop_first[i], self.loop_count[i] = m.loop_frames
            self.source[i] = m.source_cell
            self.starts[i, : len(starts[i])] = starts[i]
        # transformed occupancy (M, 8, S, S) and the obstacle channel templates with the border

        self.occ_tf = np.stack(
            [np.stack([transform_grid(o, k) for k in range(8)]) for o in self.occ]
        )
        self.obstacle_tpl = np.ones((M, 8, s + 2 * r, s + 2 * r), dtype=obs.np_dtype)
        self.obstacle_tpl[:, :, r : r + s, r : r + s] = self.occ_tf
        #: the coarse planes' obstacle channel (M, 8, Sp + 2R, Sp + 2R), R = N // 2 (coarse only).
        self.coarse_tpl = ec.coarse_template(self.obstacle_tpl, r, s, obs)
        # transformed flat cell iy·S + ix → original flat cell, per transform (8, S·S)
        iy, ix = np.divmod(np.arange(s * s), s)
        u = np.stack([ix, iy], axis=1) * 2 - (s - 1)  # doubled (x, y) offsets from the centre
        back = (np.einsum("kji,nj->kni", DIHEDRAL, u) + (s - 1)) // 2  # M^T u
        self.orig_flat = back[..., 1] * s + back[..., 0]

    def frame(self, m: np.ndarray, t_field: np.ndarray) -> np.ndarray:
        """Frame index per env for field times ``t_field (B,)`` s, looping past the end."""
        idx = np.floor((t_field - self.t0[m]) / self.dt[m] + 1e-9).astype(np.int64)
        first, count, n = self.loop_first[m], self.loop_count[m], self.n_frames[m]
        idx = np.where(idx >= n, first + (idx - first) % count, idx)
        out: np.ndarray = np.clip(idx, 0, n - 1)
        return out


class GridEnv:
    """B grid environments stepped together. Arrays are ``(B, ...)``; cells ``(iy, ix)`` are in
    each environment's transformed ``S × S`` frame."""

    def __init__(
        self,
        maps: list[GridMaps] | MapStack,
        num_envs: int,
        rng: np.random.Generator,
        config: EnvConfig = EnvConfig(),
        obs_config: ObsConfig = ObsConfig(),  # noqa: B008 (frozen)
        transforms: bool = True,
        autoreset: bool = True,
    ) -> None:
        self.cfg = config
        self.obs_cfg = obs_config
        self.stack = maps if isinstance(maps, MapStack) else MapStack(list(maps), obs_config)
        self.B = int(num_envs)
        self.rng = rng
        self.transforms = transforms
        self.autoreset = autoreset
        s, r, B = self.stack.S, obs_config.pad, self.B
        #: planes padding (cells of "outside" around the map).
        self.r = r
        ec.check_stack(self.stack.obstacle_tpl, self.stack.coarse_tpl, s, obs_config)
        cell = self.stack.cell
        self.move_dt = np.array(
            [cell / config.speed * (math.sqrt(2) if dx and dy else 1.0) for dx, dy in HEADING_STEPS]
        )
        self.move_len = np.array([math.sqrt(2) if dx and dy else 1.0 for dx, dy in HEADING_STEPS])
        self.planes = np.zeros((B, N_CHANNELS, s + 2 * r, s + 2 * r), dtype=obs_config.np_dtype)
        self.count = np.zeros((B, s, s), dtype=np.int16)
        self.map_id = np.zeros(B, dtype=np.int64)
        self.tf = np.zeros(B, dtype=np.int64)
        self.pos = np.zeros((B, 2), dtype=np.int64)
        self.start = np.zeros((B, 2), dtype=np.int64)
        self.src = np.zeros((B, 2), dtype=np.int64)
        self.t = np.zeros(B)
        self.t_start = np.zeros(B)
        self.steps = np.zeros(B, dtype=np.int64)
        self.path = np.zeros(B)
        self.ret = np.zeros(B)
        self.last_conc = np.zeros(B, dtype=np.float32)
        self.last_wind = np.zeros((B, 2), dtype=np.float32)
        #: per-env factor on the field's concentration (a release-rate scale); 1 unless
        #: ``gain_range = (lo, hi)`` draws one log-uniformly per episode (training only).
        self.conc_gain = np.ones(B, dtype=np.float32)
        self.gain_range: tuple[float, float] | None = None
        self._ar = np.arange(B)
        n = obs_config.window
        self._window_view = sliding_window_view(self.planes, (n, n), axis=(2, 3))
        #: offset of the fine window's low corner from the robot's padded cell.
        self._off = r - obs_config.radius
        #: coarse planes (B, 5, Sp + 2R, Sp + 2R): pixel values, re-pooled where a measurement
        #: lands (:func:`pool_pixels`); None without a coarse window.
        self.cplanes = ec.coarse_planes(self.stack.coarse_tpl, B, obs_config)
        self._coarse_view = (
            None if self.cplanes is None else sliding_window_view(self.cplanes, (n, n), axis=(2, 3))
        )
        self._rot = DIHEDRAL.astype(np.float32)
        #: the robot's sensors (robot sensing; their noise generator is spawned from ``rng``).
        self.sensors: GridSensors | None = None
        if config.sensing == "robot":
            kinds = [gas_sensor_kind(m.gas, config.gas_sensor) for m in self.stack.maps]
            move_s = (float(self.move_dt[0]), float(self.move_dt[1]))
            self.sensors = GridSensors(kinds, B, move_s, config.reading_s, _child(rng))

    @property
    def rng(self) -> np.random.Generator:
        """The generator of new episodes; setting it also re-seeds the sensor noise (a child
        generator of it)."""
        return self._rng

    @rng.setter
    def rng(self, value: np.random.Generator) -> None:
        self._rng = value
        sensors = getattr(self, "sensors", None)
        if sensors is not None:
            sensors.rng = _child(value)

    # ----------------------------------------------------------------------------- state I/O
    STATE_KEYS = (
        "planes",
        "count",
        "map_id",
        "tf",
        "pos",
        "start",
        "src",
        "t",
        "t_start",
        "steps",
        "path",
        "ret",
        "last_conc",
        "last_wind",
    )

    def get_state(self) -> dict[str, np.ndarray]:
        """All per-env arrays (copies), for checkpoints (robot sensing: with the sensor
        states as ``sensor_level`` and their noise generator's state as ``sensor_rng``, JSON
        bytes)."""
        out = {k: getattr(self, k).copy() for k in self.STATE_KEYS}
        if self.sensors is not None:
            out["sensor_level"] = self.sensors.level.copy()
            out["sensor_rng"] = _json_bytes(self.sensors.rng.bit_generator.state)
        return {**out, **ec.extra_state(self)}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        for k in self.STATE_KEYS:
            getattr(self, k)[...] = np.asarray(state[k])
        ec.set_extra_state(self, state)
        if self.sensors is not None and "sensor_level" in state:
            self.sensors.level[...] = np.asarray(state["sensor_level"])
            raw = np.asarray(state["sensor_rng"], dtype=np.uint8).tobytes()
            self.sensors.rng.bit_generator.state = json.loads(raw.decode())

    # ----------------------------------------------------------------------------- geometry
    def _to_transformed(self, cells: np.ndarray, tf: np.ndarray) -> np.ndarray:
        s = self.stack.S
        u = np.stack([cells[:, 1], cells[:, 0]], axis=1) * 2 - (s - 1)
        fwd = np.einsum("nij,nj->ni", DIHEDRAL[tf], u)
        fwd = (fwd + (s - 1)) // 2
        return np.stack([fwd[:, 1], fwd[:, 0]], axis=1)

    def _measure(self, idx: np.ndarray, move: np.ndarray | None = None) -> None:
        """Sample the fields at the current cells of envs ``idx`` and write the planes (robot
        sensing: through the sensors, after a move ``move (n,)`` 0 orthogonal / 1 diagonal, or
        None at an episode start)."""
        st = self.stack
        m, tf = self.map_id[idx], self.tf[idx]
        iy, ix = self.pos[idx, 0], self.pos[idx, 1]
        cell = iy * st.S + ix
        f = st.frame(m, self.t_start[idx] + self.t[idx])
        src = (m * st.conc.shape[1] + f) * (st.S * st.S) + st.orig_flat[
            tf, cell
        ]  # flat (M, T, S, S) index
        c = st.conc.reshape(-1)[src]
        if self.gain_range is not None:
            c = c * self.conc_gain[idx]
        w = st.wind.reshape(-1, 2)[src]  # (n, 2) original frame
        w = np.einsum("nij,nj->ni", self._rot[tf], w)
        if self.sensors is not None:
            c, w = self.sensors.sense(idx, m, c, w, move)
        cnt = self.count.reshape(-1)
        ci = idx * (st.S * st.S) + cell
        cnt[ci] += 1
        oc = self.obs_cfg
        p = self.planes.shape[-1]
        pl = self.planes.reshape(-1)
        at = (idx * N_CHANNELS * p + iy + self.r) * p + ix + self.r  # flat index of channel 0
        pl[at + CH_VISITS * p * p] = oc.visits_value(cnt[ci])
        pl[at + CH_CONC * p * p] = oc.conc_value(c)
        wv = oc.wind_value(w)
        pl[at + CH_WIND_X * p * p] = wv[:, 0]
        pl[at + CH_WIND_Y * p * p] = wv[:, 1]
        self.last_conc[idx] = c
        self.last_wind[idx] = w
        if self.cplanes is not None:
            ec.pool_pixels(self, idx)

    # ----------------------------------------------------------------------------- reset / step
    def reset_envs(
        self,
        idx: ArrayLike,
        map_id: ArrayLike,
        tf: ArrayLike,
        start_orig: ArrayLike,
        t_start: ArrayLike,
    ) -> None:
        """Start new episodes in envs ``idx`` on maps ``map_id`` seen through transforms ``tf``,
        from original-map cells ``start_orig (n, 2)`` at field times ``t_start`` (s)."""
        idx = np.asarray(idx, dtype=np.int64)
        if idx.size == 0:
            return
        map_id = np.asarray(map_id, dtype=np.int64)
        tf = np.asarray(tf, dtype=np.int64)
        self.map_id[idx], self.tf[idx] = map_id, tf
        start = self._to_transformed(np.asarray(start_orig, dtype=np.int64).reshape(-1, 2), tf)
        self.pos[idx] = start
        self.start[idx] = start
        self.src[idx] = self._to_transformed(self.stack.source[map_id], tf)
        self.t[idx] = 0.0
        self.t_start[idx] = t_start
        self.steps[idx] = 0
        self.path[idx] = 0.0
        self.ret[idx] = 0.0
        self.count[idx] = 0
        self.planes[idx] = 0.0
        self.planes[idx, CH_OBSTACLE] = self.stack.obstacle_tpl[map_id, tf]
        if self.cplanes is not None:
            ec.reset_pixels(self, idx, map_id, tf)
        ec.draw_gains(self, idx)
        self._measure(idx)

    def sample_episodes(
        self, n: int, map_weights: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Random ``(map_id, tf, start_orig, t_start)`` for ``n`` new episodes."""
        st, rng = self.stack, self.rng
        M = len(st.maps)
        m = rng.choice(M, size=n, p=map_weights) if M > 1 else np.zeros(n, dtype=np.int64)
        tf = rng.integers(0, 8, size=n) if self.transforms else np.zeros(n, dtype=np.int64)
        k = np.floor(rng.random(n) * st.n_starts[m]).astype(np.int64)
        start = st.starts[m, k]
        first = st.t0[m] + st.loop_first[m] * st.dt[m]
        span = st.loop_count[m] * st.dt[m]
        t_start = first + rng.random(n) * span
        return m, tf, start, t_start

    def reset(self, idx: ArrayLike | None = None) -> np.ndarray:
        """Random new episodes in envs ``idx`` (all by default); returns the observations
        ``(B, 5, N, N)``."""
        sel = self._ar if idx is None else np.asarray(idx, dtype=np.int64)
        self.reset_envs(sel, *self.sample_episodes(len(sel)))
        return self.observe()

    def observe(self, idx: ArrayLike | None = None) -> np.ndarray:
        """Observation windows ``(B, C, N, N)`` of ``obs_config.dtype`` (``C =
        obs_config.n_channels``, 5 by default; ``(len(idx), ...)`` for a subset)."""
        sel = self._ar if idx is None else np.asarray(idx, dtype=np.int64)
        iy, ix = self.pos[sel, 0], self.pos[sel, 1]
        out: np.ndarray = self._window_view[sel, :, iy + self._off, ix + self._off]
        if self.obs_cfg.plain:
            return out
        coarse = None
        if self._coarse_view is not None:
            k = self.obs_cfg.coarse
            coarse = self._coarse_view[sel, :, iy // k, ix // k]
        return self.obs_cfg.assemble(out, coarse)

    def valid_actions(self) -> np.ndarray:
        """``(B, 8)`` bool: the headings that do not collide."""
        s = self.stack.S
        new = self.pos[:, None, :] + HEADING_OFFSETS_RC[None, :, :]
        inside = ((new >= 0) & (new < s)).all(axis=2)
        ny, nx = np.clip(new[..., 0], 0, s - 1), np.clip(new[..., 1], 0, s - 1)
        blocked = self.stack.occ_tf[self.map_id[:, None], self.tf[:, None], ny, nx]
        ok: np.ndarray = inside & ~blocked
        return ok

    def step(
        self, actions: ArrayLike, observe: bool = True
    ) -> tuple[np.ndarray | None, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Move every env along ``actions (B,)`` (heading indices).

        Returns ``(obs (B,5,N,N) | None, reward (B,), terminated (B,), truncated (B,), info)``;
        ``info`` has ``success``, ``collision`` (B,) bool and, for the envs that finished,
        ``done_idx``, ``episode_return``, ``episode_steps``, ``episode_path`` (cells),
        ``episode_map``, ``episode_start`` (transformed cell), ``episode_tf``."""
        cfg, st = self.cfg, self.stack
        a = np.asarray(actions, dtype=np.int64)
        if a.shape != (self.B,) or (a < 0).any() or (a >= N_ACTIONS).any():
            raise QuadgslError(f"actions must be {self.B} heading indices in 0..7")
        new = self.pos + HEADING_OFFSETS_RC[a]
        s = st.S
        inside = ((new >= 0) & (new < s)).all(axis=1)
        ny, nx = np.clip(new[:, 0], 0, s - 1), np.clip(new[:, 1], 0, s - 1)
        collision = ~inside | st.occ_tf[self.map_id, self.tf, ny, nx]
        moved = np.flatnonzero(~collision)
        self.pos[moved] = new[moved]
        self.t[moved] += self.move_dt[a[moved]]
        self.path[moved] += self.move_len[a[moved]]
        self._measure(moved, a[moved] & 1 if self.sensors is not None else None)
        visits = self.count[self._ar, self.pos[:, 0], self.pos[:, 1]].astype(np.float64)
        success = ~collision & (np.abs(self.pos - self.src).max(axis=1) <= 1)
        reward = cfg.step + cfg.revisit * np.minimum(visits - 1, cfg.revisit_cap)
        reward = np.where(success, reward + cfg.success, reward)
        reward = np.where(collision, cfg.collision, reward)
        self.steps += 1
        self.ret += reward
        terminated = success | collision
        truncated = ~terminated & (self.steps >= cfg.max_steps)
        info = {"success": success, "collision": collision}
        done = np.flatnonzero(terminated | truncated)
        if done.size:
            info.update(
                done_idx=done,
                episode_return=self.ret[done].copy(),
                episode_steps=self.steps[done].copy(),
                episode_path=self.path[done].copy(),
                episode_map=self.map_id[done].copy(),
                episode_start=self.start[done].copy(),
                episode_tf=self.tf[done].copy(),
            )
            if self.autoreset:
                self.reset_envs(done, *self.sample_episodes(done.size))
        obs = self.observe() if observe else None
        return obs, reward, terminated, truncated, info


class BatchPolicy(Protocol):
    """What drives a :class:`GridEnv`: ``reset(env, idx)`` at the start of the episodes of envs
    ``idx``, then ``act(env, obs (B, 5, N, N)) -> headings (B,)`` each step."""

    name: str

    def reset(self, env: GridEnv, idx: np.ndarray) -> None: ...

    def act(self, env: GridEnv, obs: np.ndarray) -> np.ndarray: ...
