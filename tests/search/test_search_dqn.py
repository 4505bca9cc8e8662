"""Dueling DQN: TD loss goes down, a killed-and-resumed run equals an uninterrupted one,
checkpoints of another architecture/window are clear errors, ONNX agrees with torch."""

import numpy as np
import pytest
import torch

from quadgsl import QuadgslError
from quadgsl.search.dqn import (
    DQNConfig,
    ReplayBuffer,
    load_policy_checkpoint,
    policy_payload,
    save_torch,
    td_loss,
    train,
)
from quadgsl.search.env import EnvConfig, GridEnv
from quadgsl.search.maps import GridMaps
from quadgsl.search.network import DuelingQNet, NetConfig
from quadgsl.search.obs import ObsConfig
from quadgsl.search.synthetic import synthetic_field

torch.set_num_threads(1)

OBS = ObsConfig(window=19)
NET = NetConfig(window=19, channels=(4, 8, 8), hidden=16)
TINY = DQNConfig(
    total_steps=768,
    num_envs=16,
    buffer_size=1600,
    learning_starts=256,
    batch_size=16,
    target_every=8,
    eval_every=0,
    checkpoint_every=384,
    seed=3,
)


@pytest.fixture(scope="module")
def maps():
    return GridMaps.from_field(synthetic_field("boxes"))


def test_dueling_head_is_value_plus_centred_advantage():
    torch.manual_seed(0)
    net = DuelingQNet(NET)
    x = torch.rand(3, 5, 19, 19)
    h = net.features(x)
    q = net(x)
    torch.testing.assert_close(q.mean(dim=1, keepdim=True), net.value(h))


def test_td_loss_decreases_with_updates(maps):
    torch.manual_seed(0)
    env = GridEnv([maps], 16, np.random.default_rng(0), EnvConfig(), OBS)
    buf = ReplayBuffer(40, 16, 19)
    obs = env.reset()
    rng = np.random.default_rng(1)
    for _ in range(39):
        a = rng.integers(0, 8, 16)
        nxt, r, te, tr, _ = env.step(a)
        buf.add(obs, a, r, te | tr)
        obs = nxt
    q = DuelingQNet(NET)
    target = DuelingQNet(NET)
    target.load_state_dict(q.state_dict())
    opt = torch.optim.Adam(q.parameters(), lr=3e-3)
    batch = buf.sample(128, rng)
    first = td_loss(q, target, batch, 0.99, False).item()
    for _ in range(100):
        loss = td_loss(q, target, batch, 0.99, False)  # frozen target: a fixed regression
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert td_loss(q, target, batch, 0.99, False).item() < 0.5 * first


def test_resumed_run_ends_where_the_uninterrupted_run_ends(maps, tmp_path):
    full = train([maps], [], tmp_path / "full", TINY, obs_cfg=OBS, net_cfg=NET, progress=False)
    part = train(
        [maps],
        [],
        tmp_path / "part",
        TINY,
        obs_cfg=OBS,
        net_cfg=NET,
        progress=False,
        stop_after=384,
    )
    assert part.steps == 384
    rest = train(
        [maps], [], tmp_path / "part", TINY, obs_cfg=OBS, net_cfg=NET, progress=False, resume=True
    )
    assert rest.steps == full.steps == 768
    a = torch.load(tmp_path / "full" / "policy.pt", weights_only=True)["model"]
    b = torch.load(tmp_path / "part" / "policy.pt", weights_only=True)["model"]
    for k in a:
        torch.testing.assert_close(a[k], b[k], rtol=1e-5, atol=1e-6)
    assert (tmp_path / "full" / "curve.png").stat().st_size > 0
    _net, obs_cfg, _, meta = load_policy_checkpoint(tmp_path / "full" / "checkpoint.pt")
    assert obs_cfg == OBS and meta["steps"] == 768
    # a snapshot at every checkpoint although nothing was evaluated (eval_every=0): the last
    # one holds the final weights, and the resumed run left the same snapshots
    for run in ("full", "part"):
        snaps = sorted(p.name for p in (tmp_path / run).glob("policy_0*.pt"))
        assert snaps == ["policy_00000384.pt", "policy_00000768.pt"]
    last = torch.load(tmp_path / "full" / "policy_00000768.pt", weights_only=True)["model"]
    for k in a:
        torch.testing.assert_close(last[k], a[k], rtol=0, atol=0)
    mid = load_policy_checkpoint(tmp_path / "part" / "policy_00000384.pt")[3]
    assert mid["steps"] == 384


def test_an_evaluated_checkpoint_keeps_its_evaluation_snapshot(maps, tmp_path):
    cfg = DQNConfig(**{**TINY.to_dict(), "eval_every": 384, "eval_trials": 2})
    train([maps], [maps], tmp_path, cfg, obs_cfg=OBS, net_cfg=NET, progress=False)
    for steps in (384, 768):
        meta = load_policy_checkpoint(tmp_path / f"policy_{steps:08d}.pt")[3]
        assert meta["steps"] == steps and meta["eval"]["step"] == steps


def test_checkpoint_of_another_window_or_architecture_is_a_clear_error(tmp_path):
    net = DuelingQNet(NET)
    bad_window = policy_payload(net, ObsConfig(window=13), EnvConfig())
    save_torch(bad_window, tmp_path / "w.pt")
    with pytest.raises(QuadgslError, match="window"):
        load_policy_checkpoint(tmp_path / "w.pt")
    other = policy_payload(net, OBS, EnvConfig())
    other["net_config"] = NetConfig(window=19, channels=(8, 8, 8), hidden=16).to_dict()
    save_torch(other, tmp_path / "a.pt")
    with pytest.raises(QuadgslError, match="architecture"):
        load_policy_checkpoint(tmp_path / "a.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(QuadgslError):
        load_policy_checkpoint(tmp_path / "junk.pt")
    torch.save({"weights": torch.zeros(3)}, tmp_path / "foreign.pt")
    with pytest.raises(QuadgslError, match="not a quadgsl"):
        load_policy_checkpoint(tmp_path / "foreign.pt")


@pytest.mark.slow
def test_onnx_export_agrees_with_torch(tmp_path):
    from quadgsl.search.export import check_onnx, export_onnx

    torch.manual_seed(1)
    net = DuelingQNet(NET)
    save_torch(policy_payload(net, OBS, EnvConfig()), tmp_path / "p.pt")
    res = export_onnx(str(tmp_path / "p.pt"), tmp_path / "p.onnx")
    assert res["max_abs_diff"] <= 1e-5 and res["same_actions"]
    diff, same = check_onnx(
        net.eval(), tmp_path / "p.onnx", 19, seed=9, batch=7
    )  # another batch size
    assert diff <= 1e-5 and same
