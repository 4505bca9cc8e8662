"""The registered grid environment: same episodes as the batched env, checker, masks, errors."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils import seeding
from gymnasium.utils.env_checker import check_env

import quadgsl.envs
from quadgsl import QuadgslError
from quadgsl.envs import GRID_ENV_ID, GasSearchGridEnv
from quadgsl.search.env import EnvConfig, GridEnv
from quadgsl.search.gym_env import GasSearchEnv
from quadgsl.search.maps import HEADING_OFFSETS_RC, GridMaps
from quadgsl.search.obs import CH_OBSTACLE, ObsConfig


def play_against_batched(
    env: GasSearchEnv, maps: list[GridMaps], cfg: EnvConfig, oc: ObsConfig, seeds: range
) -> None:
    """Episodes of ``env`` equal the B = 1 batched env's on the same seeds, bit for bit."""
    rng = np.random.default_rng(3)
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        grid = GridEnv(maps, 1, seeding.np_random(seed)[0], cfg, oc, autoreset=False)
        want = grid.reset()[0]
        assert obs.dtype == oc.np_dtype and obs.tobytes() == want.tobytes()
        assert np.array_equal(info["action_mask"], grid.valid_actions()[0])
        done = False
        while not done:
            # mostly free headings (long episodes), sometimes a collision
            ok = env.action_masks()
            a = int(np.argmax(rng.random(8) + ok))
            a = int(rng.integers(0, 8)) if rng.random() < 0.05 else a
            obs, reward, term, trunc, info = env.step(a)
            g_obs, g_rew, g_term, g_trunc, g_info = grid.step(np.array([a]))
            assert obs.tobytes() == g_obs[0].tobytes()
            assert reward == float(g_rew[0])
            assert (term, trunc) == (bool(g_term[0]), bool(g_trunc[0]))
            assert info["success"] == bool(g_info["success"][0])
            assert info["collision"] == bool(g_info["collision"][0])
            if not (term or trunc):
                assert np.array_equal(info["action_mask"], grid.valid_actions()[0])
            done = term or trunc


@pytest.mark.parametrize("dtype", ["float16", "float32"])
def test_single_env_plays_the_batched_env_episode_bit_for_bit(
    boxes: GridMaps, empty: GridMaps, dtype: str
) -> None:
    env = GasSearchGridEnv([boxes, empty], obs_dtype=dtype, max_steps=60, window=15)
    # the Gymnasium grid env's default sensing is ideal
    cfg, oc = EnvConfig(max_steps=60, sensing="ideal"), ObsConfig(window=15, dtype=dtype)
    play_against_batched(env, [boxes, empty], cfg, oc, range(12))


def test_single_env_with_scaled_channels_equals_the_batched_env(boxes: GridMaps) -> None:
    cfg = EnvConfig(max_steps=80, speed=0.3, sensing="ideal")  # the scalar (ideal) path
    oc = ObsConfig(window=13, wind_scale=0.3, conc_scale=2.5, visit_cap=4)
    play_against_batched(GasSearchEnv([boxes], cfg, oc), [boxes], cfg, oc, range(6))


def test_env_checker_passes_without_a_warning(monkeypatch: pytest.MonkeyPatch) -> None:
    # on a machine without a display the human mode warns once; give that warning first
    monkeypatch.setattr(quadgsl.envs.render, "_warned_no_display", True)
    for dtype in ("float32", "float16"):
        for mode in (None, "rgb_array"):
            env = gym.make(
                GRID_ENV_ID,
                scenarios="synthetic:boxes",
                obs_dtype=dtype,
                window=11,
                render_mode=mode,
            )
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                check_env(env.unwrapped)
            env.close()


def test_registered_and_made_by_id(boxes: GridMaps) -> None:
    assert GRID_ENV_ID in gym.registry
    spec = gym.spec(GRID_ENV_ID)
    assert spec.entry_point == "quadgsl.envs.grid:GasSearchGridEnv"
    assert spec.vector_entry_point == "quadgsl.envs.vector:GridVectorEnv"
    env = gym.make(GRID_ENV_ID, scenarios="synthetic:boxes", max_steps=20, window=11)
    obs, info = env.reset(seed=0)
    assert obs.shape == (5, 11, 11) and obs.dtype == np.float32
    assert info["action_mask"].dtype == bool and info["action_mask"].shape == (8,)
    # module:id form imports the package first
    env2 = gym.make("quadgsl.envs:" + GRID_ENV_ID, scenarios="synthetic:empty", window=11)
    assert env2.reset(seed=0)[0].shape == (5, 11, 11)
    quadgsl.envs.register_envs()  # idempotent, no "overriding" warning


def test_plugin_entry_point_registers(monkeypatch: pytest.MonkeyPatch) -> None:
    """The pyproject plugin entry point names a function that registers the id."""
    import importlib
    import importlib.metadata
    import tomllib
    from pathlib import Path

    pyproject = Path(quadgsl.envs.__file__).parents[2] / "pyproject.toml"
    eps = tomllib.loads(pyproject.read_text())["project"]["entry-points"]["gymnasium.envs"]
    assert list(eps) == ["quadgsl"]
    module, attr = eps["quadgsl"].split(":")
    monkeypatch.delitem(gym.registry, GRID_ENV_ID)
    getattr(importlib.import_module(module), attr)()
    assert GRID_ENV_ID in gym.registry
    installed = importlib.metadata.entry_points(group="gymnasium.envs")
    for ep in installed:
        if ep.name == "quadgsl":
            assert ep.value == eps["quadgsl"]


def test_window_axes_rows_north_columns_east(empty: GridMaps) -> None:
    env = GasSearchGridEnv(empty, window=11, transforms=False)
    obs, _ = env.reset(seed=1)
    r = 5
    # walk east until the wall: the obstacle channel's wall appears in the east columns
    for h, (dy, dx) in enumerate(HEADING_OFFSETS_RC):
        env.reset(seed=1)
        y0, x0 = env._y, env._x
        env.step(h)
        assert (env._y - y0, env._x - x0) == (dy, dx)
    env.reset(seed=1)
    while env.action_masks()[0]:
        obs, *_ = env.step(0)  # east
    assert obs[CH_OBSTACLE, r, r + 1] == 1 and obs[CH_OBSTACLE, r, r] == 0
    while env.action_masks()[2]:
        obs, *_ = env.step(2)  # north
    assert obs[CH_OBSTACLE, r + 1, r] == 1


def test_rgb_array_render_and_human_fallback(
    boxes: GridMaps, monkeypatch: pytest.MonkeyPatch
) -> None:
    env = GasSearchGridEnv(boxes, render_mode="rgb_array", window=11)
    env.reset(seed=0)
    env.step(0)
    img = env.render()
    assert img is not None and img.dtype == np.uint8 and img.shape == (30 * 8, 30 * 8, 3)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(quadgsl.envs.render, "_warned_no_display", False)
    with pytest.warns(RuntimeWarning, match="no display"):
        human = GasSearchGridEnv(boxes, render_mode="human", window=11)
    assert human.render_mode == "rgb_array"
    human.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        frame = human.render()
        GasSearchGridEnv(boxes, render_mode="human", window=11).reset(seed=0)  # warned once
    assert frame is not None and frame.shape == img.shape


def test_bad_kwargs_give_one_clear_error(boxes: GridMaps) -> None:
    with pytest.raises(QuadgslError, match=r"unknown environment kwarg.*'scenario'.*scenarios"):
        gym.make(GRID_ENV_ID, scenario="lab")
    with pytest.raises(QuadgslError, match="scenarios: unknown field 'nosuch'"):
        GasSearchGridEnv("nosuch")
    with pytest.raises(QuadgslError, match=r"unknown spec prefix 'office'.*synthetic:.*family:"):
        GasSearchGridEnv("office:offices")
    with pytest.raises(QuadgslError, match=r"sensing: 'noisy' is not one of \('ideal', 'robot'\)"):
        GasSearchGridEnv(boxes, sensing="noisy")
    with pytest.raises(QuadgslError, match="obs_dtype"):
        GasSearchGridEnv(boxes, obs_dtype="uint8")
    with pytest.raises(QuadgslError, match="render_mode"):
        GasSearchGridEnv(boxes, render_mode="ansi")
    with pytest.raises(QuadgslError, match="heading index"):
        env = GasSearchGridEnv(boxes, window=11)
        env.reset(seed=0)
        env.step(8)
