"""The Dueling Q-network: a small CNN on the ``(C, N, N)`` observation, then value and advantage
streams combined as ``Q = V + A − mean(A)`` (Wang et al. 2016)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch
from torch import nn

from quadgsl import QuadgslError
from quadgsl.io import DictRoundTrip
from quadgsl.search.obs import N_CHANNELS


@dataclass(frozen=True)
class NetConfig(DictRoundTrip):
    """Architecture (stored in checkpoints; a mismatch on load is a QuadgslError)."""

    #: observation window side (cells), must equal ObsConfig.window.
    window: int = 31
    #: conv channels: 16/32/32 keeps a batch-64 update near 12 ms on 2 CPU threads.
    channels: tuple[int, int, int] = (16, 32, 32)
    #: hidden units of each dueling stream.
    hidden: int = 128
    #: number of headings.
    n_actions: int = 8
    #: input channels, must equal ObsConfig.n_channels (5; 10 with a coarse window; 2 or 4 blind).
    in_channels: int = N_CHANNELS

    _dict_required: ClassVar[tuple[str, ...]] = ("window", "channels", "hidden", "n_actions")
    _dict_label: ClassVar[str] = "checkpoint network config"


class DuelingQNet(nn.Module):
    """``forward(obs (B, in_channels, N, N) float32) -> Q (B, n_actions)``."""

    def __init__(self, cfg: NetConfig = NetConfig()) -> None:
        super().__init__()
        self.cfg = cfg
        c1, c2, c3 = cfg.channels
        self.features = nn.Sequential(
            nn.Conv2d(cfg.in_channels, c1, kernel_size=4, stride=2),
            nn.ReLU(),
            nn.Conv2d(c1, c2, kernel_size=3, stride=2),
            nn.ReLU(),
            nn.Conv2d(c2, c3, kernel_size=3, stride=1),
            nn.ReLU(),
            nn.Flatten(),
        )
        if cfg.window < 19:
            raise QuadgslError(
                f"the CNN needs an observation window of at least 19 cells, got {cfg.window}"
            )
        with torch.no_grad():
            n = self.features(torch.zeros(1, cfg.in_channels, cfg.window, cfg.window)).shape[1]
        self.value = nn.Sequential(nn.Linear(n, cfg.hidden), nn.ReLU(), nn.Linear(cfg.hidden, 1))
        self.advantage = nn.Sequential(
            nn.Linear(n, cfg.hidden), nn.ReLU(), nn.Linear(cfg.hidden, cfg.n_actions)
        )

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        h = self.features(obs)
        a = self.advantage(h)
        q: torch.Tensor = self.value(h) + a - a.mean(dim=1, keepdim=True)
        return q
