"""The schema of a field file, checked on load and before every write.

A matching checksum only says the arrays were not changed after the file was written; the schema
says they make sense. :func:`validate_field` checks, each failure a :class:`quadgsl.QuadgslError`
naming the file, the array or meta key and the problem:

- ``meta``: the keys and types of :data:`META_TYPES`; ``0 <= steady_from_s < duration_s``,
  ``duration_s`` equal to the embedded scenario's; positive finite grid cells; the embedded
  scenario TOML passes the scenario loader; ``scenario_hash`` is that scenario's
  :meth:`~quadgsl.scenario.Scenario.content_hash`; ``grids`` holds ``conc_cell``,
  ``wind_store_cell`` and ``wind_solver_cell``;
- every array: exactly the names of ``ARRAY_NAMES``, a real numeric dtype (no object, complex,
  string, bool), finite values, the documented number of dimensions;
- shapes: ``conc (T, nz, ny, nx)`` with ``T = len(conc_times)``, ``(nz, ny, nx)`` the lengths
  of ``conc_z, conc_y, conc_x`` and ``(ny, nx)`` the scenario's grid at ``grids.conc_cell``;
  ``wind_u``, ``wind_v`` and ``wind_w`` all ``(Tw, nzw, my, mx)`` with ``Tw = len(wind_times)``,
  ``(nzw, my, mx)`` the lengths of ``wind_z, wind_y, wind_x``, covering the arena at
  ``grids.wind_store_cell``; ``fil (S, 4)``, ``fil_offsets (Ts + 1,)`` integer, from 0 to S and
  non-decreasing, ``fil_times (Ts,)``;
- coordinates: ``conc_x, conc_y`` (``wind_x, wind_y``) the cell centres of the grid's cell (within
  1 mm), ``conc_z``, ``wind_z`` strictly increasing heights in ``[0, height]`` of the scenario;
- ranges: concentration in ``[0, MAX_PPM]``, wind speed components within ``MAX_WIND``, times
  in ``[0, duration_s]`` and strictly increasing, filament widths not negative.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from quadgsl import QuadgslError
from quadgsl.scenario import Scenario, parse_scenario
from quadgsl.scenario.limits import MAX_PPM
from quadgsl.terrain.grid import grid_shape

#: Largest stored wind component (m/s): five times the fastest inlet a scenario may have.
MAX_WIND = 100.0
#: Slack (s) on "times within [0, duration_s]" for times stored as float32.
TIME_SLACK = 1e-3

#: Required meta keys and their JSON types (``float`` accepts ints; ``bool`` is never a number).
META_TYPES: dict[str, tuple[type, ...]] = {
    "format": (str,),
    "version": (int,),
    "scenario_name": (str,),
    "scenario_toml": (str,),
    "seed": (int,),
    "duration_s": (float, int),
    "steady_from_s": (float, int),
    "grids": (dict,),
    "sha256": (str,),
}
#: Optional meta keys and their JSON types (None allowed).
META_OPTIONAL: dict[str, tuple[type, ...]] = {
    "wind_model": (str,),
    "quadgsl_version": (str,),
    "build": (dict,),
    "units": (dict,),
    "filaments": (dict,),
    "air": (dict,),
    "buoyancy": (dict,),
}
#: Number of dimensions of every array.
NDIM = {
    "conc": 4, "conc_times": 1, "conc_x": 1, "conc_y": 1, "conc_z": 1,
    "wind_u": 4, "wind_v": 4, "wind_w": 4, "wind_times": 1, "wind_x": 1, "wind_y": 1, "wind_z": 1,
    "fil": 2, "fil_offsets": 1, "fil_times": 1,
}  # fmt: skip
#: Slack (m) on stored cell-centre coordinates (float32).
COORD_SLACK = 1e-3

Arrays = Mapping[str, npt.NDArray[Any]]


class _Check:
    """Raises QuadgslErrors that name the file."""

    def __init__(self, where: str) -> None:
        self.where = where

    def fail(self, what: str, msg: str) -> QuadgslError:
        return QuadgslError(f"{self.where}: {what}: {msg}")


def _typed(v: Any, types: tuple[type, ...]) -> bool:
    """True when the JSON value ``v`` has one of ``types`` (a bool is neither int nor float)."""
    return not isinstance(v, bool) and isinstance(v, types)


def _meta_number(ck: _Check, d: Mapping[str, Any], key: str, label: str) -> float:
    """A finite number ``d[key]``."""
    v: Any = d.get(key)
    if not _typed(v, (int, float)) or not math.isfinite(v):
        raise ck.fail(f"meta {label}", f"expected a finite number, got {v!r}")
    return float(v)


def check_meta(ck: _Check, meta: Mapping[str, Any], versions: tuple[int, ...]) -> Scenario:
    """Check the meta keys and types; the embedded scenario, parsed."""
    for key, types in META_TYPES.items():
        if key not in meta:
            raise ck.fail(f"meta {key}", "missing")
        if not _typed(meta[key], types):
            raise ck.fail(f"meta {key}", f"expected {types[0].__name__}, got {meta[key]!r}")
    for key, types in META_OPTIONAL.items():
        if meta.get(key) is not None and not _typed(meta[key], types):
            raise ck.fail(f"meta {key}", f"expected {types[0].__name__}, got {meta[key]!r}")
    if meta["version"] not in versions:
        raise ck.fail("meta version", f"{meta['version']} is not one of {versions}")
    sc = parse_scenario(meta["scenario_toml"], f"{ck.where} (embedded scenario)")
    duration = _meta_number(ck, meta, "duration_s", "duration_s")
    steady = _meta_number(ck, meta, "steady_from_s", "steady_from_s")
    if abs(duration - sc.duration_s) > 1e-9 * max(1.0, duration):
        raise ck.fail("meta duration_s", f"{duration:g} s, the scenario says {sc.duration_s:g} s")
    if not 0.0 <= steady < duration:
        raise ck.fail("meta steady_from_s", f"need 0 <= {steady:g} < duration_s = {duration:g}")
    for key in ("conc_cell", "wind_store_cell", "wind_solver_cell"):
        _meta_number(ck, meta["grids"], key, f"grids.{key}")
    for key, v in meta["grids"].items():  # every grid entry: positive numbers (levels: lists)
        values = v if key in ("z_levels", "wind_z_levels") and isinstance(v, list) else [v]
        if not all(_typed(x, (int, float)) and math.isfinite(x) and x > 0 for x in values):
            raise ck.fail(f"meta grids.{key}", f"expected positive finite numbers, got {v!r}")
    if meta["version"] >= 2 or "scenario_hash" in meta:
        want = meta.get("scenario_hash")
        if want != sc.content_hash():
            raise ck.fail(
                "meta scenario_hash",
                f"{want!r} is not the hash of the embedded scenario {sc.name!r} "
                f"({sc.content_hash()[:16]}...)",
            )
    return sc


def _array(ck: _Check, arrays: Arrays, name: str) -> npt.NDArray[Any]:
    """Array ``name`` when its dtype is real numeric, its ndim right and its values finite."""
    a = arrays[name]
    if not isinstance(a, np.ndarray):
        raise ck.fail(f"array {name}", f"not an array ({type(a).__name__})")
    if a.dtype.kind not in "fiu":
        raise ck.fail(f"array {name}", f"dtype {a.dtype} is not a real number type")
    if a.ndim != NDIM[name]:
        raise ck.fail(f"array {name}", f"{a.ndim}-D {a.shape}, expected {NDIM[name]}-D")
    if a.dtype.kind == "f" and a.size and not np.isfinite(a).all():
        raise ck.fail(f"array {name}", "holds NaN or infinite values")
    return a


def _times(ck: _Check, a: npt.NDArray[Any], name: str, duration: float, strict: bool) -> None:
    """``a`` within ``[0, duration]`` and increasing (strictly with ``strict``)."""
    if a.size == 0:
        return
    lo, hi = float(a.min()), float(a.max())
    if lo < 0 or hi > duration + TIME_SLACK:
        raise ck.fail(f"array {name}", f"times {lo:g}..{hi:g} s outside [0, {duration:g}]")
    d = np.diff(a.astype(np.float64))
    if (d <= 0).any() if strict else (d < 0).any():
        raise ck.fail(f"array {name}", "times are not increasing")


def _check_coords(
    ck: _Check, arrays: Arrays, prefix: str, shape: tuple[int, ...], cell: float, sc: Scenario
) -> None:
    """``{prefix}_x, _y`` the cell centres of ``cell`` m, ``{prefix}_z`` strictly increasing
    heights within the room, their lengths ``shape = (nz, ny, nx)``."""
    for axis, n in zip("zyx", shape):
        name = f"{prefix}_{axis}"
        a = _array(ck, arrays, name).astype(np.float64)
        if len(a) != n:
            raise ck.fail(f"array {name}", f"{len(a)} entries for {n} grid {axis} cells")
        if axis == "z":
            if (np.diff(a) <= 0).any():
                raise ck.fail(f"array {name}", "levels are not strictly increasing")
            if n and (a[0] < 0 or a[-1] > sc.height + COORD_SLACK):
                raise ck.fail(
                    f"array {name}", f"levels {a[0]:g}..{a[-1]:g} m outside [0, {sc.height:g}]"
                )
        elif n and np.abs(a - (np.arange(n) + 0.5) * cell).max() > COORD_SLACK:
            raise ck.fail(f"array {name}", f"not the cell centres of {cell:g} m cells")


def _check_conc(ck: _Check, arrays: Arrays, sc: Scenario, meta: Mapping[str, Any]) -> None:
    conc, times = (_array(ck, arrays, n) for n in ("conc", "conc_times"))
    nt, nz, ny, nx = conc.shape
    if min(conc.shape) < 1:
        raise ck.fail("array conc", f"empty shape {conc.shape}")
    if nt != len(times):
        raise ck.fail("array conc", f"{nt} frames, conc_times has {len(times)}")
    cell = float(meta["grids"]["conc_cell"])
    want = grid_shape(sc.size, cell)
    if (ny, nx) != want:
        raise ck.fail("array conc", f"grid {(ny, nx)}, the arena at {cell:g} m gives {want}")
    _check_coords(ck, arrays, "conc", (nz, ny, nx), cell, sc)
    lo, hi = float(conc.min()), float(conc.max())
    if lo < 0 or hi > MAX_PPM:
        raise ck.fail("array conc", f"values {lo:g}..{hi:g} ppm outside [0, {MAX_PPM:g}]")
    _times(ck, times, "conc_times", float(meta["duration_s"]), strict=True)


def _check_wind(ck: _Check, arrays: Arrays, sc: Scenario, meta: Mapping[str, Any]) -> None:
    names = ("wind_u", "wind_v", "wind_w", "wind_times")
    u, v, w, times = (_array(ck, arrays, n) for n in names)
    for name, a in (("wind_v", v), ("wind_w", w)):
        if a.shape != u.shape:
            raise ck.fail(f"array {name}", f"shape {a.shape} differs from wind_u {u.shape}")
    nt, nz, my, mx = u.shape
    if min(u.shape) < 1:
        raise ck.fail("array wind_u", f"empty shape {u.shape}")
    if nt != len(times):
        raise ck.fail("array wind_u", f"{nt} frames, wind_times has {len(times)}")
    cell = float(meta["grids"]["wind_store_cell"])
    _check_coords(ck, arrays, "wind", (nz, my, mx), cell, sc)
    lx, ly = sc.size
    if abs(mx * cell - lx) > cell + 1e-6 * lx or abs(my * cell - ly) > cell + 1e-6 * ly:
        raise ck.fail(
            "array wind_u",
            f"grid {(my, mx)} at {cell:g} m does not cover the arena {lx:g} x {ly:g}",
        )
    for name, a in (("wind_u", u), ("wind_v", v), ("wind_w", w)):
        peak = float(np.abs(a).max())
        if peak > MAX_WIND:
            raise ck.fail(f"array {name}", f"|wind| reaches {peak:g} m/s (limit {MAX_WIND:g})")
    _times(ck, times, "wind_times", float(meta["duration_s"]), strict=True)


def _check_filaments(ck: _Check, arrays: Arrays, meta: Mapping[str, Any]) -> None:
    fil, off, times = (_array(ck, arrays, n) for n in ("fil", "fil_offsets", "fil_times"))
    if fil.shape[1] != 4:
        raise ck.fail("array fil", f"shape {fil.shape}, expected (S, 4)")
    if fil.size and float(fil[:, 3].min()) < 0:
        raise ck.fail("array fil", "negative filament width")
    if off.dtype.kind not in "iu":
        raise ck.fail("array fil_offsets", f"dtype {off.dtype} is not an integer type")
    if len(off) != len(times) + 1:
        raise ck.fail("array fil_offsets", f"{len(off)} entries for {len(times)} snapshots + 1")
    if int(off[0]) != 0 or int(off[-1]) != len(fil) or (np.diff(off.astype(np.int64)) < 0).any():
        raise ck.fail("array fil_offsets", f"must rise from 0 to {len(fil)} (the rows of fil)")
    _times(ck, times, "fil_times", float(meta["duration_s"]), strict=True)


def validate_field(
    where: str,
    arrays: Arrays,
    meta: Mapping[str, Any],
    names: tuple[str, ...],
    versions: tuple[int, ...],
) -> Scenario:
    """Check ``arrays`` and ``meta`` of the field ``where`` against the schema (module docstring):
    ``names`` the array names of the format, ``versions`` the readable format versions. Returns
    the embedded scenario."""
    ck = _Check(where)
    missing = [n for n in names if n not in arrays]
    if missing:
        raise ck.fail("arrays", f"missing: {', '.join(missing)}")
    extra = sorted(set(arrays) - set(names))
    if extra:
        raise ck.fail("arrays", f"unexpected: {', '.join(extra)}")
    sc = check_meta(ck, meta, versions)
    _check_conc(ck, arrays, sc, meta)
    _check_wind(ck, arrays, sc, meta)
    _check_filaments(ck, arrays, meta)
    return sc


__all__ = ["COORD_SLACK", "MAX_WIND", "META_OPTIONAL", "META_TYPES", "NDIM", "validate_field"]
