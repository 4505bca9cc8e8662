"""Robot sensing in the grid environment: the batched sensor models equal the body's per-sensor
objects, the e-nose height, the detection thresholds and the sensing-mode checks."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.cli import main
from quadgsl.plume.sensors import Anemometer
from quadgsl.search.env import EnvConfig, GridEnv
from quadgsl.search.maps import load_maps
from quadgsl.search.sensing import (
    GridSensors,
    detection_threshold,
    enose_height,
    gas_model,
    resolve_sensing,
)

MOVE_S = (2.5, 2.5 * np.sqrt(2))
WINDOW_S = 0.75


class Replay:
    """A generator stand-in that returns given standard normal draws in order."""

    def __init__(self, values: list[float]) -> None:
        self.values = list(values)

    def standard_normal(self, size: Any = None) -> Any:
        if size is None:
            return self.values.pop(0)
        n = int(np.prod(size))
        out = np.array([self.values.pop(0) for _ in range(n)], dtype=np.float64)
        return out.reshape(size)


class Constant:
    """A field whose concentration and wind are set between moves."""

    c = 0.0
    w = np.zeros(3)

    def concentration(self, points: np.ndarray, t: float) -> np.ndarray:
        return np.full(len(points), self.c)

    def wind(self, points: np.ndarray, t: float) -> np.ndarray:
        return np.tile(self.w, (len(points), 1))


def scalar_moves(kind: str, cs: list[float], moves: list[int], z_gas: np.ndarray) -> list[float]:
    """A scalar sensor of ``kind`` walked through the grid episode: a first measurement at the
    start, one orthogonal move time standing there, then one move per ``moves``; the recorded
    reading of each cell = the mean of the last ``k`` samples (fed the batch's draws)."""
    sensor, field = gas_model(kind), Constant()
    rate = sensor.rate_hz
    k = z_gas.shape[1]
    counts = [int(np.floor(MOVE_S[0] * rate + 1e-9))] + [
        int(np.floor(MOVE_S[m] * rate + 1e-9)) for m in moves
    ]
    draws: list[float] = [0.0]  # the first measurement (its reading is not recorded)
    for j, n in enumerate(counts):
        draws += [0.0] * (n - k) + [float(v) for v in z_gas[j]]
    sensor.reset(Replay(draws))  # type: ignore[arg-type]
    field.c = cs[0]
    sensor.sample(0.0, np.zeros(3), np.eye(3), field)
    step, out = 0, []
    background = getattr(sensor, "background_ppm", 0.0)
    for j, n in enumerate(counts):
        field.c = cs[j]
        readings = []
        for _ in range(n):
            step += 1
            r = sensor.sample(step / rate, np.zeros(3), np.eye(3), field)
            readings.append(sensor.to_ppm(r) if kind == "mox" else r - background)
        out.append(float(np.mean(readings[-k:])))
    return out


@pytest.mark.parametrize("kind", ["pid", "co2", "mox"])
def test_batched_gas_readings_equal_the_scalar_sensor_on_the_same_draws(kind: str) -> None:
    cs = [0.0, 3.0, 40.0, 0.5, 0.0]
    moves = [0, 1, 0, 1]
    sensors = GridSensors([kind], 1, MOVE_S, WINDOW_S, np.random.default_rng(11), "samples")
    twin = np.random.default_rng(11)  # the same draws, in the batch's order
    got, z_gas = [], []
    for j, c in enumerate(cs):
        k = sensors.kinds[0].k
        z_gas.append(twin.standard_normal((1, k))[0])
        twin.standard_normal((1, sensors.k_wind, 2), dtype=np.float32)
        move = None if j == 0 else np.array([moves[j - 1]])
        gas, _ = sensors.sense(np.array([0]), np.array([0]), np.array([c]), np.zeros((1, 2)), move)
        got.append(float(gas[0]))
    want = scalar_moves(kind, cs, moves, np.array(z_gas, dtype=np.float64))
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


def test_batched_wind_reading_equals_the_scalar_anemometer_on_the_same_draws() -> None:
    sensors = GridSensors(["pid"], 3, MOVE_S, WINDOW_S, np.random.default_rng(4), "samples")
    twin = np.random.default_rng(4)
    w = np.array([[0.5, 0.1], [-0.2, 0.3], [0.0, -0.8]])
    twin.standard_normal((3, sensors.kinds[0].k))
    z = twin.standard_normal((3, sensors.k_wind, 2), dtype=np.float32).astype(np.float64)
    _, wind = sensors.sense(np.arange(3), np.zeros(3, dtype=np.int64), np.zeros(3), w, None)
    for b in range(3):
        an, field = Anemometer(), Constant()
        an.reset(Replay(list(z[b].reshape(-1))))  # type: ignore[arg-type]
        field.w = np.array([*w[b], 0.0])
        vec = [an.sample(i / an.rate_hz, np.zeros(3), np.eye(3), field).vector for i in range(15)]
        np.testing.assert_allclose(wind[b], np.mean(vec, axis=0), atol=2e-6)


def test_robot_sensing_reads_less_gas_at_enose_height_than_at_the_source_height(
    tiny_field: Path,
) -> None:
    at_source = load_maps(str(tiny_field))
    at_nose = load_maps(str(tiny_field), z=enose_height())
    assert at_nose.z == pytest.approx(enose_height()) and 0.2 < enose_height() < 0.26
    first, _ = at_source.loop_frames
    # the 3 x 3 cells around the source, over the looped frames
    sy, sx = at_source.source_cell
    near = np.s_[first:, max(0, sy - 1) : sy + 2, max(0, sx - 1) : sx + 2]
    assert float(at_nose.concentration[near].mean()) < 0.9 * float(
        at_source.concentration[near].mean()
    )
    # the robot's readings in the cell of the most gas near the source
    local = at_source.concentration[near].mean(axis=0)
    dy, dx = np.unravel_index(int(np.argmax(local)), local.shape)
    cell = [max(0, sy - 1) + int(dy), max(0, sx - 1) + int(dx)]
    n = 256
    starts, t = np.tile([cell], (n, 1)), at_nose.times[first] + np.linspace(0, 20, n)
    readings = []
    for maps, cfg in ((at_nose, EnvConfig()), (at_source, EnvConfig(sensing="ideal"))):
        env = GridEnv([maps], n, np.random.default_rng(0), cfg, transforms=False)
        env.reset_envs(np.arange(n), np.zeros(n), np.zeros(n), starts, t)
        readings.append(float(env.last_conc.mean()))
    assert 0 < readings[0] < 0.9 * readings[1]


@pytest.mark.parametrize("kind", ["pid", "co2", "mox"])
def test_thresholds_from_the_sensor_keep_clean_air_false_alarms_rare(kind: str) -> None:
    n = 5000
    sensors = GridSensors([kind], n, MOVE_S, WINDOW_S, np.random.default_rng(123))
    idx, m = np.arange(n), np.zeros(n, dtype=np.int64)
    zero, still = np.zeros(n), np.zeros((n, 2))
    first, _ = sensors.sense(idx, m, zero, still, None)
    moved, _ = sensors.sense(idx, m, zero, still, idx % 2)
    clean = np.concatenate([first, moved])
    threshold = detection_threshold(kind)
    assert threshold > 0
    assert (clean > threshold).mean() < 0.01
    if kind in ("co2", "mox"):  # the fixed 0.2 ppm sits inside these sensors' clean-air noise
        assert (clean > 0.2).mean() > 0.3


def test_baselines_take_the_sensor_threshold_under_robot_sensing_only(tiny_field: Path) -> None:
    from quadgsl.search.policies import BaselineBatchPolicy

    maps = load_maps(str(tiny_field))
    for sensing, want in (("ideal", 0.2), ("robot", detection_threshold("pid"))):
        env = GridEnv([maps], 2, np.random.default_rng(0), EnvConfig(sensing=sensing))
        env.reset()
        pol = BaselineBatchPolicy("surge-cast")
        pol.reset(env, np.arange(2))
        assert pol.agents[0].p.threshold == pytest.approx(want)


def test_robot_sensing_state_round_trips(tiny_field: Path) -> None:
    maps = load_maps(str(tiny_field), z=enose_height())
    env = GridEnv([maps], 8, np.random.default_rng(2))
    env.reset()
    acts = np.zeros(8, dtype=np.int64)
    env.step(acts)
    state, rng_state = env.get_state(), env.rng.bit_generator.state
    a = env.step(acts)[0]
    other = GridEnv([maps], 8, np.random.default_rng(99))
    other.set_state(state)
    other.rng.bit_generator.state = rng_state
    b = other.step(acts)[0]
    assert a is not None and b is not None and a.tobytes() != b"" and np.array_equal(a, b)


def test_sensing_modes_and_stored_configs() -> None:
    with pytest.raises(QuadgslError, match="unknown sensing mode 'noisy'"):
        EnvConfig(sensing="noisy")
    with pytest.raises(QuadgslError, match="gas sensor"):
        EnvConfig(gas_sensor="nose")
    assert EnvConfig().sensing == "robot"
    # a config stored before sensing existed (the shipped checkpoint's) was ideal
    stored = EnvConfig().to_dict()
    del stored["sensing"]
    assert EnvConfig.from_dict(stored).sensing == "ideal"
    assert EnvConfig.from_dict(EnvConfig().to_dict()).sensing == "robot"


class _Trained:
    def __init__(self, sensing: str) -> None:
        self.env_cfg = EnvConfig(sensing=sensing)


def test_one_sensing_mode_per_run() -> None:
    baseline = object()  # no checkpoint
    assert resolve_sensing(None, {"surge-cast": baseline}) == "robot"
    assert resolve_sensing(None, {"dqn": _Trained("ideal"), "gradient": baseline}) == "ideal"
    assert resolve_sensing("ideal", {"gradient": baseline}) == "ideal"
    with pytest.raises(QuadgslError, match="trained with ideal sensing, asked --sensing robot"):
        resolve_sensing("robot", {"dqn": _Trained("ideal")})
    with pytest.raises(QuadgslError, match="different sensing modes"):
        resolve_sensing(None, {"a": _Trained("ideal"), "b": _Trained("robot")})
    with pytest.raises(QuadgslError, match="unknown sensing mode"):
        resolve_sensing("smell", {})


def test_cli_refuses_a_sensing_mismatch_and_an_unknown_mode(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    base = ["eval", "--scenarios", "synthetic:empty", "--trials", "1", "--no-progress"]
    assert main([*base, "--policy", "dqn", "--sensing", "robot"]) == 2
    assert "trained with ideal sensing" in capsys.readouterr().err
    assert main([*base, "--policy", "gradient", "--sensing", "nose"]) == 2
    assert "unknown sensing mode 'nose'" in capsys.readouterr().err
    out = tmp_path / "c"
    args = ["campaign", "--scenarios", "lab", "--policy", "dqn", "--mode", "grid"]
    assert main([*args, "--sensing", "robot", "--out", str(out)]) == 2
    assert "trained with ideal sensing" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("draw", ["mean", "samples"])
@pytest.mark.parametrize("kind", ["pid", "co2", "mox"])
def test_noise_gain_scales_the_spread_of_the_readings(kind: str, draw: str) -> None:
    """A noise factor of 3 triples the spread of the readings around the same mean level (far
    from any clamp), and a factor of 1 gives the very draws of the nominal sensor."""
    n = 4000
    spreads = []
    for gain in (1.0, 3.0):
        sens = GridSensors([kind], n, MOVE_S, WINDOW_S, np.random.default_rng(4), draw=draw)
        sens.noise_range = (gain, gain)
        sens.noise_gain[:] = gain
        idx, maps = np.arange(n), np.zeros(n, dtype=np.int64)
        c = np.full(n, 50.0 if kind != "co2" else 2000.0)
        w = np.tile(np.array([0.8, 0.0], dtype=np.float32), (n, 1))
        sens.sense(idx, maps, c, w, None)
        gas, wind = sens.sense(idx, maps, c, w, np.zeros(n, dtype=np.int64))
        spreads.append((gas.std(), wind[:, 1].std()))
        if gain == 1.0:
            plain = GridSensors([kind], n, MOVE_S, WINDOW_S, np.random.default_rng(4), draw=draw)
            plain.sense(idx, maps, c, w, None)
            g0, w0 = plain.sense(idx, maps, c, w, np.zeros(n, dtype=np.int64))
            assert np.array_equal(g0, gas) and np.array_equal(w0, wind)
    (g1, w1), (g3, w3) = spreads
    assert g3 / g1 == pytest.approx(3.0, rel=0.15)
    assert w3 / w1 == pytest.approx(3.0, rel=0.15)


def test_noise_gain_is_drawn_per_episode_only_when_asked(tiny_field: Path) -> None:
    maps = load_maps(str(tiny_field), z=enose_height())
    env = GridEnv([maps], 32, np.random.default_rng(2))
    env.reset()
    assert env.sensors is not None and (env.sensors.noise_gain == 1).all()
    assert "noise_gain" not in env.get_state()
    env.sensors.noise_range = (0.5, 2.0)
    env.reset()
    g = env.sensors.noise_gain.copy()
    assert 0.5 <= g.min() < g.max() <= 2.0
    state = env.get_state()
    other = GridEnv([maps], 32, np.random.default_rng(9))
    assert other.sensors is not None
    other.sensors.noise_range = (0.5, 2.0)
    other.set_state(state)
    assert np.array_equal(other.sensors.noise_gain, g)


def test_noise_gain_needs_robot_sensing_and_a_sane_range(tiny_field: Path, tmp_path) -> None:
    from quadgsl.search.dqn import DQNConfig, train

    with pytest.raises(QuadgslError, match="--noise-gain"):
        DQNConfig(noise_gain=(2.0, 1.0))
    maps = load_maps(str(tiny_field))
    cfg = DQNConfig(total_steps=64, num_envs=8, learning_starts=32, noise_gain=(0.5, 2.0))
    with pytest.raises(QuadgslError, match="needs robot sensing"):
        train([maps], [], tmp_path / "r", cfg, env_cfg=EnvConfig(sensing="ideal"), progress=False)
    assert not (tmp_path / "r" / "policy.pt").exists()
