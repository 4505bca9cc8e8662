"""Training for generalization: a coarse-window, blind or gain-randomized run trains, resumes
exactly and loads back as a policy; ``dqn-blind`` runs a blind checkpoint as it is and a sighted
one on zeroed inputs (``dqn-zeroed``); the training pool refuses reserved seeds."""

import numpy as np
import pytest
import torch

from quadgsl import QuadgslError
from quadgsl.experiments.train_pool import PoolSpec, reserved_seeds, write_pool
from quadgsl.scenario import load_scenario
from quadgsl.search.dqn import DQNConfig, load_policy_checkpoint, train
from quadgsl.search.env import GridEnv
from quadgsl.search.evaluate import evaluate_policy
from quadgsl.search.maps import GridMaps
from quadgsl.search.network import NetConfig
from quadgsl.search.obs import ObsConfig
from quadgsl.search.policies import make_batch_policy
from quadgsl.search.synthetic import synthetic_field

torch.set_num_threads(1)

TINY = DQNConfig(
    total_steps=512,
    num_envs=16,
    buffer_size=1600,
    learning_starts=128,
    batch_size=16,
    target_every=8,
    eval_every=0,
    checkpoint_every=256,
    seed=5,
    conc_gain=(0.5, 2.0),
)


@pytest.fixture(scope="module")
def maps() -> GridMaps:
    return GridMaps.from_field(synthetic_field("boxes"))


def _net(obs: ObsConfig) -> NetConfig:
    return NetConfig(window=obs.window, channels=(4, 8, 8), hidden=16, in_channels=obs.n_channels)


@pytest.mark.slow
@pytest.mark.parametrize(
    "obs",
    [ObsConfig(window=19, coarse=2), ObsConfig(window=19, blind=True)],
    ids=["coarse", "blind"],
)
def test_run_resumes_exactly_and_loads_as_a_policy(maps, tmp_path, obs) -> None:
    kw = dict(obs_cfg=obs, net_cfg=_net(obs), progress=False)
    train([maps], [], tmp_path / "full", TINY, **kw)
    train([maps], [], tmp_path / "part", TINY, stop_after=256, **kw)
    train([maps], [], tmp_path / "part", TINY, resume=True, **kw)
    a = torch.load(tmp_path / "full" / "policy.pt", weights_only=True)["model"]
    b = torch.load(tmp_path / "part" / "policy.pt", weights_only=True)["model"]
    for k in a:
        torch.testing.assert_close(a[k], b[k], rtol=1e-5, atol=1e-6)
    _, cfg, _, _ = load_policy_checkpoint(tmp_path / "full" / "policy.pt")
    assert cfg == obs
    pol = make_batch_policy(f"dqn-blind:{tmp_path / 'full' / 'policy.pt'}")
    assert pol.blind_inputs == (not obs.blind)  # a blind checkpoint runs as it is
    res = evaluate_policy(pol, [maps], trials=4, seed=0, progress=False)
    assert 0.0 <= res["success_rate"] <= 1.0


@pytest.mark.slow
def test_dqn_zeroed_refuses_a_blind_checkpoint_and_zeroes_a_sighted_one(maps, tmp_path) -> None:
    sighted, blind = ObsConfig(window=19), ObsConfig(window=19, blind=True)
    cfg = DQNConfig(**{**TINY.to_dict(), "total_steps": 128, "learning_starts": 64})
    for name, obs in (("s", sighted), ("b", blind)):
        train([maps], [], tmp_path / name, cfg, obs_cfg=obs, net_cfg=_net(obs), progress=False)
    assert make_batch_policy(f"dqn-zeroed:{tmp_path / 's' / 'policy.pt'}").blind_inputs
    with pytest.raises(QuadgslError, match="trained blind"):
        make_batch_policy(f"dqn-zeroed:{tmp_path / 'b' / 'policy.pt'}")


def test_gain_is_drawn_per_episode_only_when_asked(maps) -> None:
    env = GridEnv([maps], 64, np.random.default_rng(0), obs_config=ObsConfig(window=19))
    env.reset()
    assert (env.conc_gain == 1).all() and "conc_gain" not in env.get_state()
    env.gain_range = (0.5, 2.0)
    env.reset()
    g = env.conc_gain
    assert 0.5 <= g.min() < g.max() <= 2.0 and "conc_gain" in env.get_state()


def test_bad_gain_range_is_refused() -> None:
    with pytest.raises(QuadgslError, match="--conc-gain"):
        DQNConfig(conc_gain=(2.0, 1.0))


def test_pool_is_split_over_families_and_never_uses_reserved_seeds(tmp_path) -> None:
    spec = PoolSpec(("classic", "wide", "gaden-like"), 5, 2000, duration_s=120.0)
    assert spec.counts() == [2, 2, 1]
    paths = write_pool(spec, tmp_path)
    assert [p.stem for p in paths] == [
        "gen_pool_00",
        "gen_pool_01",
        "wide_pool_00",
        "wide_pool_01",
        "gaden_pool_00",
    ]
    assert all(load_scenario(p).duration_s == 120.0 for p in paths)
    assert {2, 1301, 1311, 1333} <= set(reserved_seeds())
    with pytest.raises(QuadgslError, match=r"1311.*wide validation"):
        PoolSpec(("classic", "wide"), 4, 1310)
    with pytest.raises(QuadgslError, match="unknown scenario family"):
        PoolSpec(("nope",), 4, 2000)
    with pytest.raises(QuadgslError, match="--pool-duration"):
        PoolSpec(("wide",), 4, 2000, duration_s=30.0)


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--families", "nope"], "unknown scenario family"),
        (["--families", "wide", "--pool-seed", "1311"], "reserved for the wide validation maps"),
        (["--families", "classic,wide", "--pool", "1"], "smaller than the 2 families"),
        ([], "give --scenarios, --families, or both"),
        (["--scenarios", "synthetic:empty", "--conc-gain", "3", "1"], "--conc-gain"),
        (["--scenarios", "synthetic:empty", "--coarse", "9"], "coarse"),
    ],
)
def test_train_bad_pool_input_is_one_line_and_exit_2(capsys, tmp_path, extra, words) -> None:
    from quadgsl.cli import main

    out = tmp_path / "run"
    assert main(["train", "--out", str(out), "--steps", "64", *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]
    assert not (out / "pool").exists() or not any((out / "pool").iterdir())


def _select_run(maps, tmp_path):
    """A tiny trained run with one ``policy_STEPS.pt`` snapshot and the loaded
    ``benchmarks/select_checkpoint.py`` module."""
    obs = ObsConfig(window=19)
    cfg = DQNConfig(**{**TINY.to_dict(), "total_steps": 128, "learning_starts": 64})
    train([maps], [], tmp_path, cfg, obs_cfg=obs, net_cfg=_net(obs), progress=False)
    assert (tmp_path / "policy_00000128.pt").is_file()  # the checkpoint's snapshot
    return _load_script("select_checkpoint")


@pytest.mark.slow
def test_select_checkpoint_scores_each_validation_group(maps, tmp_path, capsys) -> None:
    import json

    mod = _select_run(maps, tmp_path)
    argv = ["--run", str(tmp_path), "--scenarios", "synthetic:empty", "synthetic:boxes"]
    assert mod.main([*argv, "--trials", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    best = out["best"]
    assert set(best["groups"]) == {"synthetic:empty", "synthetic:boxes"}
    rates = [g["success_rate"] for g in best["groups"].values()]
    assert best["success_rate"] == pytest.approx(sum(rates) / 2, abs=1e-4)
    # one map per group here: the per-map scores are the groups' (maps by their own names)
    assert sorted(best["maps"]) == ["synthetic-boxes", "synthetic-empty"]
    assert sorted(best["maps"].values()) == pytest.approx(sorted(rates), abs=1e-4)


@pytest.mark.slow
def test_select_checkpoint_budget_scores_success_within_it(maps, tmp_path, capsys) -> None:
    import json

    mod = _select_run(maps, tmp_path)
    argv = ["--run", str(tmp_path), "--scenarios", "synthetic:empty", "--trials", "6", "--json"]
    outs = {}
    for budget in (None, 1, 450):
        extra = [] if budget is None else ["--budget", str(budget)]
        assert mod.main([*argv, *extra]) == 0
        outs[budget] = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["best"]
    # the full budget scores what the default scores; one decision never reaches the source
    assert outs[450]["success_within_budget"] == pytest.approx(outs[None]["success_rate"])
    assert outs[1]["success_within_budget"] == 0.0
    assert outs[1]["success_rate"] == outs[None]["success_rate"]  # same episodes
    with pytest.raises(SystemExit, match="--budget must be >= 1"):
        mod.main([*argv, "--budget", "0"])


@pytest.mark.slow
def test_select_checkpoint_scores_named_checkpoints(maps, tmp_path, capsys) -> None:
    import json

    mod = _select_run(maps, tmp_path)
    snap, final = tmp_path / "policy_00000128.pt", tmp_path / "policy.pt"
    argv = ["--scenarios", "synthetic:empty", "--trials", "4", "--json"]
    assert mod.main(["--checkpoints", str(snap), str(final), *argv]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["checkpoints"] == [str(snap), str(final)] and out["run"] is None
    rows = out["snapshots"]
    assert [r["checkpoint"] for r in rows] == [str(snap), str(final)]
    assert [r["step"] for r in rows] == [128, 128]  # the step each file's metadata holds
    # the same run scored through --run gives the snapshot the same figures
    assert mod.main(["--run", str(tmp_path), *argv]) == 0
    by_run = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["snapshots"][0]
    assert by_run["success_rate"] == rows[0]["success_rate"]
    with pytest.raises(SystemExit, match="does not exist"):
        mod.main(["--checkpoints", str(tmp_path / "nope.pt"), *argv])
    with pytest.raises(SystemExit):  # --run and --checkpoints exclude each other
        mod.main(["--run", str(tmp_path), "--checkpoints", str(snap), *argv])


@pytest.mark.slow
def test_ensemble_of_one_snapshot_twice_scores_as_the_snapshot(maps, tmp_path, capsys) -> None:
    import json

    sel = _select_run(maps, tmp_path)
    snap = str(tmp_path / "policy_00000128.pt")
    argv = ["--scenarios", "synthetic:empty", "--trials", "4", "--budget", "150", "--json"]
    assert sel.main(["--checkpoints", snap, *argv]) == 0
    single = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["best"]
    ens = _load_script("ensemble_validation")
    assert ens.main(["--checkpoints", snap, snap, *argv]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    # the mean Q of two copies is the copy's Q: the same greedy actions, the same trials
    assert out["success_within_budget"] == single["success_within_budget"]
    assert out["success_rate"] == single["success_rate"]
    with pytest.raises(SystemExit, match="ensemble_validation"):
        ens.main(["--checkpoints", str(tmp_path / "nope.pt"), *argv])


def _load_script(name: str):
    import importlib.util
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, script)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_ship_checkpoint_adds_recipe_and_selection_and_keeps_the_weights(
    maps, tmp_path, capsys
) -> None:
    import json

    sel = _select_run(maps, tmp_path / "run")
    argv = ["--run", str(tmp_path / "run"), "--scenarios", "synthetic:empty", "--trials", "3"]
    assert sel.main([*argv, "--budget", "150", "--json"]) == 0
    (tmp_path / "select.json").write_text(capsys.readouterr().out)
    ship = _load_script("ship_checkpoint")
    out = tmp_path / "shipped.pt"
    args = ["--selection", str(tmp_path / "select.json"), "--validation", "synthetic empty"]
    assert ship.main([*args, "--out", str(out)]) == 0
    a = torch.load(tmp_path / "run" / "policy_00000128.pt", weights_only=True)
    b = torch.load(out, weights_only=True)
    for k in a["model"]:
        torch.testing.assert_close(a["model"][k], b["model"][k], rtol=0, atol=0)
    meta = json.loads(b["meta"])
    assert meta["recipe"] == json.loads((tmp_path / "run" / "config.json").read_text())
    assert meta["selection"]["budget"] == 150 and meta["selection"]["step"] == meta["steps"]
    assert meta["selection"]["validation"] == "synthetic empty"
    load_policy_checkpoint(out)  # loads as a policy
    # an existing file is kept without --force; a selection without a best is refused
    capsys.readouterr()
    assert ship.main([*args, "--out", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    (tmp_path / "bad.json").write_text('{"snapshots": []}')
    bad = ["--selection", str(tmp_path / "bad.json"), "--validation", "x"]
    assert ship.main([*bad, "--out", str(tmp_path / "other.pt")]) == 2
    assert "no 'best' snapshot" in capsys.readouterr().err
    assert not (tmp_path / "other.pt").exists()


@pytest.mark.slow
def test_pool_builders_run_one_thread_per_numeric_library() -> None:
    import os

    from quadgsl.experiments.executor import THREAD_ENV_VARS, _single_thread_env
    from quadgsl.experiments.train_pool import pool_executor

    before = {name: os.environ.get(name) for name in THREAD_ENV_VARS}
    with pool_executor(2) as ex:
        with _single_thread_env():
            futs = [ex.submit(os.getenv, name) for name in THREAD_ENV_VARS]
        assert [f.result() for f in futs] == ["1"] * len(THREAD_ENV_VARS)
    # the caller's environment is left as it was
    assert {name: os.environ.get(name) for name in THREAD_ENV_VARS} == before
