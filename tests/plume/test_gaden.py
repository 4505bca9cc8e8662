"""GADEN scenario folder import: geometry slicing, YAML, wind CSV, errors, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.plume.gaden import GadenImportParams, import_gaden, rectangles

#: The synthetic room's interior in GADEN's frame: x 1..5, y 2..5 (4 m x 3 m), walls 0.2 m thick,
#: a door (the outlet) in the east wall at y 3..4, a 0.6 m block centred at (3, 3.5).
X0, Y0, LX, LY, T, H = 1.0, 2.0, 4.0, 3.0, 0.2, 2.0


def _box(x0, y0, x1, y1, z1=H):
    import trimesh

    m = trimesh.creation.box(extents=[x1 - x0, y1 - y0, z1])
    m.apply_translation([(x0 + x1) / 2, (y0 + y1) / 2, z1 / 2])
    return m


def _make_gaden(root, with_wind=True, west_door=False):
    import trimesh

    sd = root / "room"
    (sd / "cad_models").mkdir(parents=True)
    (sd / "params").mkdir()
    (sd / "simulations").mkdir()
    x1, y1 = X0 + LX, Y0 + LY
    walls = trimesh.util.concatenate([
        *([_box(X0 - T, Y0 - T, X0, Y0 + 1.4), _box(X0 - T, Y0 + 2.6, X0, y1 + T)] if west_door
          else [_box(X0 - T, Y0 - T, X0, y1 + T)]),  # west (with a door at y 1.4..2.6)
        _box(x1, Y0 - T, x1 + T, Y0 + 1.0),  # east, south of the door
        _box(x1, Y0 + 2.0, x1 + T, y1 + T),  # east, north of the door
        _box(X0, Y0 - T, x1, Y0),  # south
        _box(X0, y1, x1, y1 + T),  # north
    ])  # fmt: skip
    walls.export(sd / "cad_models" / "room_walls.stl")
    _box(2.7, 3.2, 3.3, 3.8, 1.0).export(sd / "cad_models" / "block.stl")
    _box(x1, Y0 + 1.0, x1 + T, Y0 + 2.0).export(sd / "cad_models" / "door_outlet.stl")
    outlets = '      - "$(var pkg_dir)/scenarios/$(var scenario)/cad_models/door_outlet.stl"\n'
    if west_door:  # GADEN lists every door as an outlet; this one is wider than the east door
        _box(X0 - T, Y0 + 1.4, X0, Y0 + 2.6).export(sd / "cad_models" / "west_door.stl")
        outlets += '      - "$(var pkg_dir)/scenarios/$(var scenario)/cad_models/west_door.stl"\n'
    (sd / "params" / "preproc_params.yaml").write_text(
        "gaden_preprocessing:\n  ros__parameters:\n    cell_size: 0.1\n    models:\n"
        '      - "$(var pkg_dir)/scenarios/$(var scenario)/cad_models/room_walls.stl"\n'
        '      - "$(var pkg_dir)/scenarios/$(var scenario)/cad_models/block.stl"\n'
        "    outlets_models:\n"
        + outlets
        + "    empty_point_x: 1.5\n    empty_point_y: 2.5\n    empty_point_z: 0.5\n"
    )
    (sd / "simulations" / "sim1.yaml").write_text(
        "source_x: 2.0\nsource_y: 3.5\nsource_z: 0.5\nsim_time: 4.0\ntime_step: 0.1\n"
        "num_filaments_sec: 10\nvariable_rate: true\nppm_filament_center: 10\n"
        "filament_initial_std: 10\nfilament_growth_gamma: 10\nfilament_noise_std: 0.02\n"
        'gas_type: 0\ntemperature: 298\nwind_sim_path: "1ms/wind_at_cell_centers"\n'
    )
    if with_wind:
        from quadgsl.plume.openfoam import write_openfoam_csv

        xs = np.arange(X0 + 0.05, x1, 0.1)
        ys = np.arange(Y0 + 0.05, y1, 0.1)
        gx, gy, gz = np.meshgrid(xs, ys, [0.25, 0.5, 0.75], indexing="ij")
        p = np.stack([gx.ravel(), gy.ravel(), gz.ravel()], 1)
        p = p[~((np.abs(p[:, 0] - 3.0) < 0.3) & (np.abs(p[:, 1] - 3.5) < 0.3))]
        d = sd / "wind_simulations" / "1ms"
        for k in range(2):
            vel = np.c_[np.full(len(p), 0.5 + 0.1 * k), np.full(len(p), 0.05), np.zeros(len(p))]
            write_openfoam_csv(d / f"wind_at_cell_centers_{k}.csv", p, vel, points_first=bool(k))
    return sd


def test_import_with_wind_csv_round_trips(tmp_path):
    from quadgsl.plume.field import load_field
    from quadgsl.scenario import load_scenario

    sd = _make_gaden(tmp_path)
    out = tmp_path / "out"
    res = import_gaden(sd, "sim1", out, GadenImportParams(resolution=0.1), seed=3, progress=False)
    sc = load_scenario(res["scenario"])
    assert sc.size == pytest.approx((LX, LY))
    assert (sc.outlet.side, sc.outlet.start, sc.outlet.end) == (
        "east",
        pytest.approx(1.0),
        pytest.approx(2.0),
    )
    assert sc.inlet.side == "west"  # opposite the outlet
    assert (sc.source.x, sc.source.y, sc.source.z) == pytest.approx(
        (1.0, 1.5, 0.5)
    )  # shifted frame
    assert sc.duration_s == 4.0 and sc.source.gas == "ethanol"
    assert sc.filaments.sigma0 == pytest.approx(0.1) and sc.filaments.gamma == pytest.approx(1e-3)
    # the block (centre (2, 1.5) in the arena frame) is an obstacle, the room around it is free
    assert not sc.is_free(2.0, 1.5) and sc.is_free(0.5, 0.5) and sc.is_free(3.5, 2.5)
    assert res["wind"] == "csv" and res["wind_files"] == 2
    f = load_field(res["fields"])
    w = f.wind(np.array([[0.5, 0.5, 0.5]]), 0.0)
    assert w[0, 0] == pytest.approx(0.5, abs=0.02) and w[0, 1] == pytest.approx(0.05, abs=0.02)


def test_import_without_wind_solves_it_with_the_chosen_inlet(tmp_path):
    from quadgsl.scenario import load_scenario

    sd = _make_gaden(tmp_path, with_wind=False)
    res = import_gaden(sd, "sim1", tmp_path / "o", GadenImportParams(resolution=0.2, inlet="south",
                       build_fields=False), progress=False)  # fmt: skip
    sc = load_scenario(res["scenario"])
    assert sc.inlet.side == "south" and sc.inlet.end == pytest.approx(LX)
    assert res["wind"] == "solved" and res["fields"] is None


@pytest.mark.parametrize("with_wind", [True, False])
def test_two_doors_one_is_the_inlet(tmp_path, with_wind):
    """With CSV wind the door the air comes in through is the inlet (here the narrower east door
    would be the outlet by width, but the CFD wind blows east, so the west door is the inlet);
    without CSV the door nearest the source (the west one) is the inlet and the other the
    outlet."""
    sd = _make_gaden(tmp_path, with_wind=with_wind, west_door=True)
    res = import_gaden(
        sd, "sim1", tmp_path / "o", GadenImportParams(build_fields=False), progress=False
    )
    if with_wind:
        assert res["outlet"]["side"] == "east" and res["inlet"]["side"] == "west"
        assert res["inlet"]["start"] == pytest.approx(1.4) and res["inlet"]["end"] == pytest.approx(
            2.6
        )
    else:
        assert res["outlet"]["side"] == "east" and res["inlet"]["side"] == "west"
        assert res["inlet"]["chosen_by"] == "source and distance"
    assert res["ignored_outlets"] == []


def test_cli_json(tmp_path, capsys):
    from quadgsl.cli import build_parser

    sd = _make_gaden(tmp_path)
    parser = build_parser()
    args = parser.parse_args(
        [
            "import",
            "gaden",
            str(sd),
            "--simulation",
            "sim1",
            "--out",
            str(tmp_path / "cli"),
            "--json",
            "--no-fields",
        ]
    )
    assert args.func(args) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    obj = json.loads(last)
    assert obj["scenario"].endswith("room_sim1.toml") and obj["fields"] is None


def test_malformed_stl_names_the_file(tmp_path):
    sd = _make_gaden(tmp_path, with_wind=False)
    (sd / "cad_models" / "block.stl").write_bytes(b"solid x\nfacet normal nonsense\n")
    with pytest.raises(QuadgslError, match=r"block.stl"):
        import_gaden(
            sd, "sim1", tmp_path / "o", GadenImportParams(build_fields=False), progress=False
        )


def test_missing_yaml_key_names_the_file(tmp_path):
    sd = _make_gaden(tmp_path, with_wind=False)
    (sd / "simulations" / "sim2.yaml").write_text("source_x: 2.0\nsource_z: 0.5\n")
    with pytest.raises(QuadgslError, match=r"sim2\.yaml.*source_y"):
        import_gaden(
            sd, "sim2", tmp_path / "o", GadenImportParams(build_fields=False), progress=False
        )
    (sd / "simulations" / "sim3.yaml").write_text("source_x: [1, 2\n")
    with pytest.raises(QuadgslError, match=r"sim3\.yaml.*malformed YAML"):
        import_gaden(
            sd, "sim3", tmp_path / "o", GadenImportParams(build_fields=False), progress=False
        )
    with pytest.raises(QuadgslError, match=r"nosuch.yaml"):
        import_gaden(
            sd, "nosuch", tmp_path / "o", GadenImportParams(build_fields=False), progress=False
        )


def test_rectangles_cover_the_mask_exactly():
    rng = np.random.default_rng(0)
    mask = rng.random((17, 23)) < 0.4
    rebuilt = np.zeros_like(mask)
    for y0, x0, y1, x1 in rectangles(mask):
        assert not rebuilt[y0 : y1 + 1, x0 : x1 + 1].any()  # disjoint
        rebuilt[y0 : y1 + 1, x0 : x1 + 1] = True
    np.testing.assert_array_equal(rebuilt, mask)
