"""MaskablePPO (sb3-contrib) on ``quadgsl/GasSearchGrid-v0``, with the environment's action masks.

    pip install -e ".[rl]"
    python examples/rl_maskable_ppo.py --timesteps 200000 --scenarios train_00 train_01

Policy: ``MlpPolicy`` by default (the float32 ``(5, 31, 31)`` window flattened). ``--cnn`` uses
``CnnPolicy`` with a small convolutional extractor (:class:`GridCNN`) and
``normalize_images=False``: SB3's default NatureCNN (8×8 stride 4, 4×4 stride 2, 3×3) shrinks a
31 × 31 window to nothing, and its image normalisation (÷ 255) is for uint8 pixels, not for
the window's values. MaskablePPO reads the masks through the env's ``action_masks()``.
"""

from __future__ import annotations

import argparse
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from sb3_contrib import MaskablePPO
from sb3_contrib.common.maskable.utils import get_action_masks
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.vec_env import DummyVecEnv

import quadgsl.envs  # registers quadgsl/GasSearchGrid-v0


class GridCNN(BaseFeaturesExtractor):
    """Two 3×3 convolutions with stride 2 and a linear layer: ``(5, N, N)`` → ``features``."""

    def __init__(self, observation_space: gym.spaces.Box, features: int = 128) -> None:
        super().__init__(observation_space, features)
        c = observation_space.shape[0]
        self.conv = torch.nn.Sequential(
            torch.nn.Conv2d(c, 16, 3, stride=2),
            torch.nn.ReLU(),
            torch.nn.Conv2d(16, 32, 3, stride=2),
            torch.nn.ReLU(),
            torch.nn.Flatten(),
        )
        with torch.no_grad():
            n = self.conv(torch.zeros(1, *observation_space.shape)).shape[1]
        self.head = torch.nn.Sequential(torch.nn.Linear(n, features), torch.nn.ReLU())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        out: torch.Tensor = self.head(self.conv(obs))
        return out


def make_model(env_kwargs: dict[str, Any], n_envs: int, cnn: bool, seed: int) -> MaskablePPO:
    """A MaskablePPO learner on ``n_envs`` copies of the environment."""
    venv = DummyVecEnv(
        [lambda: gym.make(quadgsl.envs.GRID_ENV_ID, **env_kwargs) for _ in range(n_envs)]
    )
    venv.seed(seed)
    if cnn:
        kwargs = dict(features_extractor_class=GridCNN, normalize_images=False)
        return MaskablePPO("CnnPolicy", venv, policy_kwargs=kwargs, n_steps=128, seed=seed)
    return MaskablePPO("MlpPolicy", venv, n_steps=128, seed=seed)


def evaluate(model: MaskablePPO, env_kwargs: dict[str, Any], episodes: int, seed: int) -> float:
    """Success rate of the masked greedy policy over ``episodes`` episodes."""
    env = gym.make(quadgsl.envs.GRID_ENV_ID, **env_kwargs)
    wins = 0
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        done = False
        while not done:
            action, _ = model.predict(obs, action_masks=get_action_masks(env), deterministic=True)
            obs, _, term, trunc, info = env.step(int(action))
            done = term or trunc
        wins += bool(info["success"])
    env.close()
    return wins / episodes


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenarios", nargs="+", default=["train_00"])
    ap.add_argument("--timesteps", type=int, default=100_000)
    ap.add_argument("--envs", type=int, default=8, help="environment copies (DummyVecEnv)")
    ap.add_argument("--sensing", default="ideal", help="ideal | robot (e-nose sensors, noise)")
    ap.add_argument("--max-steps", type=int, default=450)
    ap.add_argument("--window", type=int, default=31)
    ap.add_argument("--cnn", action="store_true", help="CnnPolicy with the GridCNN extractor")
    ap.add_argument("--eval-episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    env_kwargs = dict(
        scenarios=args.scenarios, sensing=args.sensing, max_steps=args.max_steps, window=args.window
    )
    model = make_model(env_kwargs, args.envs, args.cnn, args.seed)
    model.learn(total_timesteps=args.timesteps)
    rate = evaluate(model, env_kwargs, args.eval_episodes, seed=10_000 + args.seed)
    print(f"success rate over {args.eval_episodes} episodes: {rate:.3f}")
    return {"success_rate": rate, "timesteps": float(model.num_timesteps)}


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
