"""Dueling DQN training on the batched grid environment, readable top to bottom (CleanRL style).

One iteration: ε-greedy actions for all ``num_envs`` environments from the online network (among
the free headings of the known map when ``mask_invalid``, as at evaluation), one
batched environment step, the transitions into the replay buffer (``replay.ReplayBuffer``), and
(every ``train_every`` iterations once ``learning_starts`` steps are collected) one Adam update on
a sampled batch with the Huber TD loss against the target network (double-Q targets when
``double_q``). The target network is copied every ``target_every`` updates. Episodes that hit the
step limit are treated as terminal (no bootstrap; the observation carries no clock).

Checkpoints (``runs/NAME/checkpoint.pt``, format in ``checkpoint``) hold the networks, optimizer,
replay buffer, environment state and RNG states, so ``--resume`` continues the run where it
stopped; ``policy.pt`` holds only the network and its configs (what ``--policy dqn:FILE`` loads).
"""

from __future__ import annotations

import copy
import csv
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from tqdm import tqdm

from quadgsl import QuadgslError
from quadgsl.io import atomic_write
from quadgsl.search.checkpoint import (
    CHECKPOINT_FORMAT,
    load_policy_checkpoint,
    load_training_checkpoint,
    np_to_torch,
    policy_payload,
    save_torch,
)
from quadgsl.search.dqn_config import DQNConfig
from quadgsl.search.env import EnvConfig, GridEnv
from quadgsl.search.evaluate import evaluate_policy
from quadgsl.search.maps import GridMaps
from quadgsl.search.network import DuelingQNet, NetConfig
from quadgsl.search.obs import ObsConfig
from quadgsl.search.plots import plot_training_curve
from quadgsl.search.policies import DQNBatchPolicy
from quadgsl.search.replay import Batch, ReplayBuffer
from quadgsl.search.run_folder import (
    check_resume_config,
    check_run_folder,
    check_same_settings,
    check_settings,
    pause_hook,
    run_config,
    write_run_config,
)
from quadgsl.search.shaping import Shaping
from quadgsl.search.train_log import TrainLog

__all__ = [
    "CHECKPOINT_FORMAT",
    "EVAL_FIELDS",
    "LOG_FIELDS",
    "DQNConfig",
    "ReplayBuffer",
    "TrainResult",
    "epsilon",
    "load_policy_checkpoint",
    "policy_payload",
    "save_torch",
    "td_loss",
    "train",
]


def epsilon(cfg: DQNConfig, step: int) -> float:
    """Linear ε schedule."""
    span = max(1.0, cfg.eps_fraction * cfg.total_steps)
    return cfg.eps_end + (cfg.eps_start - cfg.eps_end) * max(0.0, 1.0 - step / span)


def td_loss(
    q: DuelingQNet, target: DuelingQNet, batch: Batch, gamma: float, double_q: bool
) -> torch.Tensor:
    """Huber TD loss of ``batch = (obs, action, reward, done, next_obs, next_valid)``; the target
    is ``r + γ (1 − done) Q_target(s', a*)`` with ``a*`` the online argmax (double-Q) or the
    target's, both over the free headings ``next_valid`` of s' (all headings when none is free)."""
    o, a, r, d, o2, v2 = batch
    v2 = v2 | ~v2.any(dim=1, keepdim=True)
    neg = torch.tensor(-1e9)
    with torch.no_grad():
        if double_q:
            a2 = torch.where(v2, q(o2), neg).argmax(dim=1, keepdim=True)
            q2 = target(o2).gather(1, a2).squeeze(1)
        else:
            q2 = torch.where(v2, target(o2), neg).max(dim=1).values
        y = r + gamma * (1.0 - d) * q2
    qa = q(o).gather(1, a[:, None]).squeeze(1)
    return F.smooth_l1_loss(qa, y)


# ------------------------------------------------------------------------------------ training
@dataclass
class TrainResult:
    """What ``train`` returns: final figures and output paths."""

    steps: int
    seconds: float
    final_eval: dict[str, Any] = field(default_factory=dict)
    policy_path: str = ""
    curve_path: str = ""


LOG_FIELDS = [
    "step",
    "episodes",
    "ep_return",
    "ep_steps",
    "ep_success",
    "loss",
    "epsilon",
    "seconds",
]
EVAL_FIELDS = ["step", "success_rate", "mean_steps", "overhead_rate_median", "seconds"]


@dataclass(frozen=True)
class _Job:
    """What a run is asked to do (fixed for the whole run)."""

    out: Path
    cfg: DQNConfig
    env_cfg: EnvConfig
    obs_cfg: ObsConfig
    train_names: list[str]
    eval_maps: list[GridMaps]


@dataclass
class _Run:
    """The mutable state of a training run: everything a training checkpoint stores."""

    q: DuelingQNet
    target: DuelingQNet
    opt: torch.optim.Optimizer
    buf: ReplayBuffer
    env: GridEnv
    rng: np.random.Generator
    obs: np.ndarray
    it: int = 0
    updates: int = 0
    episodes: int = 0
    #: seconds spent by the earlier sessions of a resumed run.
    t_used: float = 0.0
    #: wall-clock start of this session.
    t0: float = 0.0
    recent: list[tuple[float, int, bool]] = field(default_factory=list)
    losses: list[float] = field(default_factory=list)
    log_rows: list[dict[str, Any]] = field(default_factory=list)
    eval_rows: list[dict[str, Any]] = field(default_factory=list)
    #: the training-only reward shaping (``DQNConfig.shaping > 0``).
    shaping: Shaping | None = None

    def seconds(self) -> float:
        return self.t_used + time.time() - self.t0


def _setup(
    train_maps: list[GridMaps],
    cfg: DQNConfig,
    env_cfg: EnvConfig,
    obs_cfg: ObsConfig,
    net_cfg: NetConfig,
) -> _Run:
    """Seeded networks, optimizer, replay buffer and environments (in this order: the seeds
    fix the initial weights and the first episodes)."""
    torch.set_num_threads(max(1, min(2, cfg.threads)))
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    env = GridEnv(train_maps, cfg.num_envs, np.random.default_rng(cfg.seed + 1), env_cfg, obs_cfg)
    if cfg.randomizes_gain:
        env.gain_range = cfg.conc_gain
    if cfg.randomizes_noise:
        if env.sensors is None:
            raise QuadgslError("--noise-gain needs robot sensing (--sensing robot)")
        env.sensors.noise_range = cfg.noise_gain
    q = DuelingQNet(net_cfg)
    target = copy.deepcopy(q)
    opt = torch.optim.Adam(q.parameters(), lr=cfg.learning_rate)
    buf = ReplayBuffer(
        max(2, cfg.buffer_size // cfg.num_envs), cfg.num_envs, obs_cfg.window, obs_cfg.n_channels
    )
    run = _Run(q, target, opt, buf, env, rng, env.reset())
    if cfg.shaping > 0:
        run.shaping = Shaping(env.stack.occ, env.stack.source, cfg.shaping, cfg.gamma)
    return run


def _restore(run: _Run, ck_path: Path, cfg: DQNConfig) -> None:
    """Load the training checkpoint ``ck_path`` into ``run``."""
    ck = load_training_checkpoint(ck_path)
    try:
        saved = DQNConfig.from_dict(json.loads(ck["train_config"]))
    except (TypeError, ValueError) as exc:
        raise QuadgslError(f"--resume: {ck_path} has a damaged train_config: {exc}") from None
    check_same_settings(ck_path, {"train": saved.to_dict()}, {"train": cfg.to_dict()})
    try:
        _load_state(run, ck)
    except (KeyError, TypeError, ValueError, RuntimeError, IndexError) as exc:
        raise QuadgslError(f"--resume: {ck_path} is damaged: {type(exc).__name__}: {exc}") from None


def _load_state(run: _Run, ck: dict[str, Any]) -> None:
    """The networks, optimizer, replay buffer, environments, RNGs and counters of ``ck``."""
    run.q.load_state_dict(ck["model"])
    run.target.load_state_dict(ck["target"])
    run.opt.load_state_dict(ck["optimizer"])
    run.buf.load_state_dict(ck["replay"])
    run.env.set_state({k: v.numpy() for k, v in ck["env_state"].items()})
    run.rng.bit_generator.state = json.loads(ck["rng"])
    run.env.rng.bit_generator.state = json.loads(ck["env_rng"])
    run.obs = ck["obs"].numpy().copy()
    st = json.loads(ck["progress"])
    run.it, run.updates, run.episodes = st["it"], st["updates"], st["episodes"]
    run.t_used = st["seconds"]
    run.recent = [tuple(r) for r in st["recent"]]
    run.losses = st["losses"]
    run.log_rows, run.eval_rows = st["log_rows"], st["eval_rows"]


def _collect(run: _Run, cfg: DQNConfig, eps: float) -> None:
    """One iteration's ε-greedy actions, the batched step, and its transitions into the buffer."""
    B = cfg.num_envs
    valid = run.env.valid_actions() if cfg.mask_invalid else np.ones((B, 8), dtype=bool)
    valid |= ~valid.any(axis=1, keepdims=True)
    with torch.no_grad():
        qv = run.q(torch.from_numpy(run.obs).float()).numpy()
    greedy = np.where(valid, qv, -np.inf).argmax(axis=1)
    explore = run.rng.random(B) < eps
    # uniform among the free headings
    random_valid = (run.rng.random((B, 8)) + valid).argmax(axis=1)
    actions = np.where(explore, random_valid, greedy)
    env, shaping = run.env, run.shaping
    before = (env.map_id.copy(), env.tf.copy(), env.pos.copy()) if shaping else None
    next_obs, reward, term, trunc, info = env.step(actions)
    assert next_obs is not None  # observe=True
    if shaping is not None and before is not None:
        reward = reward + shaping.bonus(*before, actions, info["collision"], info["success"])
    run.buf.add(run.obs, actions, reward, term | trunc, valid)
    run.obs = next_obs
    if "done_idx" in info:
        for j, ret, n in zip(info["done_idx"], info["episode_return"], info["episode_steps"]):
            run.recent.append((float(ret), int(n), bool(info["success"][j])))
        run.episodes += len(info["done_idx"])
        run.recent = run.recent[-200:]
    run.it += 1


def _update(run: _Run, cfg: DQNConfig) -> None:
    """One Adam step on a sampled batch; the target copy every ``target_every`` updates."""
    loss = td_loss(
        run.q, run.target, run.buf.sample(cfg.batch_size, run.rng), cfg.gamma, cfg.double_q
    )
    run.opt.zero_grad()
    loss.backward()  # type: ignore[no-untyped-call]  # torch leaves it unannotated
    torch.nn.utils.clip_grad_norm_(run.q.parameters(), cfg.grad_clip)
    run.opt.step()
    run.updates += 1
    run.losses.append(float(loss.detach()))
    run.losses = run.losses[-200:]
    if run.updates % cfg.target_every == 0:
        run.target.load_state_dict(run.q.state_dict())


def _log(run: _Run, B: int, eps: float, bar: Any, log: TrainLog) -> None:
    """A ``train.csv`` row (and TensorBoard scalars) from the last 100 episodes and the last 200
    losses; the episode columns are NaN until an episode has ended."""
    rr = np.array(run.recent[-100:], dtype=float).reshape(-1, 3)
    ret, steps, succ = rr.mean(axis=0) if len(rr) else (float("nan"),) * 3
    row = {
        "step": run.it * B,
        "episodes": run.episodes,
        "ep_return": round(float(ret), 4),
        "ep_steps": round(float(steps), 2),
        "ep_success": round(float(succ), 3),
        "loss": round(float(np.mean(run.losses)) if run.losses else float("nan"), 5),
        "epsilon": round(eps, 4),
        "seconds": round(run.seconds(), 1),
    }
    run.log_rows.append(row)
    log.add_train(row)
    bar.set_postfix(ret=f"{ret:.2f}", len=f"{steps:.0f}", succ=f"{succ:.2f}")


def _evaluate(run: _Run, job: _Job) -> dict[str, Any]:
    """Greedy evaluation on the held-out maps: an ``eval.csv`` row, ``policy_STEPS.pt`` and
    ``policy_best.pt`` (best held-out success so far). ``{}`` without held-out maps."""
    if not job.eval_maps:
        return {}
    cfg, B = job.cfg, job.cfg.num_envs
    run.q.eval()
    res = evaluate_policy(
        DQNBatchPolicy(run.q),
        job.eval_maps,
        trials=cfg.eval_trials,
        seed=cfg.seed + 12345,
        env_cfg=job.env_cfg,
        obs_cfg=job.obs_cfg,
        progress=False,
    )
    run.q.train()
    row = {
        "step": run.it * B,
        "success_rate": res["success_rate"],
        "mean_steps": res["mean_steps"],
        "overhead_rate_median": res["overhead_rate_median"],
        "seconds": round(run.seconds(), 1),
    }
    run.eval_rows.append(row)
    meta = {"steps": run.it * B, "train_maps": job.train_names, "eval": row}
    payload = policy_payload(run.q, job.obs_cfg, job.env_cfg, meta)
    save_torch(payload, job.out / f"policy_{run.it * B:08d}.pt")
    if row["success_rate"] >= max(r["success_rate"] for r in run.eval_rows):
        save_torch(payload, job.out / "policy_best.pt")
    return row


def _checkpoint(run: _Run, job: _Job) -> None:
    """``checkpoint.pt``, ``policy.pt``, ``train.csv`` and ``eval.csv`` of the run so far, and the
    ``policy_STEPS.pt`` snapshot unless this step's held-out evaluation just wrote it (with its
    ``eval`` row in the metadata)."""
    steps = run.it * job.cfg.num_envs
    progress_state = {
        "it": run.it,
        "updates": run.updates,
        "episodes": run.episodes,
        "seconds": run.seconds(),
        "recent": run.recent,
        "losses": run.losses,
        "log_rows": run.log_rows,
        "eval_rows": run.eval_rows,
    }
    save_torch(
        {
            **policy_payload(run.q, job.obs_cfg, job.env_cfg, {"steps": steps}),
            "target": run.target.state_dict(),
            "optimizer": run.opt.state_dict(),
            "replay": run.buf.state_dict(),
            "env_state": np_to_torch(run.env.get_state()),
            "obs": torch.from_numpy(run.obs.copy()),
            "rng": json.dumps(run.rng.bit_generator.state),
            "env_rng": json.dumps(run.env.rng.bit_generator.state),
            "train_config": json.dumps(job.cfg.to_dict()),
            "progress": json.dumps(progress_state),
        },
        job.out / "checkpoint.pt",
    )
    meta = {"steps": steps, "train_maps": job.train_names}
    payload = policy_payload(run.q, job.obs_cfg, job.env_cfg, meta)
    save_torch(payload, job.out / "policy.pt")
    if not run.eval_rows or run.eval_rows[-1]["step"] != steps:
        # a snapshot at every checkpoint, not only at held-out evaluations (a run without
        # held-out maps or with --eval-every 0 still leaves snapshots to select from)
        save_torch(payload, job.out / f"policy_{steps:08d}.pt")
    _write_csv(job.out / "train.csv", LOG_FIELDS, run.log_rows)
    _write_csv(job.out / "eval.csv", EVAL_FIELDS, run.eval_rows)


def _net_config(obs_cfg: ObsConfig, net_cfg: NetConfig | None) -> NetConfig:
    """``net_cfg`` (default: the standard network for ``obs_cfg``), checked against the window."""
    net_cfg = net_cfg or NetConfig(window=obs_cfg.window, in_channels=obs_cfg.n_channels)
    if (net_cfg.window, net_cfg.in_channels) != (obs_cfg.window, obs_cfg.n_channels):
        raise QuadgslError(
            f"network window {net_cfg.window} / {net_cfg.in_channels} channels ≠ observation "
            f"window {obs_cfg.window} / {obs_cfg.n_channels} channels"
        )
    return net_cfg


def train(
    train_maps: list[GridMaps],
    eval_maps: list[GridMaps],
    out: str | Path,
    cfg: DQNConfig = DQNConfig(),  # noqa: B008
    env_cfg: EnvConfig = EnvConfig(),  # noqa: B008
    obs_cfg: ObsConfig = ObsConfig(),  # noqa: B008
    net_cfg: NetConfig | None = None,
    resume: bool = False,
    progress: bool = True,
    stop_after: int | None = None,
    force: bool = False,
) -> TrainResult:
    """Train a Dueling DQN on ``train_maps`` (list of GridMaps) and write ``out``/:
    ``checkpoint.pt``, ``policy.pt`` (latest weights), ``policy_STEPS.pt`` (weights at each held-out
    evaluation and each checkpoint), ``policy_best.pt`` (best held-out success so far),
    ``train.csv``, ``eval.csv``, ``curve.png``, ``config.json``.

    ``stop_after``: stop (with a checkpoint) after this many steps — used to test resumption.
    A folder that already holds a run is refused unless ``resume`` (which must be asked with the
    settings stored in its ``config.json``) or ``force`` (overwrite): see
    :mod:`quadgsl.search.run_folder`."""
    job = _Job(Path(out), cfg, env_cfg, obs_cfg, [m.name for m in train_maps], list(eval_maps))
    check_run_folder(job.out, resume, force)
    check_settings(cfg, obs_cfg.window, obs_cfg.n_channels)
    net_cfg = _net_config(obs_cfg, net_cfg)
    config = run_config(cfg, env_cfg, obs_cfg, net_cfg, job.train_names, job.eval_maps)
    stored = resume and check_resume_config(job.out, config)
    job.out.mkdir(parents=True, exist_ok=True)
    run = _setup(train_maps, cfg, env_cfg, obs_cfg, net_cfg)
    if resume:
        _restore(run, job.out / "checkpoint.pt", cfg)
    if not stored:
        write_run_config(job.out, config)

    B = cfg.num_envs
    log = TrainLog(
        job.out, LOG_FIELDS, run.log_rows, run.eval_rows, purge_step=run.it * B if resume else None
    )
    total_iters = math.ceil(cfg.total_steps / B)
    stop_iters = total_iters if stop_after is None else min(total_iters, math.ceil(stop_after / B))
    learn_iters = math.ceil(cfg.learning_starts / B)
    eval_every = max(1, cfg.eval_every // B) if cfg.eval_every else 0
    ck_every = max(1, cfg.checkpoint_every // B)
    run.t0 = time.time()
    bar = tqdm(
        total=total_iters * B,
        initial=run.it * B,
        unit="step",
        desc="train",
        disable=not progress,
        dynamic_ncols=True,
        mininterval=1.0,
    )
    while run.it < stop_iters:
        eps = epsilon(cfg, run.it * B)
        _collect(run, cfg, eps)
        if run.it >= learn_iters and run.it % cfg.train_every == 0:
            _update(run, cfg)
        bar.update(B)
        if TrainLog.due(run.it, B, cfg.log_every):
            _log(run, B, eps, bar, log)
        if eval_every and run.it % eval_every == 0:
            row = _evaluate(run, job)
            log.add_evals(run.eval_rows)
            if row:
                bar.write(
                    f"eval @ {run.it * B}: success {row['success_rate']:.3f}, "
                    f"mean steps {row['mean_steps']:.1f}"
                )
        if run.it % ck_every == 0 or run.it == stop_iters:
            _checkpoint(run, job)
            pause_hook(run.it * B, job.out)
    bar.close()
    result = _finish(run, job, total_iters)
    log.add_evals(run.eval_rows)
    log.close()
    return result


def _finish(run: _Run, job: _Job, total_iters: int) -> TrainResult:
    """A completed run: a last evaluation (unless one was just made), the final checkpoint and
    the training curve."""
    B = job.cfg.num_envs
    final: dict[str, Any] = {}
    if run.it >= total_iters:
        if job.eval_maps and (not run.eval_rows or run.eval_rows[-1]["step"] != run.it * B):
            final = _evaluate(run, job)
        elif run.eval_rows:
            final = run.eval_rows[-1]
        _checkpoint(run, job)
        plot_training_curve(
            job.out / "train.csv", job.out / "curve.png", eval_csv=job.out / "eval.csv"
        )
    return TrainResult(
        steps=run.it * B,
        seconds=run.seconds(),
        final_eval=final,
        policy_path=str(job.out / "policy.pt"),
        curve_path=str(job.out / "curve.png"),
    )


def _write_csv(path: Path, fields: list[str], rows: list[dict[str, Any]]) -> None:
    with atomic_write(path, "w") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
