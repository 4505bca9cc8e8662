"""Policies by spec (grammar in :mod:`quadgsl.search.policy_specs`: ``dqn[:CKPT]``,
``dqn-blind[:CKPT]``, the baselines, ``coverage``, ``onnx:PATH``, ``sb3:PATH``,
``python:MODULE:CALLABLE``).

Two faces:

- batched (evaluation, training): ``make_batch_policy(spec)`` → an object with
  ``reset(env, idx)`` and ``act(env, obs) -> actions (B,)`` driving a ``GridEnv``; a scoring model
  (DQN, ONNX, SB3) acts on the whole batch at once, a hand-written policy is run once per
  environment (one fresh object per episode);
- deployment (one robot, world coordinates): ``make_policy(spec)`` → a :class:`RobotPolicy` with
  ``reset(occupancy (ny, nx) bool, cell=0.5, rng=None)`` and
  ``act(position (x, y) m, t s, concentration ppm, wind (wx, wy) m/s) -> heading`` (0 = east,
  counter-clockwise in 45° steps). Call ``act`` once per decision, with the measurement taken on
  arriving at the current cell; extra measurements between decisions go to
  ``observe(position, t, concentration, wind)``. A window policy sees the window
  :class:`~quadgsl.search.deploy.ObservationBuilder` builds from these records.

By default every policy only picks headings that stay on free cells of the known map
(``safe=True``): the mask of a window policy holds the free headings, and the scoring models take
the best score among them.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from quadgsl import QuadgslError
from quadgsl.search.baselines import BaselineParams, GridBaseline, make_baseline
from quadgsl.search.coverage import Coverage
from quadgsl.search.deploy import ObservationBuilder, Position
from quadgsl.search.env import EnvConfig, GridEnv
from quadgsl.search.obs import CH_CONC, CH_WIND_X, CH_WIND_Y, N_CHANNELS, ObsConfig
from quadgsl.search.policy_models import DQNScorer, OnnxPolicy, SB3Policy, ScoringPolicy
from quadgsl.search.policy_specs import (
    GRID_POLICIES,
    POLICY_GRAMMAR,
    POLICY_NAMES,
    FunctionPolicy,
    Policy,
    PolicyFunction,
    check_heading,
    masked_argmax,
    parse_spec,
    policy_info,
    policy_obs_config,
    python_policy_factory,
)
from quadgsl.search.sensing import env_sensor_kind, sensed_params

__all__ = [
    "DEFAULT_CHECKPOINT",
    "POLICY_GRAMMAR",
    "POLICY_NAMES",
    "SHIPPED_CHECKPOINTS",
    "BaselineBatchPolicy",
    "DQNBatchPolicy",
    "FunctionPolicy",
    "Policy",
    "PolicyFunction",
    "RobotPolicy",
    "ScoredBatchPolicy",
    "WindowBatchPolicy",
    "make_batch_policy",
    "make_grid_policy",
    "make_policy",
    "parse_spec",
    "resolve_checkpoint",
    "resolve_window_policy",
]

_PARAMS = BaselineParams()

#: the shipped checkpoint every command uses for ``--policy dqn``.
DEFAULT_CHECKPOINT = Path(__file__).resolve().parent / "checkpoints" / "dqn_default.pt"
#: other shipped checkpoints, by the name ``dqn:NAME`` / ``dqn-blind:NAME`` accepts (a file or
#: folder of that name in the working directory wins): the generalist of the scenario families
#: (robot sensing, docs/search.md "Training a generalist") and its blind reference.
SHIPPED_CHECKPOINTS = {
    "generalist": DEFAULT_CHECKPOINT.with_name("dqn_generalist.pt"),
    "generalist-blind": DEFAULT_CHECKPOINT.with_name("dqn_generalist_blind.pt"),
    # the previous pair: the same pool and recipe over 1M steps (its last weights)
    "generalist-1m": DEFAULT_CHECKPOINT.with_name("dqn_generalist_1m.pt"),
    "generalist-blind-1m": DEFAULT_CHECKPOINT.with_name("dqn_generalist_blind_1m.pt"),
    # the pair before: trained on 15 m maps only (no `large` family), chosen within 150
    "generalist-15m": DEFAULT_CHECKPOINT.with_name("dqn_generalist_15m.pt"),
    "generalist-blind-15m": DEFAULT_CHECKPOINT.with_name("dqn_generalist_blind_15m.pt"),
    # the same runs' snapshots chosen on success within 450 decisions (the first shipped pair)
    "generalist-450": DEFAULT_CHECKPOINT.with_name("dqn_generalist_450.pt"),
    "generalist-blind-450": DEFAULT_CHECKPOINT.with_name("dqn_generalist_blind_450.pt"),
}

#: a fresh window policy per call (one per episode of the batched evaluation).
PolicyFactory = Callable[[], Policy]


def resolve_checkpoint(path: str | None) -> Path:
    """The checkpoint file of a ``dqn:PATH`` argument (a run folder means its ``policy.pt``; a
    name of :data:`SHIPPED_CHECKPOINTS` that is no local path means that shipped file; none means
    the shipped default); a missing file raises QuadgslError."""
    p = Path(path) if path else DEFAULT_CHECKPOINT
    if path in SHIPPED_CHECKPOINTS and not p.exists():
        p = SHIPPED_CHECKPOINTS[path]
    if p.is_dir():
        p = p / "policy.pt"
    if not p.exists():
        raise QuadgslError(
            f"DQN checkpoint {p} does not exist"
            + ("" if path else " (the shipped checkpoint is missing: train one with quadgsl train)")
        )
    return p


#: the observation channels ``dqn-blind`` zeroes: what the robot smells and feels of the wind.
BLIND_CHANNELS = (CH_CONC, CH_WIND_X, CH_WIND_Y)


def blind(obs: np.ndarray) -> np.ndarray:
    """A copy of observation windows ``(..., 5·w, N, N)`` (``w`` windows of five channels) with
    the :data:`BLIND_CHANNELS` of every window zeroed."""
    out = np.array(obs, copy=True)
    chans = [c for c in range(out.shape[-3]) if c % N_CHANNELS in BLIND_CHANNELS]
    out[..., chans, :, :] = 0
    return out


#: the DQN spec kinds.
DQN_KINDS = ("dqn", "dqn-blind", "dqn-zeroed")


def zeroed_inputs(spec: str, obs_cfg: ObsConfig) -> bool:
    """Whether the DQN spec ``spec`` runs its checkpoint on zeroed concentration and wind:
    ``dqn-zeroed``, and ``dqn-blind`` given a sighted checkpoint (a checkpoint trained blind is
    run as it is). ``dqn-zeroed`` of a blind checkpoint is a QuadgslError."""
    kind = parse_spec(spec)[0]
    if kind == "dqn-zeroed" and obs_cfg.blind:
        raise QuadgslError(
            f"policy {spec!r}: the checkpoint was trained blind; use dqn-blind or dqn"
        )
    return kind == "dqn-zeroed" or (kind == "dqn-blind" and not obs_cfg.blind)


class BlindScorer(ScoringPolicy):
    """A scoring model fed windows whose concentration and wind channels are zeroed."""

    def __init__(self, inner: ScoringPolicy, name: str) -> None:
        self.inner, self.name = inner, name
        self.obs_cfg, self.env_cfg = inner.obs_cfg, inner.env_cfg

    def scores(self, obs: np.ndarray) -> np.ndarray:
        return self.inner.scores(blind(obs))


def _load_dqn(spec: str, arg: str | None) -> DQNScorer:
    # torch is loaded only when a DQN policy is asked for
    from quadgsl.search.checkpoint import load_policy_checkpoint

    kind = parse_spec(spec)[0]
    path = resolve_checkpoint(arg)
    net, obs_cfg, env_cfg, _meta = load_policy_checkpoint(path)
    scorer = DQNScorer(net, obs_cfg, env_cfg, name=spec if arg else kind)
    scorer.checkpoint = str(path)
    return scorer


def resolve_window_policy(spec: str) -> ScoringPolicy | PolicyFactory:
    """The model of a ``dqn``, ``onnx`` or ``sb3`` spec, or the factory of a ``python`` spec;
    resolution problems raise one QuadgslError naming what was expected."""
    name, arg = parse_spec(spec)
    if name == "dqn":
        return _load_dqn(spec, arg)
    if name in ("dqn-blind", "dqn-zeroed"):
        scorer = _load_dqn(spec, arg)
        if not zeroed_inputs(spec, scorer.obs_cfg):
            return scorer
        return BlindScorer(scorer, scorer.name)
    if arg is None:
        raise QuadgslError(f"policy {spec!r} is not a window policy; expected {POLICY_GRAMMAR}")
    if name == "onnx":
        return OnnxPolicy(arg, name=spec)
    if name == "sb3":
        return SB3Policy(arg, name=spec)
    if name == "python":
        return python_policy_factory(arg, spec)
    raise QuadgslError(f"policy {spec!r} is not a window policy; expected {POLICY_GRAMMAR}")


def make_grid_policy(name: str, params: BaselineParams = _PARAMS) -> GridBaseline:
    """A policy fed the cell readings by name: a classical baseline or ``coverage``."""
    if name == Coverage.name:
        return Coverage(params)
    return make_baseline(name, params)


# ----------------------------------------------------------------------------------- batched
class DQNBatchPolicy:
    """Greedy Q-network actions for a batch (masked to free headings when ``safe``)."""

    def __init__(
        self, net: Any, safe: bool = True, name: str = "dqn", blind_inputs: bool = False
    ) -> None:
        self.net, self.safe, self.name = net, safe, name
        #: zero the concentration and wind channels before the network (``dqn-blind``).
        self.blind_inputs = blind_inputs
        #: the configs and file of a loaded checkpoint (set by :func:`make_batch_policy`).
        self.obs_cfg: ObsConfig | None = None
        self.env_cfg: EnvConfig | None = None
        self.checkpoint: str | None = None

    def reset(self, env: GridEnv, idx: np.ndarray) -> None:
        pass

    def act(self, env: GridEnv, obs: np.ndarray) -> np.ndarray:
        import torch  # only a DQN policy needs torch

        if self.blind_inputs:
            obs = blind(obs)
        with torch.no_grad():
            q = self.net(torch.from_numpy(np.ascontiguousarray(obs, dtype=np.float32))).numpy()
        if self.safe:
            ok = env.valid_actions()
            q = np.where(ok | ~ok.any(axis=1, keepdims=True), q, -np.inf)
        actions: np.ndarray = q.argmax(axis=1)
        return actions


class ScoredBatchPolicy:
    """A scoring model (ONNX, SB3) on the whole batch, masked to free headings when ``safe``."""

    def __init__(self, model: ScoringPolicy, safe: bool = True) -> None:
        self.model, self.safe, self.name = model, safe, model.name
        self.obs_cfg: ObsConfig = model.obs_cfg
        self.env_cfg: EnvConfig | None = model.env_cfg

    def reset(self, env: GridEnv, idx: np.ndarray) -> None:
        pass

    def act(self, env: GridEnv, obs: np.ndarray) -> np.ndarray:
        q = self.model.scores(np.ascontiguousarray(obs, dtype=np.float32))
        mask = env.valid_actions() if self.safe else np.ones((env.B, 8), dtype=bool)
        actions: np.ndarray = masked_argmax(q, mask)
        return actions


class BaselineBatchPolicy:
    """One baseline object per environment, fed the env's measurements (Python loop over envs)."""

    def __init__(self, name: str, params: BaselineParams = _PARAMS, seed: int = 0) -> None:
        self.name = name
        self.params = params
        self.rng = np.random.default_rng(seed)
        self.agents: dict[int, GridBaseline] = {}

    def params_for(self, env: GridEnv, b: int) -> BaselineParams:
        """The constants of env ``b``'s agent: ``params``; with robot sensing, the detection
        threshold and detection window of that env's sensor and infotaxis's plume model of its
        map (:func:`sensing.sensed_params`)."""
        kind = env_sensor_kind(env, b)
        if kind is None:
            return self.params
        move_s = (float(env.move_dt[0]), float(env.move_dt[1]))
        maps = env.stack.maps[int(env.map_id[b])]
        return sensed_params(self.params, kind, move_s, env.cfg.reading_s, maps)

    def reset(self, env: GridEnv, idx: np.ndarray) -> None:
        for b in np.asarray(idx).tolist():
            agent = make_grid_policy(self.name, self.params_for(env, b))
            occ = env.stack.occ_tf[env.map_id[b], env.tf[b]]
            agent.reset(occ, np.random.default_rng(self.rng.integers(2**63)), env.stack.cell)
            self.agents[b] = agent

    def act(self, env: GridEnv, obs: np.ndarray) -> np.ndarray:
        out = np.zeros(env.B, dtype=np.int64)
        for b, agent in self.agents.items():
            cell = (int(env.pos[b, 0]), int(env.pos[b, 1]))
            out[b] = agent.act(cell, float(env.last_conc[b]), env.last_wind[b].astype(float))
        return out


class WindowBatchPolicy:
    """A single-robot :class:`Policy` run once per environment: a fresh object per episode from
    ``factory``, given that environment's window and mask (Python loop over envs)."""

    def __init__(
        self,
        factory: PolicyFactory,
        name: str,
        obs_cfg: ObsConfig | None = None,
        safe: bool = True,
        seed: int = 0,
    ) -> None:
        self.factory, self.name, self.safe = factory, name, safe
        self.obs_cfg: ObsConfig = obs_cfg or ObsConfig()
        self.env_cfg: EnvConfig | None = None
        self.rng = np.random.default_rng(seed)
        self.agents: dict[int, Policy] = {}

    def reset(self, env: GridEnv, idx: np.ndarray) -> None:
        for b in np.asarray(idx).tolist():
            agent = self.factory()
            occ = env.stack.occ_tf[env.map_id[b], env.tf[b]]
            rng = np.random.default_rng(self.rng.integers(2**63))
            agent.reset(policy_info(occ, env.stack.cell, rng, self.obs_cfg))
            self.agents[b] = agent

    def act(self, env: GridEnv, obs: np.ndarray) -> np.ndarray:
        out = np.zeros(env.B, dtype=np.int64)
        mask = env.valid_actions() if self.safe else np.ones((env.B, 8), dtype=bool)
        for b, agent in self.agents.items():
            m = mask[b] if mask[b].any() else np.ones(8, dtype=bool)
            window = np.asarray(obs[b], dtype=np.float32)
            out[b] = check_heading(agent.act(window, m), self.name)
        return out


#: what :func:`make_batch_policy` returns.
BatchPolicyType = DQNBatchPolicy | ScoredBatchPolicy | BaselineBatchPolicy | WindowBatchPolicy


def make_batch_policy(
    spec: str, seed: int = 0, safe: bool = True, params: BaselineParams = _PARAMS
) -> BatchPolicyType:
    """A batched policy of any spec (with the model's configs as ``.obs_cfg``/``.env_cfg``)."""
    name, arg = parse_spec(spec)
    if name in DQN_KINDS:
        scorer = _load_dqn(spec, arg)
        pol = DQNBatchPolicy(
            scorer.net,
            safe=safe,
            name=scorer.name,
            blind_inputs=zeroed_inputs(spec, scorer.obs_cfg),
        )
        pol.obs_cfg, pol.env_cfg = scorer.obs_cfg, scorer.env_cfg
        pol.checkpoint = scorer.checkpoint
        return pol
    if name in GRID_POLICIES:
        return BaselineBatchPolicy(name, params, seed)
    model = resolve_window_policy(spec)
    if isinstance(model, ScoringPolicy):
        return ScoredBatchPolicy(model, safe=safe)
    cfg = policy_obs_config(model())
    return WindowBatchPolicy(model, spec, cfg, safe=safe, seed=seed)


# -------------------------------------------------------------------------------- deployment
class RobotPolicy:
    """One robot's policy in world coordinates (see the module docstring): a baseline fed the
    cell readings, or a window :class:`Policy` fed the builder's window and the free headings."""

    def __init__(
        self,
        name: str,
        baseline: GridBaseline | None = None,
        policy: Policy | None = None,
        obs_cfg: ObsConfig | None = None,
        safe: bool = True,
    ) -> None:
        if (baseline is None) == (policy is None):
            raise QuadgslError(f"policy {name}: give exactly one of a baseline and a policy")
        self.name = name
        self._baseline = baseline
        self.policy = policy
        self.obs_cfg = obs_cfg
        self.safe = safe
        self.builder: ObservationBuilder | None = None

    def reset(
        self, occupancy: np.ndarray, cell: float = 0.5, rng: np.random.Generator | None = None
    ) -> None:
        self.occupancy = np.asarray(occupancy, dtype=bool)
        self.cell = float(cell)
        rng = rng if rng is not None else np.random.default_rng(0)
        if self._baseline is not None:
            self._baseline.reset(self.occupancy, rng, self.cell)
        elif self.policy is not None:
            cfg = self.obs_cfg or ObsConfig()
            self.builder = ObservationBuilder(self.occupancy, self.cell, cfg)
            self.policy.reset(policy_info(self.occupancy, self.cell, rng, cfg))

    def set_moves(self, moves: np.ndarray | None) -> None:
        """After :meth:`reset`: the allowed moves ``(ny, nx, 8)`` bool of a clearance navigation
        grid, so that the safe mask and the baselines' free headings respect them."""
        if self._baseline is not None:
            self._baseline.moves = moves
        if self.builder is not None:
            self.builder.moves = moves

    @property
    def baseline_params(self) -> BaselineParams | None:
        """A baseline's constants (None for a window policy); settable, e.g. to the detection
        threshold of the sensor it reads (:func:`quadgsl.search.sensing.sensed_params`)."""
        return None if self._baseline is None else self._baseline.p

    @baseline_params.setter
    def baseline_params(self, params: BaselineParams) -> None:
        if self._baseline is not None:
            self._baseline.p = params

    def _cell(self, position: Position) -> tuple[int, int]:
        ny, nx = self.occupancy.shape
        ix = int(np.clip(np.floor(position[0] / self.cell), 0, nx - 1))
        iy = int(np.clip(np.floor(position[1] / self.cell), 0, ny - 1))
        return iy, ix

    def observe(self, position: Position, t: float, concentration: float, wind: ArrayLike) -> None:
        """A measurement between decisions (updates a window policy's memory)."""
        if self.builder is not None:
            self.builder.add(position, t, concentration, wind, visit=False)

    def act(self, position: Position, t: float, concentration: float, wind: ArrayLike) -> int:
        """The next heading from the measurement taken on arriving at ``position``."""
        if self._baseline is not None:
            return int(
                self._baseline.act(
                    self._cell(position), float(concentration), np.asarray(wind, float)[:2]
                )
            )
        if self.builder is None or self.policy is None:
            raise QuadgslError(f"policy {self.name}: call reset() before act()")
        self.builder.add(position, t, concentration, wind, visit=True)
        obs = self.builder.build(position)
        mask = self.builder.free_headings(position) if self.safe else np.ones(8, dtype=bool)
        if not mask.any():
            mask = np.ones(8, dtype=bool)
        return check_heading(self.policy.act(obs, mask), self.name)


def make_policy(spec: str, safe: bool = True, params: BaselineParams = _PARAMS) -> RobotPolicy:
    """A deployment policy of any spec (grammar in :mod:`quadgsl.search.policy_specs`)."""
    name, _arg = parse_spec(spec)
    if name in GRID_POLICIES:
        return RobotPolicy(name, baseline=make_grid_policy(name, params), safe=safe)
    model = resolve_window_policy(spec)
    policy: Policy = model if isinstance(model, ScoringPolicy) else model()
    return RobotPolicy(spec, policy=policy, obs_cfg=policy_obs_config(policy), safe=safe)
