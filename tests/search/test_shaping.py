"""Potential-based reward shaping: the goal distance, the telescoping sum, and a shaped run."""

import numpy as np
import pytest
import torch

from quadgsl import QuadgslError
from quadgsl.search.dqn import DQNConfig, train
from quadgsl.search.env import EnvConfig, GridEnv
from quadgsl.search.maps import HEADING_OFFSETS_RC, GridMaps
from quadgsl.search.network import NetConfig
from quadgsl.search.obs import ObsConfig
from quadgsl.search.shaping import Shaping, goal_distance
from quadgsl.search.synthetic import synthetic_field


def test_goal_distance_counts_eight_connected_decisions_around_walls() -> None:
    occ = np.zeros((7, 7), dtype=bool)
    d = goal_distance(occ, (3, 3))
    assert d[2:5, 2:5].max() == 0  # the 3 × 3 goal region
    assert d[0, 0] == 2 and d[0, 3] == 2 and d[1, 1] == 1
    occ[:, 5] = True  # a wall with a gap at the top row
    occ[0, 5] = False
    d = goal_distance(occ, (3, 3))
    # from (3, 6) round the wall's end: (2,6) (1,6) (0,5) (1,4) (2,4), the goal's corner
    assert d[3, 6] == 5
    assert d[3, 5] == d.max()  # a blocked cell takes the bounded "unreachable" value
    assert np.isfinite(d).all()


def test_shaping_telescopes_along_any_path() -> None:
    """Σ γ^t F_t = γ^T Φ(s_T) − Φ(s_0) for a walk that never ends at the goal."""
    occ = np.zeros((1, 9, 9), dtype=bool)
    sh = Shaping(occ, np.array([[4, 4]]), kappa=0.05, gamma=0.9)
    rng = np.random.default_rng(0)
    pos = np.array([[0, 0]])
    total, disc, start = 0.0, 1.0, pos.copy()
    for _ in range(12):
        a = rng.integers(0, 8, size=1)
        new = pos + HEADING_OFFSETS_RC[a]
        coll = ~((new >= 0) & (new < 9)).all(axis=1)
        f = sh.bonus(np.zeros(1, int), np.zeros(1, int), pos, a, coll, np.zeros(1, bool))
        total += disc * float(f[0])
        disc *= 0.9
        pos = np.where(coll[:, None], pos, new)
    phi = -0.05 * sh.dist[0, 0]
    expect = disc * phi[pos[0, 0], pos[0, 1]] - phi[start[0, 0], start[0, 1]]
    assert total == pytest.approx(expect, rel=1e-5, abs=1e-6)


def test_shaping_follows_the_dihedral_transform_of_each_env() -> None:
    maps = GridMaps.from_field(synthetic_field("boxes"))
    env = GridEnv([maps], 16, np.random.default_rng(3), EnvConfig(sensing="ideal"), ObsConfig())
    env.reset()
    sh = Shaping(env.stack.occ, env.stack.source, kappa=1.0, gamma=1.0)
    d = sh.dist[env.map_id, env.tf, env.pos[:, 0], env.pos[:, 1]]
    d_src = sh.dist[env.map_id, env.tf, env.src[:, 0], env.src[:, 1]]
    assert (d_src == 0).all() and (d > 0).all()
    # every free neighbour of a cell is at most one decision nearer or farther
    valid = env.valid_actions()
    for a in range(8):
        ok = valid[:, a]
        f = sh.bonus(env.map_id, env.tf, env.pos, np.full(16, a), ~ok, np.zeros(16, bool))
        assert (np.abs(f[ok]) <= 1.0).all()


def test_shaped_training_runs_and_shaping_zero_is_the_plain_run(tmp_path) -> None:
    torch.set_num_threads(1)
    maps = GridMaps.from_field(synthetic_field("boxes"))
    obs = ObsConfig(window=19)
    net = NetConfig(window=19, channels=(4, 8, 8), hidden=16, in_channels=obs.n_channels)
    cfg = DQNConfig(
        total_steps=256,
        num_envs=16,
        buffer_size=800,
        learning_starts=64,
        batch_size=16,
        target_every=8,
        eval_every=0,
        checkpoint_every=256,
        seed=2,
    )
    kw = dict(obs_cfg=obs, net_cfg=net, progress=False, env_cfg=EnvConfig(sensing="ideal"))
    train([maps], [], tmp_path / "plain", cfg, **kw)
    train([maps], [], tmp_path / "zero", DQNConfig(**{**cfg.to_dict(), "shaping": 0.0}), **kw)
    train([maps], [], tmp_path / "shaped", DQNConfig(**{**cfg.to_dict(), "shaping": 0.02}), **kw)
    load = lambda run: torch.load(tmp_path / run / "policy.pt", weights_only=True)["model"]  # noqa: E731
    a, b, c = load("plain"), load("zero"), load("shaped")
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)


@pytest.mark.parametrize("bad", [-0.1, 2.0, float("nan")])
def test_bad_shaping_is_refused(bad) -> None:
    with pytest.raises(QuadgslError, match="--shaping"):
        DQNConfig(shaping=bad)
