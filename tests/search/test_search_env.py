"""Grid environment: dihedral transforms (grid and wind together), episode rules, rewards, time."""

import math

import numpy as np
import pytest

from quadgsl.search.env import EnvConfig, GridEnv
from quadgsl.search.maps import (
    DIHEDRAL,
    HEADING_STEPS,
    GridMaps,
    heading_permutation,
    transform_grid,
    transform_vectors,
)
from quadgsl.search.obs import CH_CONC, CH_OBSTACLE, CH_VISITS, CH_WIND_X, ObsConfig
from quadgsl.search.synthetic import synthetic_field


@pytest.fixture(scope="module")
def boxes():
    return GridMaps.from_field(synthetic_field("boxes", wind=(0.3, 0.1)))


def test_dihedral_group_maps_cells_and_headings_consistently():
    mats = DIHEDRAL
    assert len({m.tobytes() for m in mats}) == 8
    a = np.arange(36).reshape(6, 6)
    for k in range(8):
        assert sorted(transform_grid(a, k).ravel()) == list(range(36))
        perm = heading_permutation(k)
        assert sorted(perm) == list(range(8))
        # a heading's step transforms like a vector
        for h in range(8):
            assert np.array_equal(HEADING_STEPS[h] @ mats[k].T, HEADING_STEPS[perm[h]])


@pytest.mark.parametrize("k", range(8))
def test_transformed_env_measures_transformed_field_and_plume_points_downwind(boxes, k):
    ideal = EnvConfig(sensing="ideal")  # the exact cell values: ideal sensing
    env = GridEnv([boxes], 1, np.random.default_rng(0), ideal, transforms=False, autoreset=False)
    src = boxes.source_cell
    starts = boxes.free_starts()
    env.reset_envs([0], [0], [k], starts[:1], [boxes.times[0]])
    f = env.stack.frame(env.map_id, env.t_start + env.t)[0]
    conc_k = transform_grid(env.stack.conc[0, f], k)
    wind_k = transform_vectors(transform_grid(env.stack.wind[0, f], k), k)
    iy, ix = env.pos[0]
    assert env.last_conc[0] == pytest.approx(conc_k[iy, ix])
    np.testing.assert_allclose(env.last_wind[0], wind_k[iy, ix], atol=1e-6)
    # the transformed source sits where the plume peaks, and gas lies downwind of it along the
    # transformed wind, not upwind
    sy, sx = env.src[0]
    w = wind_k[sy, sx]
    d = w / np.hypot(*w)
    down = conc_k[int(round(sy + 4 * d[1])), int(round(sx + 4 * d[0]))]
    up = conc_k[int(round(sy - 4 * d[1])), int(round(sx - 4 * d[0]))]
    assert down > 10 * up
    # the obstacle channel is the transformed occupancy (padding blocked)
    assert np.array_equal(env.stack.occ_tf[0, k], transform_grid(env.stack.occ[0], k))
    assert (env.src[0] == np.array(transform_cell(src, k, env.stack.S))).all()


def transform_cell(cell, k, s):
    u = np.array([cell[1], cell[0]]) * 2 - (s - 1)
    x, y = (DIHEDRAL[k] @ u + (s - 1)) // 2
    return (y, x)


def test_random_rollouts_respect_episode_rules(boxes):
    cfg = EnvConfig(max_steps=60)
    env = GridEnv([boxes], 64, np.random.default_rng(3), cfg, ObsConfig(window=15))
    obs = env.reset()
    rng = np.random.default_rng(4)
    for _ in range(200):
        occ = env.stack.occ_tf[env.map_id, env.tf]
        ar = np.arange(env.B)
        # robot on a free cell, never at/adjacent to the source at an episode start
        assert not occ[ar, env.pos[:, 0], env.pos[:, 1]].any()
        assert (np.abs(env.start - env.src).max(axis=1) > 1).all()
        a = rng.integers(0, 8, env.B)
        target = env.pos + HEADING_STEPS[a][:, ::-1]
        s = env.stack.S
        outside = ((target < 0) | (target >= s)).any(axis=1)
        blocked = (
            outside | occ[ar, np.clip(target[:, 0], 0, s - 1), np.clip(target[:, 1], 0, s - 1)]
        )
        near = np.abs(target - env.src).max(axis=1) <= 1
        steps_before = env.steps.copy()
        obs, rew, term, trunc, info = env.step(a)
        assert np.array_equal(info["collision"], blocked)
        assert np.array_equal(info["success"], ~blocked & near)
        assert np.array_equal(term, blocked | (~blocked & near))
        assert np.array_equal(trunc, ~term & (steps_before + 1 >= cfg.max_steps))
        assert (rew[blocked] == cfg.collision).all()
        assert (rew[~blocked & near] > 0).all() and (rew[~blocked & ~near] < 0).all()
        # centre of the window: visited, and holds the newest measurement
        oc = ObsConfig(window=15)
        c = oc.radius
        live = ~(term | trunc)
        assert (obs[live, CH_VISITS, c, c] > 0).all()
        # the newest measurement, rounded to the observation dtype
        np.testing.assert_array_equal(
            obs[live, CH_CONC, c, c], oc.quantize(np.log1p(env.last_conc[live]))
        )
        np.testing.assert_array_equal(
            obs[live, CH_WIND_X, c, c], oc.quantize(env.last_wind[live, 0])
        )
        assert set(np.unique(obs[:, CH_OBSTACLE])) <= {0.0, 1.0}


def test_revisit_penalty_grows_and_time_follows_travel(boxes):
    cfg = EnvConfig()
    env = GridEnv([boxes], 1, np.random.default_rng(0), cfg, transforms=False, autoreset=False)
    # a start with a free east and west neighbour, far from the source
    st = next(
        c
        for c in boxes.free_starts()
        if abs(c[1] - boxes.source_cell[1]) > 4
        and not boxes.occupancy[c[0], c[1] - 1]
        and not boxes.occupancy[c[0], c[1] + 1]
    )
    env.reset_envs([0], [0], [0], [st], [boxes.times[0]])
    rewards = []
    for a in (0, 4, 0, 4, 0):  # east, west, east, ...
        _, r, *_ = env.step(np.array([a]))
        rewards.append(r[0])
    assert rewards[0] == pytest.approx(cfg.step)  # first visit of the east cell
    assert rewards[1] < rewards[0] and rewards[3] < rewards[1]  # start cell visited 2, 3 times
    assert env.t[0] == pytest.approx(5 * 0.5 / 0.2)
    env.step(np.array([1]))  # diagonal
    assert env.t[0] == pytest.approx(5 * 2.5 + 2.5 * math.sqrt(2))


def test_frames_loop_over_the_stationary_part(boxes):
    first, count = boxes.loop_frames
    end = boxes.times[-1]
    idx = boxes.frame_index(np.array([0.0, end, end + boxes.frame_dt, end + 1000.0]))
    assert idx[0] == 0 and idx[1] == len(boxes.times) - 1
    assert first <= idx[2] < len(boxes.times) and first <= idx[3] < len(boxes.times)
    # the plume field's rule: t → steady_from + (t − steady_from) mod (duration − steady_from)
    assert idx[2] == first + 1
    period = count * boxes.frame_dt
    t = boxes.steady_from_s + 7.0
    assert boxes.frame_index(np.array([t + 3 * period]))[0] == boxes.frame_index(np.array([t]))[0]


def test_gymnasium_wrapper_passes_env_checker(boxes):
    from gymnasium.utils.env_checker import check_env

    from quadgsl.search.gym_env import GasSearchEnv

    env = GasSearchEnv([boxes], obs_config=ObsConfig(window=11))
    check_env(env, skip_render_check=True)
    o1, _ = env.reset(seed=5)
    o2, _ = env.reset(seed=5)
    assert np.array_equal(o1, o2)


def test_float16_windows_are_the_float32_windows_rounded(boxes):
    """The default float16 observation holds exactly the float32 values rounded (same episodes)."""
    from quadgsl import QuadgslError
    from quadgsl.search.gym_env import GasSearchEnv

    envs = [
        GridEnv(
            [boxes],
            16,
            np.random.default_rng(7),
            EnvConfig(max_steps=30),
            ObsConfig(window=15, dtype=d),
        )
        for d in ("float16", "float32")
    ]
    obs = [e.reset() for e in envs]
    rng = np.random.default_rng(8)
    for _ in range(80):
        assert obs[0].dtype == np.float16 and obs[1].dtype == np.float32
        np.testing.assert_array_equal(obs[0], obs[1].astype(np.float16))
        a = rng.integers(0, 8, 16)
        obs = [e.step(a)[0] for e in envs]
    assert ObsConfig.from_dict(ObsConfig(dtype="float32").to_dict()).dtype == "float32"
    assert (
        ObsConfig.from_dict({"window": 15}).dtype == "float16"
    )  # checkpoints from before the field
    with pytest.raises(QuadgslError, match="dtype"):
        ObsConfig(dtype="int8")
    genv = GasSearchEnv([boxes], obs_config=ObsConfig(window=11))
    o, _ = genv.reset(seed=1)
    assert o.dtype == genv.observation_space.dtype == np.float16


def test_heading_table_is_east_then_counter_clockwise_with_a_row_col_view():
    from quadgsl.search.maps import HEADING_OFFSETS_RC

    for k in range(8):
        want = (round(math.cos(k * math.pi / 4)), round(math.sin(k * math.pi / 4)))
        assert tuple(HEADING_STEPS[k]) == want
        assert tuple(HEADING_OFFSETS_RC[k]) == (want[1], want[0])


def test_grid_cache_written_with_the_old_warmup_key_still_loads(boxes, tmp_path):
    old = tmp_path / "old.npz"
    np.savez_compressed(
        old,
        name=np.array(boxes.name),
        occupancy=boxes.occupancy,
        concentration=boxes.concentration,
        wind=boxes.wind,
        times=boxes.times,
        source_cell=np.array(boxes.source_cell),
        cell=np.array(boxes.cell),
        warmup_s=np.array(boxes.steady_from_s),
    )
    back = GridMaps.load(old)
    assert back.steady_from_s == boxes.steady_from_s
    boxes.save(tmp_path / "new.npz")
    assert GridMaps.load(tmp_path / "new.npz").loop_frames == boxes.loop_frames
