"""The shipped generalist checkpoints: named specs, their recorded recipe, and a decision."""

import json
import os

import numpy as np
import pytest
import torch

from quadgsl import QuadgslError
from quadgsl.search.checkpoint import load_policy_checkpoint
from quadgsl.search.env import EnvConfig, GridEnv
from quadgsl.search.maps import GridMaps
from quadgsl.search.policies import SHIPPED_CHECKPOINTS, make_batch_policy, resolve_checkpoint
from quadgsl.search.synthetic import synthetic_field


def test_names_resolve_to_the_shipped_files_and_a_local_path_wins(tmp_path, monkeypatch) -> None:
    for name, path in SHIPPED_CHECKPOINTS.items():
        assert resolve_checkpoint(name) == path and path.exists()
    monkeypatch.chdir(tmp_path)
    (tmp_path / "generalist").mkdir()
    with pytest.raises(QuadgslError, match=r"generalist/policy\.pt does not exist"):
        resolve_checkpoint("generalist")
    os.rmdir(tmp_path / "generalist")
    assert resolve_checkpoint("generalist") == SHIPPED_CHECKPOINTS["generalist"]


def test_the_generalists_are_robot_sensing_coarse_and_record_their_recipe() -> None:
    for name, blind in (("generalist", False), ("generalist-blind", True)):
        _, obs, env, _ = load_policy_checkpoint(SHIPPED_CHECKPOINTS[name])
        assert env.sensing == "robot" and obs.coarse == 4 and obs.blind == blind
        ck = torch.load(SHIPPED_CHECKPOINTS[name], weights_only=True)
        meta = json.loads(ck["meta"])
        train = meta["recipe"]["train"]
        assert train["shaping"] == 0.02 and meta["selection"]["step"] == meta["steps"]
        # never trained on a test or validation map
        assert not [m for m in meta["train_maps"] if "test" in m or "val" in m]


def test_the_generalist_decides_on_a_robot_sensing_grid() -> None:
    maps = GridMaps.from_field(synthetic_field("boxes"))
    pol = make_batch_policy("dqn:generalist")
    _, obs_cfg, _, _ = load_policy_checkpoint(SHIPPED_CHECKPOINTS["generalist"])
    env = GridEnv([maps], 4, np.random.default_rng(0), EnvConfig(sensing="robot"), obs_cfg)
    obs = env.reset()
    pol.reset(env, np.arange(4))
    a = np.asarray(pol.act(env, obs))
    assert a.shape == (4,) and env.valid_actions()[np.arange(4), a].all()
