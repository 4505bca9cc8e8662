"""The end-to-end mission: the walking robot goes where the policy says, senses at its sensor sites,
and refuses bad input before it starts."""

from __future__ import annotations

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.search.synthetic import SyntheticField, SyntheticScenario
from quadgsl.sim import mission as M

#: A 3 m x 2 m map (6 x 4 cells) with one block; the source far west, the start east.
TINY = SyntheticScenario(
    name="tiny",
    size=(3.0, 2.0),
    boxes=((2.75, 1.75, 0.3, 0.3, 0.0),),
    source_xyz=(0.25, 1.75, 0.3),
    starts={"a": (2.25, 0.75)},
)
#: west, north, south-west, east: four neighbouring cells that never touch the source region.
SCRIPT = (4, 2, 5, 0)
EXPECTED_CELLS = [(1, 4), (1, 3), (2, 3), (1, 2), (1, 3)]


class Scripted:
    """A deployment-policy stand-in that plays fixed headings and remembers what it was given."""

    def __init__(self, headings):
        self.headings = list(headings)

    def reset(self, occupancy, cell=0.5, rng=None):
        self.i, self.seen = 0, []

    def act(self, position, t, concentration, wind):
        self.seen.append((tuple(position), t, concentration, tuple(wind)))
        a = self.headings[self.i]
        self.i += 1
        return a


class Spy:
    """A field that records where and when it is sampled."""

    def __init__(self, field):
        self.field = field
        self.gas_queries: list[tuple[float, np.ndarray]] = []
        self.wind_queries: list[tuple[float, np.ndarray]] = []

    def __getattr__(self, name):
        return getattr(self.field, name)

    def concentration(self, points, t):
        self.gas_queries.append((float(t), np.asarray(points, float).reshape(-1, 3).copy()))
        return self.field.concentration(points, t)

    def wind(self, points, t):
        self.wind_queries.append((float(t), np.asarray(points, float).reshape(-1, 3).copy()))
        return self.field.wind(points, t)


@pytest.fixture(scope="module")
def mission(tmp_path_factory):
    import os

    os.environ["QUADGSL_CACHE"] = str(tmp_path_factory.mktemp("cache"))
    field = SyntheticField(TINY)
    setup = M.prepare_mission(
        # log every control period so that sample times fall on logged trunk poses
        TINY,
        "random",
        "a",
        # the truth everywhere: arrivals are pinned to the true trunk position
        M.MissionConfig(max_steps=len(SCRIPT), rough_default=True, log_hz=100.0, state="ideal"),
        field=field,
    )
    spy = Spy(field)
    setup.field = spy
    setup.policy = Scripted(SCRIPT)
    result = M.run_mission(setup, seed=3)
    return setup, spy, result


def test_robot_walks_to_each_commanded_neighbour_cell_centre_without_falling(mission):
    setup, _, r = mission
    assert not r.fell
    assert r.reason == "max_steps" and r.steps == len(SCRIPT)
    assert [tuple(c) for c in r.cells] == EXPECTED_CELLS
    for c, t in zip(r.cells[1:], r.cell_t[1:]):
        k = int(np.argmin(np.abs(r.log_t - t)))
        centre = M.cell_centre(tuple(c), setup.cfg.cell)
        # arrival tolerance plus what the trunk moves in one log period at full speed
        slack = setup.cfg.arrive_tolerance + setup.cfg.speed / setup.cfg.log_hz
        assert np.hypot(*(r.log_xyz[k, :2] - centre)) <= slack
    # the rough ground was really under the feet: heights varied along the path
    assert np.ptp(r.log_xyz[:, 2]) > 0.005


def test_policy_gets_the_reading_recorded_for_each_cell(mission):
    setup, _, r = mission
    seen = setup.policy.seen
    assert len(seen) == len(SCRIPT)
    for k, (pos, _t, c, w) in enumerate(seen):
        assert np.allclose(pos, M.cell_centre(tuple(r.cells[k]), setup.cfg.cell))
        assert c == pytest.approx(r.cell_gas[k])
        assert np.allclose(w, r.cell_wind[k])


def test_gas_and_wind_are_sampled_at_the_sensor_sites(mission):
    from quadgsl.robot.world import build_world
    from quadgsl.terrain.spec import TerrainSpec

    setup, spy, r = mission
    w = build_world(TerrainSpec(), start=(3.0, 3.0, 0.0))  # yaw 0: world offsets = trunk offsets
    trunk = w.data.xpos[w.trunk_body_id]
    off_gas = w.data.site_xpos[w.site_id("enose")] - trunk
    off_wind = w.data.site_xpos[w.site_id("anemometer")] - trunk
    assert np.linalg.norm(off_gas - off_wind) > 0.1  # the two sites are far enough apart to tell
    launch = setup.cfg.launch_offset_s
    for queries, off in ((spy.gas_queries, off_gas), (spy.wind_queries, off_wind)):
        after = [(t - launch, p[0]) for t, p in queries if t - launch >= 0.0]
        assert len(after) > 20
        for t, p in after[::5]:
            k = int(np.argmin(np.abs(r.log_t - t)))
            # the site offset turned with the logged trunk attitude (same control period)
            assert np.linalg.norm(p - (r.log_xyz[k] + _rot(*r.log_rpy[k]) @ off)) < 0.005
    # the gas samples the mission stored are exactly those points
    assert len(r.sample_xyz) > 0
    stored = {tuple(np.round(p, 9)) for p in r.sample_xyz}
    queried = {tuple(np.round(p[0], 9)) for _, p in spy.gas_queries}
    assert stored <= queried


def _rot(roll, pitch, yaw):
    cr, sr, cp, sp, cy, sy = (
        np.cos(roll),
        np.sin(roll),
        np.cos(pitch),
        np.sin(pitch),
        np.cos(yaw),
        np.sin(yaw),
    )
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def test_field_time_starts_after_the_dispersion_offset_and_loops_the_stationary_part():
    assert M.field_time(0.0, 30.0, 60.0, 180.0) == 30.0
    assert M.field_time(100.0, 30.0, 60.0, 180.0) == 130.0
    assert M.field_time(150.0, 30.0, 60.0, 180.0) == pytest.approx(60.0)  # 180 → folds to 60
    assert M.field_time(175.0, 30.0, 60.0, 180.0) == pytest.approx(85.0)


def test_velocity_command_points_at_the_target_in_the_body_frame():
    cfg = M.MissionConfig()
    # robot facing north (yaw 90°), target due east: the body must move to its right (−y)
    v = M.velocity_command(np.array([1.0, 1.0]), np.pi / 2, np.array([2.0, 1.0]), np.pi / 2, cfg)
    assert v[0] == pytest.approx(0.0, abs=1e-9) and v[1] == pytest.approx(-cfg.speed)
    assert v[2] == pytest.approx(0.0)
    # a yaw error produces a bounded corrective yaw rate toward the reference ...
    v = M.velocity_command(np.zeros(2), 0.2, np.array([1.0, 0.0]), 0.0, cfg)
    assert -cfg.max_yaw_rate <= v[2] < 0 and v[0] > 0
    # ... and a large one stops the translation until the body has turned back
    v = M.velocity_command(np.zeros(2), 0.5, np.array([1.0, 0.0]), 0.0, cfg)
    assert v[0] == v[1] == 0.0 and v[2] == pytest.approx(-cfg.max_yaw_rate)
    # the gait's lateral limit scales the command without changing its direction
    v = M.velocity_command(np.zeros(2), 0.0, np.array([1.0, 1.0]), 0.0, cfg, limits=(0.35, 0.05))
    assert abs(v[1]) == pytest.approx(0.05) and v[0] == pytest.approx(v[1])
    # a diagonal shares the speed budget between the axes
    v = M.velocity_command(np.zeros(2), 0.0, np.array([1.0, 1.0]), 0.0, cfg)
    assert abs(v[0]) + abs(v[1]) == pytest.approx(cfg.max_l1_speed)


@pytest.mark.parametrize(
    "start, words",
    [
        ("2.75,1.75", "obstacle"),  # the block's cell
        ("3.5,1.0", "outside"),
        ("-0.2,1.0", "outside"),
        ("nowhere", "named start"),
    ],
)
def test_bad_start_raises_before_the_run(start, words, monkeypatch):
    def no_physics(*a, **k):  # pragma: no cover - must not be reached
        raise AssertionError("the run started")

    monkeypatch.setattr(M, "run_mission", no_physics)
    with pytest.raises(QuadgslError, match=words):
        M.prepare_mission(TINY, "random", start, M.MissionConfig(), field=SyntheticField(TINY))


def test_policy_for_another_window_size_is_refused(tmp_path):
    torch = pytest.importorskip("torch")
    from quadgsl.search.dqn import policy_payload, save_torch
    from quadgsl.search.env import EnvConfig
    from quadgsl.search.network import DuelingQNet, NetConfig
    from quadgsl.search.obs import ObsConfig

    torch.manual_seed(0)
    ck = tmp_path / "w21.pt"
    save_torch(
        policy_payload(DuelingQNet(NetConfig(window=21)), ObsConfig(window=21), EnvConfig()), ck
    )
    with pytest.raises(QuadgslError, match="window"):
        M.prepare_mission(
            TINY, f"dqn:{ck}", "a", M.MissionConfig(window=31), field=SyntheticField(TINY)
        )


def test_scenario_without_field_is_a_one_line_cli_error(lab_scenario, tmp_path, capsys):
    from quadgsl.cli import main
    from quadgsl.scenario import save_scenario

    scen = lab_scenario
    path = tmp_path / "nofield.toml"
    save_scenario(scen, path)
    assert main(["run", "--scenario", str(path), "--policy", "random", "--start", "exp1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "field" in err[0]


def test_path_length_ignores_sway_but_not_progress():
    t = np.arange(0, 10, 0.05)
    xy = np.column_stack([0.2 * t, 0.02 * np.sin(2 * np.pi * t / 0.6)])  # 2 cm sway, 0.6 s period
    assert M.path_length(xy, 1) > 2.1  # raw: the sway adds > 5 %
    assert M.path_length(xy, 12) == pytest.approx(2.0, rel=0.01)


def test_video_shows_the_plume_filaments(tmp_path, tmp_cache):
    """The mission video draws the field's filaments: a frame holds the plume's green points."""
    from quadgsl.sim.render import ffmpeg_ready

    class WithFilaments(SyntheticField):
        def filaments(self, t):
            rng = np.random.default_rng(0)  # a small cloud in front of the start, 0.3 m up
            pts = np.column_stack(
                [rng.uniform(1.5, 2.5, 60), rng.uniform(0.9, 1.6, 60), np.full(60, 0.3)]
            )
            return np.column_stack([pts, np.full(60, 0.1)])

    setup = M.prepare_mission(
        TINY, "random", "a", M.MissionConfig(max_steps=1), field=WithFilaments(TINY)
    )
    setup.policy = Scripted((4,))
    out = tmp_path / "m.mp4"
    r = M.run_mission(setup, seed=0, video=out)
    assert out.exists() and r.steps == 1
    ffmpeg_ready()
    import mediapy

    frames = mediapy.read_video(out)
    expected = (r.sim_seconds / setup.cfg.video_speedup) * setup.cfg.video_fps
    assert abs(len(frames) - expected) <= 2
    f = frames[len(frames) // 2].astype(int)
    green = (f[..., 1] > 180) & (f[..., 0] < 140) & (f[..., 2] < 140)
    assert green.sum() > 50  # the filament points are in view


def test_cli_refuses_a_checkpoint_whose_network_window_differs_before_running(tmp_path, capsys):
    pytest.importorskip("torch")
    from quadgsl.cli import main
    from quadgsl.search.dqn import policy_payload, save_torch
    from quadgsl.search.env import EnvConfig
    from quadgsl.search.network import DuelingQNet, NetConfig
    from quadgsl.search.obs import ObsConfig

    ck = tmp_path / "mismatch.pt"
    save_torch(
        policy_payload(DuelingQNet(NetConfig(window=21)), ObsConfig(window=31), EnvConfig()), ck
    )
    assert main(["run", "--scenario", "lab", "--policy", f"dqn:{ck}", "--start", "exp1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "window" in err[0]


def _tiny_setup(cfg: M.MissionConfig) -> M.MissionSetup:
    return M.prepare_mission(TINY, "random", "a", cfg, field=SyntheticField(TINY))


def test_mission_driven_from_outside_replays_run_mission_exactly(mission):
    """``Mission.step`` with the scripted headings gives the result ``run_mission`` gave."""
    setup0, _, r = mission
    m = M.Mission(_tiny_setup(setup0.cfg))
    obs, info = m.reset(seed=3)
    assert obs.cell == EXPECTED_CELLS[0] and info["reason"] == "" and not m.done
    assert np.allclose(obs.position, M.cell_centre(EXPECTED_CELLS[0], setup0.cfg.cell))
    assert info["action_mask"].shape == (8,) and info["action_mask"].dtype == bool
    for k, a in enumerate(SCRIPT):
        assert info["action_mask"][a] and not m.done
        obs, reward, terminated, truncated, info = m.step(a)
        assert reward is None and obs.cell == EXPECTED_CELLS[k + 1]
        assert obs.concentration == r.cell_gas[k + 1] and obs.t == r.cell_t[k + 1]
    assert truncated and not terminated and info["reason"] == "max_steps" and m.done
    assert info["visits"] == 2  # (1, 3) was reached twice
    res = m.result()
    assert res.reason == r.reason and res.steps == r.steps and res.policy == "external"
    for name in M.MissionResult.ARRAYS:
        np.testing.assert_array_equal(getattr(res, name), getattr(r, name))
    assert res.path_length_m == r.path_length_m
    with pytest.raises(QuadgslError, match="ended"):
        m.step(0)


def test_mission_heading_into_an_obstacle_ends_it_as_a_collision():
    cfg = M.MissionConfig(nav_grid="dilate")
    m = M.Mission(_tiny_setup(cfg), reward=lambda info: -float(info["collision"]))
    _, info = m.reset(seed=0)
    blocked = np.flatnonzero(~info["action_mask"])
    assert 2 in blocked  # north of the start: the block dilated by the footprint
    for bad in (8, -1, 1.0, True):
        with pytest.raises(QuadgslError, match="heading"):
            m.step(bad)
    obs, reward, terminated, truncated, info = m.step(2)
    assert terminated and not truncated and info["reason"] == "collision" and reward == -1.0
    assert obs.cell == EXPECTED_CELLS[0] and info["steps"] == 1
    res = m.result()
    assert res.collision and res.steps == 1 and len(res.cells) == 1
    with pytest.raises(QuadgslError, match="no policy"):
        m.policy_heading()
