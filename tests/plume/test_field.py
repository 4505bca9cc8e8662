import dataclasses
import json
import zipfile

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.plume.field import FieldParams, build_field, load_field, save_field
from quadgsl.plume.filaments import SimParams, inlet_outlet_uniform_wind
from quadgsl.plume.wind import WindParams
from quadgsl.scenario import Box, load_scenario, parse_scenario

TINY = """
size = [6.0, 3.0]
height = 2.0
duration_s = 30.0
seed = 3
[inlet]
side = "west"
[outlet]
side = "east"
[wind]
speed = 0.5
[source]
x = 1.5
y = 1.5
z = 0.3
release_rate = 20.0
"""


@pytest.fixture(scope="module")
def empty15():
    return load_field("empty15")


def mean_map(field, cell=0.25):
    gs = field.grid_series(cell)
    return gs.concentration[gs.times >= field.steady_from_s].mean(axis=0)


def test_shipped_fields_exist_for_shipped_scenarios_and_fit_the_budget():
    from quadgsl import FIELDS, SCENARIOS

    names = sorted(p.stem for p in SCENARIOS.glob("*.toml"))
    assert {"empty15", "lab"} <= set(names)
    # the benchmark suites' own maps have no shipped field: load_maps builds and caches them
    on_demand = ("paper15", "wide_test_", "large_test_", "gaden_test_")
    names = [n for n in names if not n.startswith(on_demand)]
    total = 0
    for name in names:
        path = FIELDS / f"{name}.npz"
        assert path.is_file(), name
        total += path.stat().st_size
        meta = load_field(path).meta
        # built with the layered flow solver, its floor layer at <= 0.1 m, from the scenario
        # file as shipped
        assert (
            meta["wind_model"].startswith("quadgsl.plume.air3d")
            and meta["grids"]["wind_solver_cell"] <= 0.1
        )
        assert meta["scenario_toml"] == load_scenario(name).to_toml()
    assert total <= 30e6


def test_field_carries_its_scenario(empty15):
    assert empty15.scenario == dataclasses.replace(load_scenario("empty15"), path=None)
    np.testing.assert_allclose(empty15.source, [4.25, 7.25, 0.3])
    assert empty15.times[0] == 0.0 and empty15.times[-1] == empty15.duration_s


def test_time_averaged_plume_follows_the_wind_and_decays(empty15):
    m = mean_map(empty15)
    cell = 0.25
    ys = (np.arange(m.shape[0]) + 0.5) * cell
    mean_v_over_u = empty15.mean_wind()[1] / empty15.mean_wind()[0]
    sx, sy = empty15.source[:2]
    peaks = []
    for x in (6.0, 9.0, 12.0):
        col = m[:, int(x / cell)]
        centroid = (col * ys).sum() / col.sum()
        # the centreline follows the mean wind direction from the source (within one nav cell)
        assert abs(centroid - (sy + mean_v_over_u * (x - sx))) < 0.5
        peaks.append(col.max())
    assert peaks[0] > peaks[1] > peaks[2] > 0
    upwind = m[:, : int((sx - 1.0) / cell)]
    assert upwind.max() < 1e-3 * m.max()


def test_obstacle_casts_a_shadow():
    sc = parse_scenario(TINY)
    p = FieldParams(wind_cell=0.1, steady_from_s=10.0)
    open_ = build_field(sc, params=p, progress=False)
    boxed = build_field(
        dataclasses.replace(sc, obstacles=(Box(3.0, 1.5, 0.6, 0.6, 1.0),)), params=p, progress=False
    )
    lee = np.array([[3.6, 1.5, 0.3]])
    times = open_.times[open_.times >= 10.0]
    c_open = np.mean([open_.concentration(lee, t)[0] for t in times])
    c_boxed = np.mean([boxed.concentration(lee, t)[0] for t in times])
    assert c_boxed < 0.6 * c_open
    assert boxed.concentration(np.array([[3.0, 1.5, 0.3]]), 20.0)[0] == 0.0  # inside the box


def test_sampling_interpolates_grid_and_time(empty15):
    f = empty15
    cell = f.conc_cell
    # at a stored node and frame the sample is the stored value
    ix, iy = 30, 29
    p = np.array([[(ix + 0.5) * cell, (iy + 0.5) * cell, float(f.zs[1])]])
    assert f.concentration(p, 100.0)[0] == pytest.approx(float(f._conc[100, 1, iy, ix]))
    # linear in time between frames, and per-point times work
    a, b = f.concentration(p, 100.0)[0], f.concentration(p, 101.0)[0]
    assert f.concentration(p, 100.25)[0] == pytest.approx(0.75 * a + 0.25 * b)
    assert f.concentration(np.vstack([p, p]), np.array([100.0, 101.0])) == pytest.approx([a, b])
    # maps are the point samples at the navigation cell centres; grid_series matches the maps
    cmap = f.concentration_map(100.0, cell=0.5)
    assert cmap.shape == (30, 30)
    assert cmap[14, 12] == pytest.approx(
        f.concentration(np.array([[6.25, 7.25, f.source[2]]]), 100.0)[0]
    )
    gs = f.grid_series(0.5)
    k = int(np.searchsorted(gs.times, 100.0))
    np.testing.assert_allclose(gs.concentration[k], cmap, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(gs.wind[k], f.wind_map(100.0, 0.5), rtol=1e-5, atol=1e-6)
    assert f.wind(p, 100.0).shape == (1, 3)
    fil = f.filaments(100.0)
    assert fil.ndim == 2 and fil.shape[1] == 4 and len(fil) > 0


def test_long_episodes_loop_the_stationary_part(empty15):
    f = empty15
    p = np.array([[8.0, 7.25, 0.3]])
    period = f.duration_s - f.steady_from_s
    t = f.steady_from_s + 37.0
    assert f.concentration(p, t + 3 * period)[0] == pytest.approx(f.concentration(p, t)[0])
    assert f.concentration(p, -5.0)[0] == f.concentration(p, 0.0)[0]
    gs = f.grid_series(0.5)
    assert gs.index(t + period) == gs.index(t)


def test_builds_are_deterministic(tiny_scenario, tiny_field, tmp_path):
    sc = load_scenario(tiny_scenario)
    again = tmp_path / "again.npz"
    wind = inlet_outlet_uniform_wind(sc)
    build_field(sc, again, seed=3, wind=wind, progress=False, wind_model="uniform")  # as tiny_field
    a, b = load_field(tiny_field), load_field(again)
    assert a.meta["sha256"] == b.meta["sha256"]
    other = build_field(sc, None, seed=99, wind=inlet_outlet_uniform_wind(sc), progress=False)
    assert other.meta["sha256"] != a.meta["sha256"]


def _rewrite(src, dst, mutate):
    with np.load(src, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    mutate(arrays)
    with open(dst, "wb") as fh:
        np.savez_compressed(fh, **arrays)


def test_tampered_field_fails_checksum(tiny_field, tmp_path):
    bad = tmp_path / "bad.npz"

    def bump(arrays):
        arrays["conc"] = arrays["conc"].copy()
        arrays["conc"].flat[123] += np.float16(1.0)

    _rewrite(tiny_field, bad, bump)
    with pytest.raises(QuadgslError, match=r"bad\.npz.*checksum"):
        load_field(bad)


def test_truncated_or_foreign_files_fail_clearly(tiny_field, tmp_path):
    data = tiny_field.read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(QuadgslError, match=r"cut\.npz"):
        load_field(cut)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip at all")
    with pytest.raises(QuadgslError, match=r"junk\.npz"):
        load_field(junk)
    other = tmp_path / "other.npz"
    np.savez(other, x=np.zeros(3))
    with pytest.raises(QuadgslError, match="not a quadgsl field"):
        load_field(other)

    def newer(arrays):
        meta = json.loads(arrays["meta"].tobytes())
        meta["version"] = 99
        arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)

    future = tmp_path / "future.npz"
    _rewrite(tiny_field, future, newer)
    with pytest.raises(QuadgslError, match="version 99"):
        load_field(future)


def test_failed_write_leaves_nothing(tmp_path, tiny_field, monkeypatch):
    from quadgsl.plume import fieldfile

    f = load_field(tiny_field)
    arrays = dict(np.load(tiny_field))
    arrays.pop("meta")
    target = tmp_path / "out.npz"
    with pytest.raises(QuadgslError):  # invalid content: refused before any file is opened
        save_field(target, {"conc": np.zeros(1)}, f.meta)
    assert list(tmp_path.iterdir()) == []

    def half_write(fh, **named):  # the disk fills up halfway through the write
        fh.write(b"PK\x03\x04 half a zip")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(fieldfile.np, "savez_compressed", half_write)
    with pytest.raises(OSError, match="No space"):
        save_field(target, arrays, f.meta)
    assert not target.exists() and list(tmp_path.iterdir()) == []
    assert zipfile.is_zipfile(tiny_field)


def test_unknown_field_name_lists_shipped():
    with pytest.raises(QuadgslError, match="empty15"):
        load_field("nope_not_a_field")


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: FieldParams(conc_cell=0.0), "conc_cell"),
        (lambda: FieldParams(z_levels=(0.3, 0.1)), "z_levels"),
        (lambda: FieldParams(steady_from_s=-1.0), "steady_from_s"),
        (lambda: SimParams(los_step=0.0), "los_step"),
        (lambda: WindParams(max_dt=0.0), "max_dt"),
        (lambda: WindParams(signal_periods=(5.0, 1.0)), "signal_periods"),
    ],
)
def test_bad_build_parameters_are_user_errors(make, match):
    with pytest.raises(QuadgslError, match=match):
        make()
