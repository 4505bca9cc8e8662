"""The replay memory of DQN training: per-environment rings of float16 observations.

Only ``obs`` is kept per slot: the next observation of slot ``i`` of an environment is slot
``i + 1`` of the same environment (with same-call auto-reset it is the new episode's first
observation exactly when ``done`` masks it out).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from quadgsl import QuadgslError
from quadgsl.search.obs import N_CHANNELS

#: ``(obs, action, reward, done, next_obs, next_valid)`` tensors of sampled transitions.
Batch = tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]


class ReplayBuffer:
    """Per-environment rings of ``capacity`` slots: ``obs (C, B, channels, N, N)`` float16,
    ``action``, ``reward``, ``done`` ``(C, B)``, ``valid`` ``(C, B, 8)`` (free headings at that
    observation)."""

    def __init__(self, capacity: int, num_envs: int, window: int, channels: int = N_CHANNELS):
        self.C, self.B = int(capacity), int(num_envs)
        if self.C < 2:
            raise QuadgslError(f"replay buffer too small: {capacity} slots per environment")
        self.obs = torch.zeros((self.C, self.B, channels, window, window), dtype=torch.float16)
        self.action = torch.zeros((self.C, self.B), dtype=torch.int64)
        self.reward = torch.zeros((self.C, self.B), dtype=torch.float32)
        self.done = torch.zeros((self.C, self.B), dtype=torch.bool)
        self.valid = torch.ones((self.C, self.B, 8), dtype=torch.bool)
        self.pos = 0
        self.full = False

    def add(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        valid: np.ndarray | None = None,
    ) -> None:
        self.obs[self.pos] = torch.from_numpy(obs)
        self.action[self.pos] = torch.from_numpy(action)
        self.reward[self.pos] = torch.from_numpy(reward.astype(np.float32))
        self.done[self.pos] = torch.from_numpy(done)
        self.valid[self.pos] = True if valid is None else torch.from_numpy(valid)
        self.pos = (self.pos + 1) % self.C
        self.full = self.full or self.pos == 0

    def __len__(self) -> int:
        return (self.C if self.full else self.pos) * self.B

    def sample(self, n: int, rng: np.random.Generator) -> Batch:
        """``(obs, action, reward, done, next_obs, next_valid)`` tensors of ``n`` transitions."""
        newest = (self.pos - 1) % self.C
        count = self.C - 1 if self.full else self.pos - 1  # slots with a successor
        if count < 1:
            raise QuadgslError("replay buffer has no complete transition yet")
        oldest = self.pos if self.full else 0
        slot = (oldest + rng.integers(0, count, size=n)) % self.C
        assert not np.any(slot == newest)
        env = rng.integers(0, self.B, size=n)
        s, e = torch.from_numpy(slot), torch.from_numpy(env)
        nxt = torch.from_numpy((slot + 1) % self.C)
        return (
            self.obs[s, e].float(),
            self.action[s, e],
            self.reward[s, e],
            self.done[s, e].float(),
            self.obs[nxt, e].float(),
            self.valid[nxt, e],
        )

    def state_dict(self) -> dict[str, Any]:
        return {
            "obs": self.obs,
            "action": self.action,
            "reward": self.reward,
            "done": self.done,
            "valid": self.valid,
            "pos": self.pos,
            "full": self.full,
        }

    def load_state_dict(self, d: dict[str, Any]) -> None:
        if tuple(d["obs"].shape) != tuple(self.obs.shape):
            raise QuadgslError(
                f"checkpoint replay buffer {tuple(d['obs'].shape)} ≠ {tuple(self.obs.shape)}"
            )
        self.obs, self.action, self.reward, self.done = (
            d["obs"],
            d["action"],
            d["reward"],
            d["done"],
        )
        self.valid = d["valid"]
        self.pos, self.full = int(d["pos"]), bool(d["full"])
