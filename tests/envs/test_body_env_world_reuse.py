"""Resets of the full-body environment reuse the compiled MuJoCo world: the episodes are those of a
freshly built world, bit for bit (same seed → same trajectory), whatever ran before."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from quadgsl.envs.body import GasSearchBodyEnv
from quadgsl.search.synthetic import SyntheticField, SyntheticScenario
from quadgsl.sim.mission import Mission, prepare_mission

#: A 3 m x 2 m map (6 x 4 cells) with one block; the source far west, two starts east.
TINY = SyntheticScenario(
    name="tiny-reuse",
    size=(3.0, 2.0),
    boxes=((2.75, 1.75, 0.3, 0.3, 0.0),),
    source_xyz=(0.25, 1.75, 0.3),
    starts={"a": (2.25, 0.75), "b": (1.75, 0.25)},
)
FIELD = SyntheticField(TINY)


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("QUADGSL_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def episode(env: GasSearchBodyEnv, seed: int, headings: list[int]) -> dict[str, Any]:
    """Observations, rewards, infos and the trunk log of ``headings`` walked from ``reset(seed)``
    (a heading the mask forbids is replaced by the first free one)."""
    obs, info = env.reset(seed=seed)
    out: dict[str, Any] = {"obs": [obs], "info": [info], "reward": []}
    for a in headings:
        mask = info["action_mask"]
        a = a if mask[a] else int(np.flatnonzero(mask)[0])
        obs, reward, terminated, truncated, info = env.step(a)
        out["obs"].append(obs)
        out["info"].append(info)
        out["reward"].append(reward)
        if terminated or truncated:
            break
    assert env.mission is not None
    out["trunk"] = np.asarray(env.mission.trunk_log)
    out["qpos"] = env.mission.world.data.qpos.copy()
    return out


def assert_same(a: dict[str, Any], b: dict[str, Any]) -> None:
    assert len(a["obs"]) == len(b["obs"]) and a["reward"] == b["reward"]
    for x, y in zip(a["obs"], b["obs"], strict=True):
        np.testing.assert_array_equal(x, y)
    for x, y in zip(a["info"], b["info"], strict=True):
        assert x.keys() == y.keys()
        for k in x:
            np.testing.assert_array_equal(x[k], y[k], err_msg=k)
    np.testing.assert_array_equal(a["trunk"], b["trunk"])
    np.testing.assert_array_equal(a["qpos"], b["qpos"])


def test_a_reset_reuses_the_world_and_replays_the_episode_of_a_fresh_world() -> None:
    headings = [4, 3, 4]
    fresh = GasSearchBodyEnv(scenario=TINY, field=FIELD, start="a", max_steps=3)
    first = episode(fresh, 0, headings)
    world = fresh.mission.world if fresh.mission else None
    other = episode(fresh, 1, [2, 4])  # a different episode in between
    again = episode(fresh, 0, headings)
    assert fresh.mission is not None and fresh.mission.world is world  # not recompiled
    assert_same(first, again)
    assert not np.array_equal(first["trunk"], other["trunk"])
    fresh.close()
    new = GasSearchBodyEnv(scenario=TINY, field=FIELD, start="a", max_steps=3)
    assert_same(first, episode(new, 0, headings))
    new.close()


def test_a_random_start_env_inherits_the_world_and_plays_the_fixed_start_episode() -> None:
    env = GasSearchBodyEnv(scenario=TINY, field=FIELD, start="random", max_steps=2)
    worlds, starts = [], []
    for seed in range(3):
        env.reset(seed=seed)
        assert env.mission is not None
        worlds.append(env.mission.world)
        starts.append(env.setup.start_xy)
    assert all(w is worlds[0] for w in worlds)
    got = episode(env, 5, [4, 4])
    fixed = GasSearchBodyEnv(
        scenario=TINY, field=FIELD, start=tuple(map(float, env.setup.start_xy)), max_steps=2
    )
    assert_same(got, episode(fixed, 5, [4, 4]))
    env.close()
    fixed.close()


def test_mission_reset_twice_gives_the_same_result() -> None:
    setup = prepare_mission(TINY, "random", "b", field=FIELD)
    mission = Mission(setup)
    results = []
    for _ in range(2):
        mission.reset(7)
        for a in (0, 2):
            if not mission.done and mission.action_mask()[a]:
                mission.step(a)
        results.append(mission.result())
    a, b = results
    for name in ("log_t", "log_xyz", "log_rpy", "sample_t", "sample_gas", "cells", "cell_gas"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.physics_steps == b.physics_steps and a.sim_seconds == b.sim_seconds
