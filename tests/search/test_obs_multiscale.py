"""The coarse second window and the blind channel set: env windows equal the deployment builder's,
the pooling rules hold, and the network and checkpoints carry the channel count."""

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.search.deploy import ObservationBuilder
from quadgsl.search.env import GridEnv
from quadgsl.search.maps import GridMaps
from quadgsl.search.obs import ObsConfig
from quadgsl.search.synthetic import synthetic_field

CONFIGS = [
    ObsConfig(window=7, coarse=3),
    ObsConfig(window=9, coarse=2, dtype="float32"),
    ObsConfig(window=7, blind=True),
    ObsConfig(window=7, coarse=3, blind=True),
]


@pytest.mark.parametrize("cfg", CONFIGS, ids=lambda c: f"c{c.coarse}b{int(c.blind)}{c.dtype}")
def test_builder_equals_env_observation_with_coarse_and_blind(cfg: ObsConfig) -> None:
    maps = GridMaps.from_field(synthetic_field("boxes"))
    env = GridEnv(
        [maps], 1, np.random.default_rng(3), obs_config=cfg, transforms=False, autoreset=False
    )
    env.reset()
    b = ObservationBuilder(maps.occupancy, maps.cell, cfg)
    rng = np.random.default_rng(7)
    for _ in range(50):
        iy, ix = env.pos[0]
        pos = ((ix + 0.5) * maps.cell, (iy + 0.5) * maps.cell)
        b.add(pos, env.t_start[0] + env.t[0], float(env.last_conc[0]), env.last_wind[0])
        obs = env.observe()
        assert obs.shape == (1, cfg.n_channels, cfg.window, cfg.window)
        assert obs.dtype == cfg.np_dtype
        np.testing.assert_array_equal(b.build(pos), obs[0])
        ok = np.flatnonzero(env.valid_actions()[0])
        _, _, term, trunc, _ = env.step(np.array([rng.choice(ok)]))
        if term[0] or trunc[0]:
            break


def test_coarse_pooling_rules() -> None:
    cfg = ObsConfig(window=3, coarse=2, dtype="float32")
    blocks = np.zeros((2, 5, 2, 2), dtype=np.float32)
    blocks[0, 0, 0, 0], blocks[0, 0, 0, 1] = 0.1, 0.3  # visits: max
    blocks[0, 1, 0, 0] = 1.0  # obstacles: fraction blocked
    blocks[0, 2, 1, 1] = 2.0  # concentration: max
    blocks[0, 3, 0, 0], blocks[0, 3, 0, 1] = 1.0, 0.0  # wind: mean over the two measured cells
    out = cfg.pool_blocks(blocks)
    assert out[0, 0] == pytest.approx(0.3)
    assert out[0, 1] == pytest.approx(0.25)
    assert out[0, 2] == pytest.approx(2.0)
    assert out[0, 3] == pytest.approx(0.5)
    assert (out[1] == 0).all()


def test_coarse_window_sees_the_whole_map_the_fine_one_does_not() -> None:
    maps = GridMaps.from_field(synthetic_field("empty"))
    cfg = ObsConfig(window=5, coarse=5)
    env = GridEnv([maps], 1, np.random.default_rng(0), obs_config=cfg, transforms=False)
    obs = env.reset()
    fine_free = (obs[0, 1] == 0).sum()
    coarse_free = (obs[0, 6] < 1).sum()  # pixels holding a free cell
    assert fine_free <= 25 and coarse_free > 0
    assert obs.shape[1] == 10


def test_channel_counts_and_bad_values() -> None:
    assert ObsConfig().n_channels == 5 and ObsConfig().plain
    assert ObsConfig(coarse=3).n_channels == 10
    assert ObsConfig(blind=True).n_channels == 2
    assert ObsConfig(coarse=2, blind=True).n_channels == 4
    with pytest.raises(QuadgslError, match="coarse"):
        ObsConfig(coarse=9)
    old = ObsConfig.from_dict({"window": 31, "visit_cap": 10, "conc_scale": 1.0})
    assert old.coarse == 0 and not old.blind


def test_checkpoint_with_wrong_channel_count_is_refused(tmp_path) -> None:
    from quadgsl.search.checkpoint import load_policy_checkpoint, policy_payload, save_torch
    from quadgsl.search.env import EnvConfig
    from quadgsl.search.network import DuelingQNet, NetConfig

    net = DuelingQNet(NetConfig(window=19, channels=(4, 8, 8), hidden=8, in_channels=10))
    good = ObsConfig(window=19, coarse=2)
    save_torch(policy_payload(net, good, EnvConfig()), tmp_path / "ok.pt")
    _, cfg, _, _ = load_policy_checkpoint(tmp_path / "ok.pt")
    assert cfg == good
    save_torch(policy_payload(net, ObsConfig(window=19), EnvConfig()), tmp_path / "bad.pt")
    with pytest.raises(QuadgslError, match="input channels 10"):
        load_policy_checkpoint(tmp_path / "bad.pt")
