"""`quadgsl fields export`: CF-style netCDF / Zarr that xarray reads, coordinates and values
matching Field.concentration / Field.wind at the grid points."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.plume.export import _coords, export_field
from quadgsl.plume.field import load_field
from quadgsl.plume.fieldfile import read_field_file

xr = pytest.importorskip("xarray")


def _check(ds, field):
    for name, unit in (("x", "m"), ("y", "m"), ("z", "m"), ("time", "s"), ("wind_x", "m")):
        assert ds[name].attrs["units"] == unit and "standard_name" in ds[name].attrs
    assert ds.attrs["Conventions"].startswith("CF-") and ds.attrs["scenario"] == field.scenario.name
    assert ds["eastward_wind"].attrs["units"] == "m s-1"
    x, y, z = ds["x"].values, ds["y"].values, ds["z"].values
    for k in (0, len(ds["time"]) // 2, len(ds["time"]) - 1):
        t = float(ds["time"].values[k])
        gx, gy, gz = np.meshgrid(x, y, z, indexing="ij")
        pts = np.stack([gx.ravel(), gy.ravel(), gz.ravel()], 1)
        want = field.concentration(pts, t).reshape(len(x), len(y), len(z))
        got = ds["concentration"].values[k].transpose(2, 1, 0)  # (z, y, x) -> (x, y, z)
        np.testing.assert_allclose(got, want, rtol=1e-3, atol=1e-4)
    wx, wy = ds["wind_x"].values, ds["wind_y"].values
    k = len(ds["wind_time"]) // 2
    t = float(ds["wind_time"].values[k])
    gx, gy = np.meshgrid(wx, wy, indexing="xy")
    pts = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, 0.3)], 1)
    w = field.wind(pts, t)
    u = ds["eastward_wind"].values[k]
    v = ds["northward_wind"].values[k]
    u, v = (u[..., 0, :, :], v[..., 0, :, :]) if u.ndim == 3 else (u, v)  # 3-D wind: lowest level
    np.testing.assert_allclose(u.ravel(), w[:, 0], atol=2e-3)
    np.testing.assert_allclose(v.ravel(), w[:, 1], atol=2e-3)


def test_netcdf_export_reads_back_with_xarray(tiny_field, tmp_path):
    out = tmp_path / "tiny.nc"
    res = export_field(tiny_field, out, "netcdf")
    assert out.is_file() and res["format"] == "netcdf"
    assert "concentration" in res["variables"] and "eastward_wind" in res["variables"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left
    with xr.open_dataset(out) as ds:
        _check(ds, load_field(tiny_field))


@pytest.mark.skipif(importlib.util.find_spec("zarr") is None, reason="zarr not installed")
def test_zarr_export_reads_back_with_xarray(tiny_field, tmp_path):
    out = tmp_path / "tiny.zarr"
    export_field(tiny_field, out, "zarr")
    export_field(tiny_field, out, "zarr")  # overwriting an existing store
    with xr.open_zarr(out) as ds:
        _check(ds, load_field(tiny_field))


def test_stored_coords_follow_the_cell_centre_rule(tiny_field):
    arrays, meta = read_field_file(tiny_field)
    c = _coords((arrays, meta))
    cell = float(meta["grids"]["conc_cell"])
    wcell = float(meta["grids"]["wind_store_cell"])
    assert c.x[0] == pytest.approx(0.5 * cell) and np.allclose(np.diff(c.x), cell)
    assert c.wind_y[0] == pytest.approx(0.5 * wcell) and np.allclose(np.diff(c.wind_y), wcell)
    assert len(c.x) == arrays["conc"].shape[-1] and len(c.wind_y) == arrays["wind_u"].shape[-2]


def test_cli_export_and_bad_format(tiny_field, tmp_path, capsys):
    from quadgsl.cli import main

    out = tmp_path / "f.nc"
    assert main(["fields", "export", str(tiny_field), "--format", "netcdf", "--out", str(out)]) == 0
    assert out.is_file() and "wrote" in capsys.readouterr().out
    with pytest.raises(QuadgslError, match=r"--format must be one of netcdf\|zarr"):
        export_field(tiny_field, tmp_path / "g.x", "hdf5")


def test_fields_show_video_calls_the_plume_video_writer(tiny_field, tmp_path, monkeypatch, capsys):
    import sys
    import types

    from quadgsl.cli import main

    out = tmp_path / "p.mp4"
    calls = []
    if importlib.util.find_spec("quadgsl.sim.plume_video") is None:
        monkeypatch.setitem(sys.modules, "quadgsl.sim.plume_video", None)
        assert main(["fields", "show", str(tiny_field), "--video", str(out)]) != 0
        assert "plume video writer" in capsys.readouterr().err
    mod = types.ModuleType("quadgsl.sim.plume_video")
    mod.write_plume_video = lambda field, path, **kw: calls.append((field.scenario.name, path))
    monkeypatch.setitem(sys.modules, "quadgsl.sim.plume_video", mod)
    assert main(["fields", "show", str(tiny_field), "--video", str(out), "--json"]) == 0
    assert calls == [(load_field(tiny_field).scenario.name, out)]
