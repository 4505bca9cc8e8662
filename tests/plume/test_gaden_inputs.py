"""GADEN and CFD inputs: bad cell sizes and wind values are one clear error each, every GADEN gas
type imports, `fields build --wind-csv` builds in a CFD wind and checks it against the obstacles."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.plume.cfd_wind import OBSTACLE_FLUX_WARN, CsvSpec, build_wind
from quadgsl.plume.gaden import GadenImportParams, import_gaden
from quadgsl.plume.gaden_config import read_simulation
from quadgsl.plume.gaden_synth import LAYOUTS, write_gaden_folder
from quadgsl.plume.openfoam import read_csv_frame, write_openfoam_csv
from quadgsl.scenario import Box, load_scenario
from quadgsl.scenario.gases import GAS_TABLE

NO_FIELD = GadenImportParams(build_fields=False)


@pytest.mark.parametrize("cell", ["-1", "0", ".nan", "abc", "1e9"])
def test_bad_gaden_cell_size_is_one_clear_error(tmp_path, cell):
    sd = write_gaden_folder(tmp_path, "maze", LAYOUTS["maze"](), cell_size=cell)
    with pytest.raises(QuadgslError, match=r"preproc_params.yaml: cell_size: "):
        import_gaden(sd, "sim1", tmp_path / "o", NO_FIELD, progress=False)


def test_gaden_cell_size_is_the_default_resolution(tmp_path):
    sd = write_gaden_folder(tmp_path, "maze", LAYOUTS["maze"](), cell_size="0.2")
    res = import_gaden(sd, "sim1", tmp_path / "o", NO_FIELD, progress=False)
    assert res["cell"] == pytest.approx(0.2)


@pytest.mark.parametrize(
    ("value", "what"), [(1e30, "velocity above the limit"), (np.nan, "non-finite")]
)
def test_wind_csv_with_absurd_or_nan_values_is_one_clear_error(tmp_path, value, what):
    sd = write_gaden_folder(tmp_path, "rooms", LAYOUTS["rooms"]())
    f = sd / "wind_simulations" / "wind" / "wind_at_cell_centers_1.csv"
    fr = read_csv_frame(f)
    vel = fr.velocity.copy()
    vel[7, 1] = value
    write_openfoam_csv(f, fr.points, vel)
    with pytest.raises(QuadgslError, match=rf"_1.csv: row 8, column U:1: {what}"):
        import_gaden(sd, "sim1", tmp_path / "o", NO_FIELD, progress=False)


@pytest.mark.parametrize("gid", sorted(g.gaden_id for g in GAS_TABLE.values()))
def test_every_gaden_gas_type_imports(tmp_path, gid):
    sd = write_gaden_folder(tmp_path, "maze", LAYOUTS["maze"](), gas_type=str(gid))
    sim = read_simulation(sd, "sim1")
    assert GAS_TABLE[sim.gas].gaden_id == gid
    if gid in (0, 11, 13):  # a few through the whole import (the TOML accepts every gas)
        res = import_gaden(sd, "sim1", tmp_path / "o", NO_FIELD, progress=False)
        assert load_scenario(res["scenario"]).source.gas == sim.gas


@pytest.mark.parametrize("gas_v", ["14", "xenon", "1.5"])
def test_unknown_gaden_gas_names_the_file(tmp_path, gas_v):
    sd = write_gaden_folder(tmp_path, "maze", LAYOUTS["maze"](), gas_type=gas_v)
    with pytest.raises(QuadgslError, match=r"sim1.yaml: gas_type: "):
        read_simulation(sd, "sim1")


def test_gaden_spelling_of_a_gas_is_accepted(tmp_path):
    sd = write_gaden_folder(tmp_path, "maze", LAYOUTS["maze"](), gas_type="carbonDioxide")
    assert read_simulation(sd, "sim1").gas == "co2"


def _csv_series(tmp_path, pts, vel, n=2):
    for k in range(n):
        write_openfoam_csv(tmp_path / "cfd" / f"flow_{k}.csv", pts, vel)
    return str(tmp_path / "cfd" / "flow")


def _lattice(lx, ly, h=0.1, z=(0.3,)):
    xs, ys = np.arange(h / 2, lx, h), np.arange(h / 2, ly, h)
    g = np.stack(np.meshgrid(xs, ys, z, indexing="ij"), -1).reshape(-1, 3)
    return g


def test_fields_build_wind_csv_and_the_obstacle_flux_check(tmp_path, tiny_scenario, capsys):
    from quadgsl.cli import main

    sc = load_scenario(tiny_scenario)
    lx, ly = sc.size
    pts = _lattice(lx, ly)
    vel = np.c_[np.full(len(pts), 0.3), np.zeros(len(pts)), np.zeros(len(pts))]
    pattern = _csv_series(tmp_path, pts, vel)
    # the CFD flow also fills the scenario's obstacles (here a 1 m block: 8 % of the arena):
    # warned, with the share measured
    block = dataclasses.replace(sc, obstacles=(Box(2.5, 1.5, 1.0, 1.0, 1.0),))
    with pytest.warns(UserWarning, match=r"8\.\d % of the CFD wind lies inside"):
        ws, model, check = build_wind(block, 0.1, CsvSpec(pattern, 1.0, 0.3))
    assert ws is not None and model.startswith("given: CFD CSV series flow (2 files")
    assert check.obstacle_flux == pytest.approx(1 / 12, abs=0.01)
    assert check.obstacle_flux > OBSTACLE_FLUX_WARN
    assert np.all(ws.u[:, ws.mask] == 0)
    # CFD cells only outside the obstacles: no warning
    free = np.array([sc.is_free(x, y) for x, y in pts[:, :2]])
    ws2, _, check2 = build_wind(
        sc, 0.1, CsvSpec(_csv_series(tmp_path / "b", pts[free], vel[free]), 1.0, 0.3)
    )
    assert check2.obstacle_flux <= OBSTACLE_FLUX_WARN and not check2.warnings
    w = ws2.sample(np.array([[0.05, 0.05, 0.3]]), 0.5)
    assert w[0, 0] == pytest.approx(0.3, abs=1e-3)
    out = tmp_path / "f.npz"
    argv = ["fields", "build", str(tiny_scenario), "--out", str(out), "--no-progress"]
    assert (
        main([*argv, "--wind-csv", pattern, "--wind-dt", "1", "--slice-height", "0.3", "--json"])
        == 0
    )
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert res["wind_model"].startswith("given: CFD CSV") and "obstacle_flux" in res["wind_check"]


@pytest.mark.parametrize(
    ("extra", "msg"),
    [
        (["--wind-dt", "1"], "--wind-dt needs --wind-csv"),
        (["--wind-csv", "x"], "--wind-csv needs --wind-dt"),
        (["--wind-openfoam", "case"], "OpenFOAM cases are not read directly"),
        (["--wind-csv", "{p}", "--wind-dt", "1", "--slice-height", "-1"], "outside the scenario"),
    ],
)
def test_fields_build_cfd_option_errors(tmp_path, tiny_scenario, capsys, extra, msg):
    from quadgsl.cli import main

    sc = load_scenario(tiny_scenario)
    pattern = _csv_series(tmp_path, _lattice(*sc.size), np.zeros((len(_lattice(*sc.size)), 3)))
    extra = [e.replace("{p}", pattern) for e in extra]
    path = str(tiny_scenario)
    rc = main(["fields", "build", path, "--out", str(tmp_path / "f.npz"), "--no-progress", *extra])
    assert rc != 0 and msg in capsys.readouterr().err
    assert not (tmp_path / "f.npz").exists()
