"""Robot sensing and family specs in the registered grid environments."""

from __future__ import annotations

import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from quadgsl import QuadgslError
from quadgsl.envs import GRID_ENV_ID, GasSearchGridEnv, GridVectorEnv
from quadgsl.envs import grid as grid_mod
from quadgsl.scenario import load_scenario
from quadgsl.scenario.family_registry import get_family
from quadgsl.search.env import EnvConfig
from quadgsl.search.maps import GridMaps
from quadgsl.search.obs import CH_CONC, ObsConfig

from .test_gym_grid import play_against_batched


@pytest.mark.parametrize("dtype", ["float16", "float32"])
def test_robot_single_env_plays_the_batched_robot_env_bit_for_bit(
    boxes: GridMaps, empty: GridMaps, dtype: str
) -> None:
    env = GasSearchGridEnv(
        [boxes, empty], sensing="robot", obs_dtype=dtype, max_steps=60, window=15
    )
    cfg = EnvConfig(max_steps=60, sensing="robot")
    oc = ObsConfig(window=15, dtype=dtype)
    # the batch's episodes and its sensor noise (seeded through the episode generator)
    play_against_batched(env, [boxes, empty], cfg, oc, range(8))


def test_robot_readings_are_noisy_and_seeded(boxes: GridMaps) -> None:
    ideal = GasSearchGridEnv(boxes, max_steps=40, window=15, transforms=False)
    robot = GasSearchGridEnv(boxes, sensing="robot", max_steps=40, window=15, transforms=False)

    def walk(env: GasSearchGridEnv, seed: int) -> list[np.ndarray]:
        obs, info = env.reset(seed=seed)
        out = [obs]
        rng = np.random.default_rng(0)
        for _ in range(30):
            a = int(np.argmax(rng.random(8) + info["action_mask"]))
            obs, _, term, trunc, info = env.step(a)
            out.append(obs)
            if term or trunc:
                break
        return out

    a, b, c = walk(robot, 5), walk(robot, 5), walk(ideal, 5)
    assert all(x.tobytes() == y.tobytes() for x, y in zip(a, b, strict=True))
    # same episode (start and moves: the masks do not depend on the readings) ...
    assert len(a) == len(c)
    # ... but other concentration readings: the sensor, not the cell's value
    diff = [not np.array_equal(x[CH_CONC], y[CH_CONC]) for x, y in zip(a, c, strict=True)]
    assert sum(diff) >= len(a) // 2


def test_robot_env_checker_passes_without_a_warning(boxes: GridMaps) -> None:
    env = GasSearchGridEnv(boxes, sensing="robot", max_steps=30, window=11)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)


def test_robot_vector_env_is_seeded_and_senses_through_the_sensors(
    boxes: GridMaps, empty: GridMaps
) -> None:
    def run(sensing: str, seed: int) -> list[np.ndarray]:
        vec = GridVectorEnv(4, [boxes, empty], sensing=sensing, max_steps=25, window=11)
        obs, info = vec.reset(seed=seed)
        out = [obs.copy()]
        rng = np.random.default_rng(1)
        for _ in range(40):
            a = np.argmax(rng.random((4, 8)) + info["action_mask"], axis=1)
            obs, _, _, _, info = vec.step(a)
            out.append(obs.copy())
        return out

    a, b, c = run("robot", 3), run("robot", 3), run("ideal", 3)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert any(not np.array_equal(x[:, CH_CONC], y[:, CH_CONC]) for x, y in zip(a, c, strict=True))
    # the episodes themselves (obstacle channel: map, transform and position) are the ideal ones
    assert all(np.array_equal(x[:, 1], y[:, 1]) for x, y in zip(a, c, strict=True))


def test_robot_sensing_samples_the_maps_at_the_enose_height(
    monkeypatch: pytest.MonkeyPatch, boxes: GridMaps
) -> None:
    heights = []

    def fake_load(spec: str, z: float | None = None) -> GridMaps:
        heights.append(z)
        return boxes

    monkeypatch.setattr(grid_mod, "load_maps", fake_load)
    grid_mod.grid_setup("train_00", sensing="robot")
    grid_mod.grid_setup("train_00", sensing="ideal")
    from quadgsl.search.sensing import enose_height

    assert heights == [pytest.approx(enose_height()), None]


def test_family_spec_writes_the_generated_scenario_once(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setattr(grid_mod, "cache_dir", lambda: tmp_path)
    path = grid_mod.family_scenario_file("family:wide:77:2")
    assert path == tmp_path / "scenarios" / "wide_s77_02.toml"
    want = get_family("wide").generate(77, 3, "wide_s77")[2]
    assert load_scenario(path).to_toml() == want.to_toml()
    mtime = path.stat().st_mtime_ns
    assert grid_mod.family_scenario_file("family:wide:77:2") == path
    assert path.stat().st_mtime_ns == mtime  # not rewritten
    assert grid_mod.family_scenario_file("family:classic:5").name == "gen_s5_00.toml"


def test_family_spec_reaches_load_maps_with_the_sensing_height(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, boxes: GridMaps
) -> None:
    monkeypatch.setattr(grid_mod, "cache_dir", lambda: tmp_path)
    seen = []

    def fake_load(spec: str, z: float | None = None) -> GridMaps:
        seen.append((Path(spec), z))
        return boxes

    monkeypatch.setattr(grid_mod, "load_maps", fake_load)
    env = gym.make(GRID_ENV_ID, scenarios=["family:gaden-like:9:1"], sensing="robot")
    assert seen[0][0] == tmp_path / "scenarios" / "gaden_s9_01.toml"
    assert seen[0][1] is not None
    env.close()


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ("family:nosuch:1", r"scenarios: unknown scenario family 'nosuch'"),
        ("family:wide", r"not family:NAME:SEED\[:INDEX\]"),
        ("family:wide:1:2:3", r"not family:NAME:SEED\[:INDEX\]"),
        ("family:wide:x", "must be integers"),
        ("family:wide:-1", r"SEED must be in \[0, 2\*\*63-1\], got -1"),
        ("family:wide:1:1000", r"INDEX must be in \[0, 999\], got 1000"),
    ],
)
def test_bad_family_specs_give_one_clear_error(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, spec: str, match: str
) -> None:
    monkeypatch.setattr(grid_mod, "cache_dir", lambda: tmp_path)
    with pytest.raises(QuadgslError, match=match):
        GasSearchGridEnv(spec)
    assert not (tmp_path / "scenarios").exists() or not any((tmp_path / "scenarios").iterdir())


def test_scalar_env_refuses_a_coarse_observation(boxes: GridMaps) -> None:
    from quadgsl.search.gym_env import GasSearchEnv

    with pytest.raises(QuadgslError, match="plain five-channel window"):
        GasSearchEnv([boxes], EnvConfig(sensing="ideal"), ObsConfig(coarse=2))
