"""GADEN import end to end on folders generated in GADEN's layout: rooms with doors and windows at
several heights, a maze, a snake, an empty room with an all-zero wind; rebuilds from the TOML."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.plume.gaden import GadenImportParams, import_gaden
from quadgsl.plume.gaden_synth import LAYOUTS, write_gaden_folder
from quadgsl.scenario import load_scenario

NO_FIELD = GadenImportParams(build_fields=False)


def _import(tmp_path, kind, params=NO_FIELD, **kw):
    sd = write_gaden_folder(tmp_path, kind, LAYOUTS[kind](), **kw)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = import_gaden(sd, "sim1", tmp_path / "out", params, progress=False)
    return sd, res, [str(w.message) for w in caught]


def _arrays(path):
    with np.load(path) as z:
        return {k: z[k] for k in z.files if k != "meta"}


def test_rooms_every_opening_at_its_height_and_roles_from_the_cfd_wind(tmp_path):
    _, res, warns = _import(tmp_path, "rooms")
    ops = {o["name"]: o for o in res["openings"]}
    assert set(ops) == {
        "door_west_outlet",
        "door_south_outlet",
        "window_north_outlet",
        "window_east_outlet",
    }
    # the windows are found at their own heights, above the 0.5 m slice through the source
    assert res["slice_height"] == pytest.approx(0.5)
    assert ops["window_north_outlet"]["z"] == pytest.approx([1.2, 1.8], abs=0.06)
    assert ops["window_east_outlet"]["z"] == pytest.approx([1.5, 2.1], abs=0.06)
    assert ops["door_west_outlet"]["z"] == pytest.approx([0.0, 2.0], abs=0.06)
    for name, side, start, end in (
        ("window_north_outlet", "north", 4.0, 5.0),
        ("window_east_outlet", "east", 2.5, 3.5),
        ("door_south_outlet", "south", 4.2, 5.0),
    ):
        assert (ops[name]["side"], ops[name]["start"], ops[name]["end"]) == (
            side,
            pytest.approx(start),
            pytest.approx(end),
        )
    # the CFD air enters by the west door and leaves by the east window (at 1.5-2.1 m)
    assert ops["door_west_outlet"]["role"] == "inlet" and ops["door_west_outlet"]["inflow"] > 0.3
    assert ops["window_east_outlet"]["role"] == "outlet"
    assert ops["window_east_outlet"]["inflow"] < -0.3
    assert ops["door_south_outlet"]["role"] == "no-flow"
    assert res["inlet"]["chosen_by"] == "csv inflow" and res["wind"] == "csv" and not warns
    sc = load_scenario(res["scenario"])
    assert (sc.inlet.side, sc.outlet.side) == ("west", "east")
    assert sc.wind.csv is not None and sc.wind.kind == "csv" and sc.wind.csv_dt == 1.0


def test_user_roles_by_opening_name_and_by_wall(tmp_path):
    sd = write_gaden_folder(tmp_path, "rooms", LAYOUTS["rooms"]())
    p = GadenImportParams(
        build_fields=False, inlet="door_south_outlet", outlet="window_north_outlet"
    )
    res = import_gaden(sd, "sim1", tmp_path / "a", p, progress=False)
    assert res["inlet"]["side"] == "south" and res["outlet"]["side"] == "north"
    assert res["inlet"]["chosen_by"] == "--inlet/--outlet"
    p = GadenImportParams(build_fields=False, inlet="north", outlet="east")
    res = import_gaden(sd, "sim1", tmp_path / "b", p, progress=False)
    assert res["inlet"] == {
        "side": "north",
        "start": 0.0,
        "end": 6.0,
        "chosen_by": "--inlet/--outlet",
    }
    assert res["outlet"]["start"] == pytest.approx(2.5)
    with pytest.raises(QuadgslError, match=r"neither a wall .* nor an opening .*door_west_outlet"):
        import_gaden(sd, "sim1", tmp_path / "c", GadenImportParams(inlet="door9"), progress=False)


@pytest.mark.parametrize("kind", ["maze", "snake"])
def test_maze_and_snake_keep_their_walls_and_passages(tmp_path, kind):
    _, res, _ = _import(tmp_path, kind)
    sc = load_scenario(res["scenario"])
    assert sc.size == pytest.approx((10.0, 6.0)) and res["wind"] == "solved"
    assert {o["name"] for o in res["openings"]} == {"door_in_outlet", "door_out_outlet"}
    lay = LAYOUTS[kind]()
    for (
        x0,
        y0,
        x1,
        y1,
    ) in lay.inner:  # every inner wall blocks, the 1 m passages beside it stay free
        assert not sc.is_free((x0 + x1) / 2, (y0 + y1) / 2)
    assert sc.is_free(9.0, 1.0) and sc.is_free(0.5, 0.7)
    free = ~sc.occupancy(0.1)
    from scipy import ndimage

    lab, _ = ndimage.label(free)
    # the whole free space is one region: source corner and the west door's corner are connected
    assert lab[int(1.0 / 0.1), int(9.0 / 0.1)] == lab[int(0.7 / 0.1), int(0.5 / 0.1)] > 0


def test_empty_room_zero_wind_is_warned_recorded_and_rebuilds_still(tmp_path, capsys):
    from quadgsl.cli import build_parser

    _, res, warns = _import(tmp_path, "empty_room", GadenImportParams())
    assert res["wind"] == "csv-zero" and res["wind_check"]["source"] == "csv-zero"
    assert any("every wind value is zero" in w for w in warns) and res["warnings"]
    sc = load_scenario(res["scenario"])
    assert sc.wind.source == "csv-zero"
    out = tmp_path / "rebuilt.npz"
    args = build_parser().parse_args(
        ["fields", "build", res["scenario"], "--out", str(out), "--no-progress", "--json"]
    )
    assert args.func(args) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["wind_check"]["source"] == "csv-zero"
    a, b = _arrays(res["fields"]), _arrays(out)
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    assert not np.any(a["wind_u"]) and not np.any(a["wind_v"])
    # the Python route too (what `train --scenarios FILE.toml` builds into its cache)
    from quadgsl.plume.field import build_field

    with pytest.warns(UserWarning, match="every wind value is zero"):
        build_field(res["scenario"], out_path=tmp_path / "py.npz", progress=False)
    c = _arrays(tmp_path / "py.npz")
    assert all(np.array_equal(a[k], c[k]) for k in a)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["rooms", "maze"])
def test_rebuild_from_the_written_toml_reproduces_the_field(tmp_path, kind):
    """CFD wind (rooms) and solved wind (maze): `quadgsl fields build` of the written TOML gives
    the same arrays as the import."""
    from quadgsl.cli import main

    _, res, _ = _import(tmp_path, kind, GadenImportParams(), sim_time=3.0)
    out = tmp_path / "rebuilt.npz"
    assert main(["fields", "build", res["scenario"], "--out", str(out), "--no-progress"]) == 0
    a, b = _arrays(res["fields"]), _arrays(out)
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def test_fields_info_says_what_was_given_and_what_was_solved(tmp_path, capsys):
    from quadgsl.cli import main

    _, res, _ = _import(tmp_path, "rooms", GadenImportParams(), sim_time=2.0)
    assert main(["fields", "info", res["fields"], "--json"]) == 0
    info = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert info["wind_source"].startswith("given: CFD CSV series wind_at_cell_centers (2 files")
    assert main(["fields", "info", "test_00", "--json"]) == 0
    info = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert info["wind_source"].startswith(("solved: ", "given: uniform"))


@pytest.mark.parametrize("z", [-1.0, 2.5, 7.0])
def test_slice_height_outside_the_walls_is_refused(tmp_path, z):
    sd = write_gaden_folder(tmp_path, "rooms", LAYOUTS["rooms"]())
    with pytest.raises(QuadgslError, match=r"--slice-height .* outside the walls' vertical extent"):
        import_gaden(sd, "sim1", tmp_path / "o", GadenImportParams(slice_height=z), progress=False)
