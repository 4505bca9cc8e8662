"""Fields out: a field file as a CF-style netCDF or Zarr dataset (xarray readable).

The dataset (:func:`field_dataset`) holds, with their coordinate vectors (cell centres, m, world
frame: x east, y north, z up from the floor; time in s from the release start):

- ``concentration (time, z, y, x)`` ppm, the stored gas frames;
- ``eastward_wind``, ``northward_wind`` (and ``upward_wind`` when the field stores one) on the
  wind grid ``(wind_time, [wind_z,] wind_y, wind_x)`` in m s-1 (2-D winds have no ``wind_z``);
- global attributes: ``Conventions = "CF-1.8"``, the scenario's name, gas and source, the field's
  seed, wind model and its embedded scenario TOML.

Coordinates come from the arrays the field stores (``conc_x``, ``wind_x``, ...), else from the
cell-centre rule ``(i + 0.5)·cell`` of the grid cells in its metadata (:func:`_coords`). The
filament snapshots are not exported. netCDF is written with scipy's netCDF-3 writer through
xarray unless netCDF4 (or h5netcdf) is installed; Zarr needs the ``zarr`` package. Both need the
optional extra ``quadgsl[export]`` (xarray).
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from quadgsl import QuadgslError
from quadgsl.plume.fieldfile import read_field_file, resolve_field_path

FORMATS = ("netcdf", "zarr")

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class FieldCoords:
    """Coordinate vectors of a field's grids (m, s): the gas grid ``x, y, z, time`` and the wind
    grid ``wind_x, wind_y, wind_z`` (None for a 2-D wind) and ``wind_time``."""

    x: FloatArray
    y: FloatArray
    z: FloatArray
    time: FloatArray
    wind_x: FloatArray
    wind_y: FloatArray
    wind_z: FloatArray | None
    wind_time: FloatArray


def _coords(field: tuple[dict[str, Any], dict[str, Any]]) -> FieldCoords:
    """The coordinates of a field's ``(arrays, meta)``: the vectors a format-3 file stores."""
    arrays, _meta = field

    def vec(name: str) -> FloatArray:
        return np.asarray(arrays[name], np.float64)

    return FieldCoords(
        x=vec("conc_x"),
        y=vec("conc_y"),
        z=vec("conc_z"),
        time=vec("conc_times"),
        wind_x=vec("wind_x"),
        wind_y=vec("wind_y"),
        wind_z=vec("wind_z") if arrays["wind_u"].ndim == 4 else None,
        wind_time=vec("wind_times"),
    )


def _axis(name: str, axis: str, standard: str, long_name: str) -> dict[str, str]:
    return {"units": "m", "axis": axis, "standard_name": standard, "long_name": long_name}


def _coord_attrs() -> dict[str, dict[str, str]]:
    x = _axis("x", "X", "projection_x_coordinate", "east of the arena's south-west corner")
    y = _axis("y", "Y", "projection_y_coordinate", "north of the arena's south-west corner")
    z = _axis("z", "Z", "height", "height above the floor") | {"positive": "up"}
    t = {"units": "s", "axis": "T", "standard_name": "time", "long_name": "time since release"}
    return {"x": x, "y": y, "z": z, "time": t}


def field_dataset(name_or_path: str | Path) -> Any:
    """The field (a ``.npz`` path or a shipped name) as an :class:`xarray.Dataset` (module doc)."""
    xr = _xarray()
    path = resolve_field_path(name_or_path)
    arrays, meta = read_field_file(path)
    c = _coords((arrays, meta))
    ca = _coord_attrs()
    coords: dict[str, Any] = {
        "x": ("x", c.x, ca["x"]),
        "y": ("y", c.y, ca["y"]),
        "z": ("z", c.z, ca["z"]),
        "time": ("time", c.time, ca["time"]),
        "wind_x": ("wind_x", c.wind_x, ca["x"]),
        "wind_y": ("wind_y", c.wind_y, ca["y"]),
        "wind_time": ("wind_time", c.wind_time, ca["time"]),
    }
    wdims: tuple[str, ...] = ("wind_time", "wind_y", "wind_x")
    if c.wind_z is not None:
        coords["wind_z"] = ("wind_z", c.wind_z, ca["z"])
        wdims = ("wind_time", "wind_z", "wind_y", "wind_x")
    sc = str(meta.get("scenario_name"))
    conc_attrs = {"units": "ppm", "long_name": "gas concentration (mole fraction, ppm)"}
    data: dict[str, Any] = {
        "concentration": (
            ("time", "z", "y", "x"),
            np.asarray(arrays["conc"], np.float32),
            conc_attrs,
        ),
    }
    for var, key, std in (
        ("eastward_wind", "wind_u", "eastward_wind"),
        ("northward_wind", "wind_v", "northward_wind"),
        ("upward_wind", "wind_w", "upward_air_velocity"),
    ):
        if key in arrays:
            va = {"units": "m s-1", "standard_name": std}
            data[var] = (wdims, np.asarray(arrays[key], np.float32), va)
    attrs: dict[str, Any] = {
        "Conventions": "CF-1.8",
        "title": f"quadgsl plume field of scenario {sc}",
        "source": "quadgsl filament model",
        "scenario": sc,
        "gas": _scenario_gas(meta),
        "seed": int(meta["seed"]),
        "wind_model": str(meta.get("wind_model")),
        "duration_s": float(meta["duration_s"]),
        "steady_from_s": float(meta["steady_from_s"]),
        "field_format_version": int(meta["version"]),
        "scenario_toml": str(meta["scenario_toml"]),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _scenario_gas(meta: dict[str, Any]) -> str:
    for line in str(meta.get("scenario_toml", "")).splitlines():
        if line.strip().startswith("gas ="):
            return line.split("=", 1)[1].strip().strip('"')
    return ""


def _xarray() -> Any:
    try:
        import xarray as xr  # optional: only the export needs it
    except ImportError:
        raise QuadgslError(
            "fields export needs xarray: pip install 'quadgsl[export]' (or xarray)"
        ) from None
    return xr


def _netcdf_engine() -> str:
    for mod, engine in (("netCDF4", "netcdf4"), ("h5netcdf", "h5netcdf")):
        if importlib.util.find_spec(mod) is not None:
            return engine
    return "scipy"  # netCDF-3 classic (64-bit offsets), always there with scipy


def export_field(name_or_path: str | Path, out: str | Path, fmt: str) -> dict[str, Any]:
    """Write the field as ``fmt`` ("netcdf" | "zarr") to ``out`` atomically (a temporary file or
    folder beside it, then renamed). Returns ``{"out", "format", "engine", "variables"}``."""
    if fmt not in FORMATS:
        raise QuadgslError(f"--format must be one of {'|'.join(FORMATS)}, got {fmt!r}")
    if fmt == "zarr" and importlib.util.find_spec("zarr") is None:
        raise QuadgslError("--format zarr needs the zarr package: pip install 'quadgsl[zarr]'")
    ds = field_dataset(name_or_path)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent)) / out.name
    engine = _netcdf_engine() if fmt == "netcdf" else "zarr"
    try:
        if fmt == "netcdf":
            ds.to_netcdf(tmp, engine=engine)
        else:
            with (
                warnings.catch_warnings()
            ):  # zarr 3 notes that consolidated metadata is an extension
                warnings.simplefilter("ignore")
                ds.to_zarr(tmp, mode="w")
        if out.is_dir() and fmt == "zarr":
            _remove_tree(out)
        os.replace(tmp, out)
    except OSError as exc:
        raise QuadgslError(f"--out {out}: cannot write: {exc.strerror or exc}") from None
    finally:
        _remove_tree(tmp.parent)
    return {"out": str(out), "format": fmt, "engine": engine, "variables": sorted(ds.data_vars)}


def _remove_tree(p: Path) -> None:
    shutil.rmtree(p, ignore_errors=True)


__all__ = ["FORMATS", "FieldCoords", "export_field", "field_dataset"]
