"""The full-body environment quadgsl/GasSearchBody-v0: Gymnasium's checker, the grid environment's
observation and reward, the decisions of ``quadgsl run``, vectorisation and bad input."""

from __future__ import annotations

import warnings
from functools import partial

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from quadgsl import QuadgslError
from quadgsl.envs.body import ENV_ID, GasSearchBodyEnv, body_reward, register_body_env
from quadgsl.envs.body_agent import BodyDQNAgent
from quadgsl.search.deploy import ObservationBuilder
from quadgsl.search.env import EnvConfig
from quadgsl.search.synthetic import SyntheticField, SyntheticScenario
from quadgsl.sim import mission as M

#: A 3 m x 2 m map (6 x 4 cells) with one block; the source far west, the start east.
TINY = SyntheticScenario(
    name="tiny-body",
    size=(3.0, 2.0),
    boxes=((2.75, 1.75, 0.3, 0.3, 0.0),),
    source_xyz=(0.25, 1.75, 0.3),
    starts={"a": (2.25, 0.75)},
)


def tiny_env(**options: object) -> GasSearchBodyEnv:
    return GasSearchBodyEnv(scenario=TINY, field=SyntheticField(TINY), start="a", **options)


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("QUADGSL_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


@pytest.mark.slow
def test_check_env_passes_without_a_warning() -> None:
    register_body_env()
    env = gym.make(ENV_ID, scenario="lab", start="exp2", max_steps=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


@pytest.mark.slow
def test_decisions_of_the_shipped_dqn_equal_quadgsl_run_on_the_lab() -> None:
    """The agent on the env picks the headings ``run_mission`` (``quadgsl run``) picks."""
    setup = M.prepare_mission("lab", "dqn", "exp1")
    ref = M.run_mission(setup, seed=0)
    assert ref.success and ref.steps > 10
    register_body_env()
    agent = BodyDQNAgent.load("dqn")
    env = gym.make(ENV_ID, scenario="lab", start="exp1", **agent.env_options())
    obs, info = env.reset(seed=0)
    headings, done = [], False
    while not done:
        a = agent.act(obs, info["action_mask"])
        headings.append(a)
        obs, _, terminated, truncated, info = env.step(a)
        done = terminated or truncated
    env.close()
    assert headings == ref.actions.tolist()
    assert info["path_length_m"] == ref.path_length_m and info["sim_seconds"] == ref.sim_seconds
    assert info["grid_path_length_m"] == ref.grid_path_length_m and info["success"]


def test_observation_and_reward_are_the_grid_environments() -> None:
    """The window is the deployment builder's of the visited cells; the reward the grid env's
    terms; info carries the physical metrics."""
    env = tiny_env(max_steps=3, obs_dtype="float16")
    assert env.observation_space.dtype == np.float16 and env.action_space.n == 8
    obs, info = env.reset(seed=3)
    assert obs.shape == (5, 31, 31) and obs.dtype == np.float16
    assert obs in env.observation_space
    np.testing.assert_array_equal(info["action_mask"], env.action_masks())
    cfg = EnvConfig()
    rewards = []
    for a in (4, 0, 4):  # west, back east (a revisit), west again
        obs, reward, terminated, truncated, info = env.step(a)
        rewards.append(reward)
    assert truncated and not terminated and info["reason"] == "max_steps"
    assert rewards[0] == cfg.step and rewards[1] == pytest.approx(cfg.step + cfg.revisit)
    assert info["path_length_m"] > 0.9 and info["sim_seconds"] > 3 * 2.0
    assert info["grid_path_length_m"] == pytest.approx(1.5) and not info["fell"]
    # the window: the mission's recorded cells through the deployment builder
    cell = M.MissionConfig().cell
    mission = env.mission
    assert mission is not None and len(mission.cells) == 4
    ref = ObservationBuilder(env.setup.occupancy, cell)
    for c, t, g, w in zip(mission.cells, mission.cell_t, mission.cell_gas, mission.cell_wind):
        ref.add(M.cell_centre(c, cell), t, g, w)
    expected = ref.build(M.cell_centre(mission.cell, cell))
    np.testing.assert_array_equal(obs, expected.astype(np.float16))
    assert obs[0, 15, 15] == np.float16(0.2)  # the current cell visited twice: 2 / visit_cap
    with pytest.raises(QuadgslError, match="ended"):
        env.step(0)
    env.close()


def test_collision_ends_the_episode_with_the_collision_reward() -> None:
    env = tiny_env(mission_config=M.MissionConfig(nav_grid="dilate"))
    obs0, info = env.reset(seed=0)
    assert not info["action_mask"][2]  # north: the block dilated by the footprint
    obs, reward, terminated, truncated, info = env.step(np.int64(2))
    assert terminated and not truncated and info["collision"] and reward == EnvConfig().collision
    np.testing.assert_array_equal(obs, obs0)  # no move, no new reading
    env.close()


def test_body_reward_of_a_fall_is_the_collision_reward() -> None:
    cfg = EnvConfig()
    base = {"collision": False, "success": False, "visits": 1, "reason": ""}
    assert body_reward({**base, "reason": "fell"}, cfg) == cfg.collision
    assert body_reward({**base, "reason": "stuck"}, cfg) == cfg.collision
    assert body_reward({**base, "reason": "success", "success": True}, cfg) == pytest.approx(
        cfg.step + cfg.success
    )
    assert body_reward({**base, "visits": 9}, cfg) == pytest.approx(
        cfg.step + cfg.revisit * cfg.revisit_cap
    )


def test_same_seed_same_episode_and_random_starts_are_free_cells() -> None:
    env = GasSearchBodyEnv(scenario=TINY, field=SyntheticField(TINY), start="random", max_steps=1)
    cells = set()
    for seed in range(4):
        _obs, info = env.reset(seed=seed)
        cells.add(info["cell"])
        assert not env.setup.occupancy[info["cell"]]
    assert len(cells) > 1
    a = int(np.flatnonzero(info["action_mask"])[0])
    out1 = env.step(a)
    env.reset(seed=3)
    out2 = env.step(a)
    np.testing.assert_array_equal(out1[0], out2[0])
    assert out1[1:4] == out2[1:4] and out1[4]["sim_seconds"] == out2[4]["sim_seconds"]
    env.close()


@pytest.mark.parametrize(
    "options, words",
    [
        ({"start": "9,9"}, "outside the map"),
        ({"start": "2.75,1.75"}, "lies in an obstacle"),
        ({"start": "nowhere"}, "named start"),
        ({"speed": 3}, "unknown option"),
        ({"obs_dtype": "int8"}, "obs_dtype"),
        ({"max_steps": 0}, "max_steps"),
        ({"render_mode": "human"}, "render_mode"),
    ],
)
def test_bad_input_is_one_clear_error(options: dict[str, object], words: str) -> None:
    kwargs = {"start": "a", **options}
    with pytest.raises(QuadgslError, match=words):
        GasSearchBodyEnv(scenario=TINY, field=SyntheticField(TINY), **kwargs)


def test_unknown_scenario_and_unknown_kwarg_through_gym_make() -> None:
    register_body_env()
    with pytest.raises(QuadgslError, match=r"unknown option.*expected"):
        gym.make(ENV_ID, scenario="lab", start="exp1", bogus=1)
    with pytest.raises(QuadgslError, match="no_such_scenario"):
        gym.make(ENV_ID, scenario="no_such_scenario", start="random")


@pytest.mark.slow
def test_async_vector_env_steps_two_processes() -> None:
    fn = partial(
        GasSearchBodyEnv, scenario=TINY, field=SyntheticField(TINY), start="a", max_steps=2
    )
    envs = gym.vector.AsyncVectorEnv([fn, fn])
    try:
        obs, info = envs.reset(seed=[0, 1])
        assert obs.shape == (2, 5, 31, 31) and info["action_mask"].shape == (2, 8)
        for a in ([4, 4], [0, 0]):
            obs, reward, _terminated, truncated, info = envs.step(np.array(a))
        assert truncated.all() and reward.shape == (2,)
        assert (info["sim_seconds"] > 4.0).all()
    finally:
        envs.close()


@pytest.mark.slow
def test_rgb_array_frame_shows_the_robot() -> None:
    env = tiny_env(render_mode="rgb_array", max_steps=1)
    env.reset(seed=0)
    frame = env.render()
    assert frame is not None and frame.shape == (480, 640, 3) and frame.dtype == np.uint8
    assert frame.std() > 5  # not a blank image
    env.close()
    assert tiny_env().render() is None
