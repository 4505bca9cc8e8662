"""Height-aware air: layers, boundary layer, vertical wind, filaments at their own height, buoyancy,
and the format-3 field that stores it all."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.plume.air3d import (
    AirParams,
    boundary_factor,
    layer_masks,
    plan_layers,
    solve_layered,
)
from quadgsl.plume.buoyancy import buoyant_velocity
from quadgsl.plume.field import FieldParams, build_field, load_field
from quadgsl.plume.fieldfile import ARRAY_NAMES, FORMAT_VERSION
from quadgsl.plume.filaments import FilamentModel, SimParams, obstacle_height_map
from quadgsl.plume.wind import solve_for_scenario
from quadgsl.scenario import Scenario, parse_scenario

#: A 4 m x 2 m room, the whole west wall blowing east, one 0.3 m block under a source at 0.6 m.
LOW_BLOCK = """
name = "lowblock"
size = [4.0, 2.0]
height = 2.0
duration_s = 12.0
seed = 5
[inlet]
side = "west"
[outlet]
side = "east"
[wind]
speed = 0.5
fluctuation = 0.05
[source]
x = 1.5
y = 1.0
z = 0.6
release_rate = 20.0
[filaments]
noise = 0.0
[[obstacles]]
cx = 1.5
cy = 1.0
sx = 1.0
sy = 1.0
sz = 0.3
[starts]
a = [3.5, 1.0]
"""

OPEN = LOW_BLOCK.replace('name = "lowblock"', 'name = "openroom"').split("[[obstacles]]")[0]


@pytest.fixture(scope="module")
def low_block() -> Scenario:
    return parse_scenario(LOW_BLOCK, "lowblock.toml")


@pytest.fixture(scope="module")
def layered(low_block: Scenario):  # type: ignore[no-untyped-def]
    hmap = obstacle_height_map(low_block, 0.05)
    return solve_layered(low_block, hmap, 0.05, resolution=0.1, progress=False)


@pytest.fixture(scope="module")
def field3(tmp_path_factory: pytest.TempPathFactory, low_block: Scenario) -> Path:
    out = tmp_path_factory.mktemp("air3d") / "lowblock.npz"
    build_field(low_block, out, progress=False, params=FieldParams(wind_store_cell=0.25))
    return out


def test_layers_follow_the_obstacle_tops() -> None:
    hmap = np.zeros((20, 20))
    hmap[2:5, 2:5] = 0.3
    hmap[8:10, 8:10] = 0.4  # within the merge distance of 0.3: the same boundary
    hmap[12:15, 3:6] = 1.2
    layers = plan_layers(hmap, 3.0, AirParams(merge=0.25))
    assert [la.cut for la in layers] == [0.0, 0.4, 1.2]
    assert [(la.z_lo, la.z_hi) for la in layers] == [(0.0, 0.4), (0.4, 1.2), (1.2, 3.0)]
    assert all(la.z_lo <= la.z < la.z_hi for la in layers)
    # the last band is above every top, so unobstructed
    assert not (hmap > layers[-1].cut).any()
    assert len(plan_layers(hmap, 3.0, AirParams(merge=0.0, max_layers=2))) == 2
    assert len(plan_layers(np.zeros((4, 4)), 3.0)) == 1


def test_layer_masks_hold_the_obstacles_present_at_each_height(low_block: Scenario) -> None:
    layers = plan_layers(obstacle_height_map(low_block, 0.05), low_block.height)
    masks = layer_masks(low_block, layers, [0.1] * len(layers))
    assert masks[0].sum() == 100  # the 1 m x 1 m block in 0.1 m cells
    assert not masks[-1].any()


def test_boundary_layer_ratio_and_open_flow_speeds(low_block: Scenario) -> None:
    f = boundary_factor([0.1, 0.3, 1.0, 1.5], 3.0)
    assert f[2] >= 1.2 * f[0]
    assert np.all(np.diff(f) > 0)
    with pytest.raises(QuadgslError, match="roughness"):
        AirParams(roughness=0.0)
    sc = parse_scenario(OPEN, "openroom.toml")
    wind = solve_layered(sc, obstacle_height_map(sc, 0.05), 0.05, resolution=0.1, progress=False)
    pts = np.array([[2.0, 1.0, z] for z in (0.1, 1.0)])
    s01, s10 = np.linalg.norm(wind.sample(pts, 10.0), axis=1)
    assert s10 >= 1.2 * s01
    assert np.abs(wind.sample(pts, 10.0)[:, 2]).max() < 1e-9  # no obstacle, no vertical wind


def test_wind_above_a_low_block_is_the_open_flow(layered, low_block: Scenario) -> None:  # type: ignore[no-untyped-def]
    over = layered.sample([[1.5, 1.0, 0.6]], 10.0)[0]
    inside = layered.sample([[1.5, 1.0, 0.2]], 10.0)[0]
    assert over[0] > 0.2
    assert np.all(inside == 0.0)
    # the flat 2-D air masks the block at every height
    flat = solve_for_scenario(low_block, resolution=0.1, progress=False)
    assert flat.sample([[1.5, 1.0, 0.6]], 10.0)[0, 0] == 0.0
    # upwash on the windward face, downwash in the lee
    w_up = layered.sample([[0.85, 1.0, 0.35]], 10.0)[0, 2]
    w_down = layered.sample([[2.15, 1.0, 0.35]], 10.0)[0, 2]
    assert w_up > 0 > w_down


def test_gas_released_above_a_low_block_moves_with_the_wind_above_it(
    layered,
    low_block: Scenario,  # type: ignore[no-untyped-def]
) -> None:
    def drift(wind: object) -> float:
        model = FilamentModel(low_block, wind, np.random.default_rng(0), SimParams())  # type: ignore[arg-type]
        model.releasing = False
        model.add_filaments(np.tile([1.5, 1.0, 0.6], (50, 1)))
        for _ in range(20):  # 2 s
            model.step()
        return float(model.state.pos[:, 0].mean() - 1.5)

    u_over = float(layered.sample([[1.5, 1.0, 0.6]], 1.0)[0, 0])
    d = drift(layered)
    assert d > 0.6 * u_over * 2.0
    flat = solve_for_scenario(low_block, resolution=0.1, progress=False)
    assert drift(flat) < 0.05  # the 2-D air holds it still above the block


def test_field_format_3_round_trip_and_z_variation(field3: Path) -> None:
    f = load_field(field3)
    assert f.meta["version"] == FORMAT_VERSION == 3
    with np.load(field3) as z:
        arrays = {k: z[k] for k in z.files if k != "meta"}
    assert set(arrays) == set(ARRAY_NAMES)
    nt, nzw, my, mx = arrays["wind_u"].shape
    assert arrays["wind_w"].shape == arrays["wind_v"].shape == (nt, nzw, my, mx)
    np.testing.assert_allclose(arrays["wind_x"], (np.arange(mx) + 0.5) * 0.25, atol=1e-6)
    np.testing.assert_allclose(arrays["conc_y"], (np.arange(f._conc.shape[2]) + 0.5) * 0.25)
    assert float(arrays["wind_z"][-1]) >= 1.5 and float(arrays["conc_z"][-1]) >= 1.5
    grids = f.meta["grids"]
    assert grids["wind_store_cell"] == 0.25 and grids["wind_solver_cell"] == 0.1
    assert len(f.meta["air"]["layers"]) == 2
    # a save of the loaded arrays reads back the same
    from quadgsl.plume.field import save_field

    out = field3.with_name("copy.npz")
    save_field(out, arrays, f.meta)
    g = load_field(out)
    pts = np.array([[3.0, 1.0, z] for z in (0.1, 0.3, 0.6, 1.0, 1.5)])
    np.testing.assert_array_equal(g.wind(pts, 5.0), f.wind(pts, 5.0))
    # upwind of the block the speed rises with height at every level up to 1.5 m; in its lee
    # every level differs too
    up = np.array([[0.4, 1.0, z] for z in (0.1, 0.3, 0.6, 1.0, 1.5)])
    speed = np.linalg.norm(f.wind(up, 8.0), axis=1)
    assert np.all(np.diff(speed) > 0), speed
    assert f.wind(up, 8.0)[0, 2] > 0  # upwash ahead of the block
    lee = np.linalg.norm(f.wind(pts, 8.0), axis=1)
    assert len(set(np.round(lee, 6))) == 5, lee
    # concentration varies with z at a point downwind of the source
    c = f.concentration(np.array([[2.5, 1.0, z] for z in (0.1, 0.3, 0.6, 1.0, 1.5)]), 10.0)
    assert len(set(np.round(c, 6))) == 5, c
    # the sampler is trilinear: halfway between two stored levels is the mean of the levels
    mid = f.wind([[3.125, 1.125, 0.8]], 5.0)[0]
    lo, hi = f.wind([[3.125, 1.125, 0.6]], 5.0)[0], f.wind([[3.125, 1.125, 1.0]], 5.0)[0]
    np.testing.assert_allclose(mid, 0.5 * (lo + hi), atol=1e-6)
    # one height of the navigation grid still works
    gs = f.grid_series(0.5, z=1.0)
    assert gs.concentration.shape == (len(f.times), 4, 8) and gs.z == 1.0
    assert f.concentration_map(5.0, 0.5, z=0.3).shape == (4, 8)


def test_levels_stop_below_a_low_ceiling(low_block: Scenario, tmp_path: Path) -> None:
    sc = dataclasses.replace(low_block, height=1.2)
    f = build_field(sc, tmp_path / "low.npz", progress=False, params=FieldParams(conc_cell=0.5))
    assert f.zs.max() < 1.2 and f.wind_zs.max() < 1.2


def test_buoyancy_magnitudes_and_a_pure_co2_release_slumps(low_block: Scenario) -> None:
    s0 = np.array([0.1])
    assert abs(buoyant_velocity(s0, 10e-6, 0.1, 1.0378)[0]) < 1e-3  # ethanol at 10 ppm
    assert abs(buoyant_velocity(s0, 400e-6, 0.1, 1.52)[0]) < 0.02  # the lab's CO2
    assert buoyant_velocity(s0, 1.0, 0.1, 1.52)[0] < -0.5  # pure CO2 sinks
    assert buoyant_velocity(s0, 1.0, 0.1, 0.138)[0] > 0.5  # pure helium rises
    open_sc = dataclasses.replace(
        parse_scenario(OPEN, "openroom.toml"),
        source=dataclasses.replace(low_block.source, gas="co2", z=0.5),
    )
    wind = solve_for_scenario(open_sc, resolution=0.2, progress=False)

    def mean_z(fraction: float) -> float:
        model = FilamentModel(
            open_sc, wind, np.random.default_rng(1), SimParams(source_fraction=fraction)
        )
        model.run(3.0)
        return float(model.state.pos[:, 2].mean())

    assert mean_z(1.0) < 0.15  # the dense cloud slumps to the floor near the source
    assert mean_z(0.0) > 0.45  # the dilute filaments stay at the release height
    with pytest.raises(QuadgslError, match="source_fraction"):
        SimParams(source_fraction=1.5)
