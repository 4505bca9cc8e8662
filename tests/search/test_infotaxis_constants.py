"""Infotaxis's plume model from the scenario and the sensor: the mapping of the filament
parameters, the release rate and the wind, and who gets it (grid baselines under robot
sensing, mission baselines with ``MissionConfig.sensing``)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.scenario import FilamentParams
from quadgsl.search import infotaxis_model as IM
from quadgsl.search.baselines import BaselineParams
from quadgsl.search.env import EnvConfig, GridEnv
from quadgsl.search.maps import load_maps
from quadgsl.search.sensing import detection_threshold, enose_height, sensed_params
from quadgsl.search.synthetic import SyntheticField, SyntheticScenario
from quadgsl.sim import mission as M

MOVE_S = (2.5, 2.5 * math.sqrt(2))


def test_the_constants_follow_the_filament_model_the_wind_and_the_threshold(
    tiny_field: Path,
) -> None:
    maps = load_maps(str(tiny_field))
    fp = FilamentParams(ppm_center=10.0, sigma0=0.1, gamma=1e-3, noise=0.02, dt=0.1)
    pc = IM.plume_constants(maps, 0.02, fp)
    first, _ = maps.loop_frames
    mean = maps.wind[first:].astype(float).mean(axis=0)[~maps.occupancy]
    assert pc.wind_speed == pytest.approx(float(np.hypot(mean[:, 0], mean[:, 1]).mean()))
    assert pc.wind_speed > 0
    # the age at which 10 (σ0/σ)³ ppm falls to 0.02 ppm, the radius of a fresh filament above it
    assert pc.lifetime == pytest.approx(0.01 * (500 ** (2 / 3) - 1) / 1e-3)
    assert pc.sensor_radius == pytest.approx(0.1 * math.sqrt(2 * math.log(500)))
    # a higher threshold: shorter-lived, smaller filaments; one above their peak: the floors
    hi = IM.plume_constants(maps, 1.0, fp)
    assert hi.lifetime < pc.lifetime and hi.sensor_radius < pc.sensor_radius
    none = IM.plume_constants(maps, 50.0, fp)
    assert none.lifetime == 1.0 and none.sensor_radius == 0.05
    # D and the emission stay the BaselineParams constants
    p = pc.apply(BaselineParams())
    assert (p.diffusivity, p.emission) == (BaselineParams().diffusivity, BaselineParams().emission)
    assert (p.wind_speed, p.lifetime, p.sensor_radius) == (
        pc.wind_speed,
        pc.lifetime,
        pc.sensor_radius,
    )


def test_a_model_wind_speed_replaces_the_measured_one_in_the_hit_table() -> None:
    from quadgsl.search.baselines import Infotaxis

    tables = []
    for speed in (None, 2.0):
        agent = Infotaxis(BaselineParams(wind_speed=speed))
        agent.reset(np.zeros((9, 9), dtype=bool), np.random.default_rng(0))
        agent.wind_sum, agent.n_wind = np.array([0.5, 0.0]), 1
        tables.append(agent.hit_table())
    assert not np.allclose(tables[0], tables[1])


def test_unknown_map_names_take_the_scenario_defaults() -> None:
    assert IM.scenario_filaments("no_such_scenario_here") == FilamentParams()
    assert IM.scenario_filaments("lab").ppm_center == 400.0


def test_grid_infotaxis_gets_the_map_constants_under_robot_sensing_only(tiny_field: Path) -> None:
    from quadgsl.search.policies import BaselineBatchPolicy

    for sensing in ("ideal", "robot"):
        maps = load_maps(str(tiny_field), z=enose_height() if sensing == "robot" else None)
        env = GridEnv([maps], 2, np.random.default_rng(0), EnvConfig(sensing=sensing))
        env.reset()
        pol = BaselineBatchPolicy("infotaxis")
        pol.reset(env, np.arange(2))
        p = pol.agents[0].p
        if sensing == "ideal":
            assert p == BaselineParams()
            continue
        thr = detection_threshold("pid")
        want = IM.plume_constants(maps, thr).apply(BaselineParams())
        assert p == dataclasses.replace(want, threshold=thr, sample_s=2.5)
        assert sensed_params(BaselineParams(), "pid", MOVE_S, 0.75, maps) == p


TINY = SyntheticScenario(
    name="tiny_info",
    size=(6.0, 4.0),
    boxes=((3.0, 2.0, 0.5, 0.5, 0.0),),
    source_xyz=(5.0, 3.0, 0.3),
    starts={"a": (0.5, 0.5)},
)


@pytest.mark.parametrize("policy", ["infotaxis", "surge-cast"])
def test_mission_baselines_read_the_sensor_constants_unless_asked_ideal(policy: str) -> None:
    field = SyntheticField(TINY)
    robot = M.prepare_mission(TINY, policy, "a", M.MissionConfig(), field=field)
    ideal = M.prepare_mission(TINY, policy, "a", M.MissionConfig(sensing="ideal"), field=field)
    assert ideal.policy.baseline_params == BaselineParams()  # type: ignore[attr-defined]
    want = sensed_params(BaselineParams(), "pid", MOVE_S, 0.75, robot.maps)
    assert robot.policy.baseline_params == want  # type: ignore[attr-defined]
    assert want.threshold == pytest.approx(detection_threshold("pid"))


def test_mission_refuses_an_unknown_sensing_mode() -> None:
    with pytest.raises(QuadgslError, match=r"mission\.sensing"):
        M.prepare_mission(
            TINY, "random", "a", M.MissionConfig(sensing="perfect"), field=SyntheticField(TINY)
        )


def test_run_takes_a_sensing_choice(capsys: pytest.CaptureFixture[str]) -> None:
    from quadgsl.cli import main

    assert main(["run", "--scenario", "lab", "--start", "exp1", "--sensing", "perfect"]) != 0
    assert "invalid choice" in capsys.readouterr().err
