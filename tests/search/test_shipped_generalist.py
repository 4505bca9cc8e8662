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
    named = (
        ("generalist", False),
        ("generalist-blind", True),
        ("generalist-1m", False),
        ("generalist-blind-1m", True),
        ("generalist-15m", False),
        ("generalist-blind-15m", True),
        ("generalist-450", False),
        ("generalist-blind-450", True),
    )
    for name, blind in named:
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


def test_the_shipped_pairs_are_selected_on_their_budget() -> None:
    """``generalist``/``generalist-blind`` (2M steps with the ``large`` family), the ``-1m`` and
    the ``-15m`` pairs: scored on validation success within 150 decisions; the ``-450`` pair:
    within 450 (the episode budget), from the same runs as the ``-15m`` pair."""
    named = (
        "generalist",
        "generalist-blind",
        "generalist-1m",
        "generalist-blind-1m",
        "generalist-15m",
        "generalist-blind-15m",
    )
    for name in named:
        meta = json.loads(torch.load(SHIPPED_CHECKPOINTS[name], weights_only=True)["meta"])
        assert meta["selection"]["budget"] == 150
        assert 0 < meta["selection"]["success_within_budget"] <= meta["selection"]["success_rate"]
    for name in ("generalist-450", "generalist-blind-450"):
        meta = json.loads(torch.load(SHIPPED_CHECKPOINTS[name], weights_only=True)["meta"])
        assert "budget" not in meta["selection"]
    pairs = (("generalist-15m", "generalist-450"), ("generalist-blind-15m", "generalist-blind-450"))
    for a, b in pairs:
        ma = json.loads(torch.load(SHIPPED_CHECKPOINTS[a], weights_only=True)["meta"])
        mb = json.loads(torch.load(SHIPPED_CHECKPOINTS[b], weights_only=True)["meta"])
        assert ma["recipe"] == mb["recipe"]  # one run, two snapshots
    # the current pair and the -1m pair trained on one pool, the `large` family in it
    meta = {
        n: json.loads(torch.load(SHIPPED_CHECKPOINTS[n], weights_only=True)["meta"])
        for n in ("generalist", "generalist-blind", "generalist-1m", "generalist-blind-1m")
    }
    pools = {n: m["train_maps"] for n, m in meta.items()}
    assert len({tuple(p) for p in pools.values()}) == 1
    assert any(m.startswith("large_pool") for m in pools["generalist"])
    steps = {n: m["recipe"]["train"]["total_steps"] for n, m in meta.items()}
    assert steps == {
        "generalist": 2_000_000,
        "generalist-blind": 2_000_000,
        "generalist-1m": 1_000_000,
        "generalist-blind-1m": 1_000_000,
    }
    # the 2M-step pair was chosen against the 1M-step one on the 8-maps-per-family validation set
    for n in ("generalist", "generalist-blind"):
        assert meta[n]["selection"]["validation"].startswith("31 validation maps")
