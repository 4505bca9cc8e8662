"""CleanRL-style DQN on the vector grid environment (``GridVectorEnv``), with action masking.

    python examples/rl_cleanrl_dqn.py --total-timesteps 500000 --num-envs 64

One file, top to bottom: hyperparameters (:class:`Args`), the Q-network, a numpy replay
buffer, and the loop. ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``
gives the batched environment; it autoresets with ``AutoresetMode.NEXT_STEP``: the step after
an episode's end returns the new episode's first observation, so that transition (from a final
observation to a first one) is not stored. Greedy and random actions are both restricted to
the free headings of ``info["action_mask"]``; the bootstrap target takes the max over free
headings of the next cell too.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, fields

import gymnasium as gym
import numpy as np
import torch
from torch import nn

import quadgsl.envs  # registers quadgsl/GasSearchGrid-v0


@dataclass(frozen=True)
class Args:
    """Hyperparameters (command-line flags of the same names, ``_`` → ``-``)."""

    scenarios: str = "train_00"  #: comma-separated scenario specs
    sensing: str = "ideal"  #: ideal | robot (the e-nose's sensors, noise and dynamics)
    num_envs: int = 64  #: vectorised environments
    total_timesteps: int = 200_000  #: environment steps over all envs
    max_steps: int = 450  #: episode step limit
    window: int = 31  #: observation window side (cells, odd)
    learning_rate: float = 2.5e-4
    buffer_size: int = 100_000  #: transitions kept
    gamma: float = 0.99
    target_network_frequency: int = 500  #: gradient steps between target updates
    batch_size: int = 128
    start_e: float = 1.0  #: exploration rate at the start
    end_e: float = 0.05  #: exploration rate after exploration_fraction of the steps
    exploration_fraction: float = 0.5
    learning_starts: int = 2_000  #: environment steps before the first update
    train_frequency: int = 1  #: vector steps between updates
    seed: int = 0


class QNetwork(nn.Module):
    """``(B, 5, N, N)`` windows → ``(B, 8)`` heading values."""

    def __init__(self, channels: int, window: int, n_actions: int) -> None:
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv2d(channels, 16, 3, stride=2),
            nn.ReLU(),
            nn.Conv2d(16, 32, 3, stride=2),
            nn.ReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            n = self.net(torch.zeros(1, channels, window, window)).shape[1]
        self.head = nn.Sequential(nn.Linear(n, 256), nn.ReLU(), nn.Linear(256, n_actions))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out: torch.Tensor = self.head(self.net(x))
        return out


class ReplayBuffer:
    """A ring of transitions ``(obs, action, reward, next_obs, next_mask, done)``."""

    def __init__(self, size: int, obs_shape: tuple[int, ...], n_actions: int) -> None:
        self.obs = np.zeros((size, *obs_shape), dtype=np.float32)
        self.next_obs = np.zeros_like(self.obs)
        self.action = np.zeros(size, dtype=np.int64)
        self.reward = np.zeros(size, dtype=np.float32)
        self.done = np.zeros(size, dtype=np.float32)
        self.next_mask = np.zeros((size, n_actions), dtype=bool)
        self.size, self.pos, self.full = size, 0, False

    def add(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        next_obs: np.ndarray,
        next_mask: np.ndarray,
        done: np.ndarray,
    ) -> None:
        """Store ``len(action)`` transitions (arrays with a leading env axis)."""
        for i in range(len(action)):
            p = self.pos
            self.obs[p], self.action[p], self.reward[p] = obs[i], action[i], reward[i]
            self.next_obs[p], self.next_mask[p], self.done[p] = next_obs[i], next_mask[i], done[i]
            self.pos = (p + 1) % self.size
            self.full = self.full or self.pos == 0

    def sample(self, n: int, rng: np.random.Generator) -> dict[str, torch.Tensor]:
        idx = rng.integers(0, self.size if self.full else self.pos, n)
        return {
            k: torch.as_tensor(getattr(self, k)[idx])
            for k in ("obs", "action", "reward", "next_obs", "next_mask", "done")
        }


def linear_schedule(start: float, end: float, duration: float, t: int) -> float:
    """The exploration rate at step ``t``: from ``start`` to ``end`` over ``duration`` steps."""
    return max(end, start + (end - start) * t / max(duration, 1.0))


def masked_argmax(q: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """The best free heading per row of ``q (B, 8)`` under ``mask (B, 8)``."""
    return q.masked_fill(~mask, -torch.inf).argmax(dim=1)


def td_update(
    q_network: QNetwork,
    target_network: QNetwork,
    optimizer: torch.optim.Optimizer,
    data: dict[str, torch.Tensor],
    args: Args,
) -> float:
    """One gradient step on the TD error; the target's max runs over the free next headings."""
    with torch.no_grad():
        q_next = target_network(data["next_obs"]).masked_fill(~data["next_mask"], -1e9)
        target = data["reward"] + args.gamma * q_next.max(dim=1).values * (1 - data["done"])
    q = q_network(data["obs"]).gather(1, data["action"][:, None]).squeeze(1)
    loss = nn.functional.mse_loss(q, target)
    optimizer.zero_grad()
    loss.backward()
    optimizer.step()
    return float(loss.detach())


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    for f in fields(Args):
        ap.add_argument("--" + f.name.replace("_", "-"), type=type(f.default), default=f.default)
    args = Args(**vars(ap.parse_args(argv)))
    rng = np.random.default_rng(args.seed)
    torch.manual_seed(args.seed)

    envs = gym.make_vec(
        quadgsl.envs.GRID_ENV_ID,
        num_envs=args.num_envs,
        vectorization_mode="vector_entry_point",
        scenarios=args.scenarios.split(","),
        sensing=args.sensing,
        max_steps=args.max_steps,
        window=args.window,
    )
    assert isinstance(envs.single_observation_space, gym.spaces.Box)
    assert isinstance(envs.single_action_space, gym.spaces.Discrete)
    obs_shape = envs.single_observation_space.shape
    n_actions = int(envs.single_action_space.n)
    q_network = QNetwork(obs_shape[0], obs_shape[1], n_actions)
    target_network = QNetwork(obs_shape[0], obs_shape[1], n_actions)
    target_network.load_state_dict(q_network.state_dict())
    optimizer = torch.optim.Adam(q_network.parameters(), lr=args.learning_rate)
    rb = ReplayBuffer(args.buffer_size, obs_shape, n_actions)

    obs, info = envs.reset(seed=args.seed)
    mask = info["action_mask"]
    prev_done = np.zeros(args.num_envs, dtype=bool)
    returns, successes, ep_ret = [], [], np.zeros(args.num_envs)
    updates, start = 0, time.time()
    n_iter = args.total_timesteps // args.num_envs
    for it in range(n_iter):
        step = it * args.num_envs
        epsilon = linear_schedule(
            args.start_e, args.end_e, args.exploration_fraction * args.total_timesteps, step
        )
        random_actions = np.argmax(rng.random(mask.shape) + mask, axis=1)  # random free heading
        with torch.no_grad():
            greedy = masked_argmax(q_network(torch.as_tensor(obs)), torch.as_tensor(mask)).numpy()
        actions = np.where(rng.random(args.num_envs) < epsilon, random_actions, greedy)

        next_obs, rewards, terminations, truncations, info = envs.step(actions)
        next_mask = info["action_mask"]
        # NEXT_STEP autoreset: envs that ended last step were reset now; skip those transitions
        keep = ~prev_done
        rb.add(
            obs[keep],
            actions[keep],
            rewards[keep],
            next_obs[keep],
            next_mask[keep],
            terminations[keep],
        )
        ep_ret = np.where(prev_done, 0.0, ep_ret + rewards)
        done = terminations | truncations
        for i in np.flatnonzero(done):
            returns.append(float(ep_ret[i]))
            successes.append(bool(info["success"][i]))
        prev_done = done
        obs, mask = next_obs, next_mask

        if step >= args.learning_starts and it % args.train_frequency == 0:
            td_update(q_network, target_network, optimizer, rb.sample(args.batch_size, rng), args)
            updates += 1
            if updates % args.target_network_frequency == 0:
                target_network.load_state_dict(q_network.state_dict())
    envs.close()
    recent = successes[-100:]
    out = {
        "episodes": float(len(returns)),
        "success_rate_last_100": float(np.mean(recent)) if recent else 0.0,
        "mean_return_last_100": float(np.mean(returns[-100:])) if returns else 0.0,
        "updates": float(updates),
        "steps_per_s": n_iter * args.num_envs / (time.time() - start),
    }
    print(out)
    return out


if __name__ == "__main__":
    main()
