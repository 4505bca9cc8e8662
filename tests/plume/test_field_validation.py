"""Field files are validated on load: structural corruptions with a consistent checksum raise a
QuadgslError naming the problem, and any file that loads samples finite values."""

from __future__ import annotations

import json
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.plume.field import Field, build_field, load_field
from quadgsl.plume.fieldfile import checksum, read_field_meta
from quadgsl.plume.filaments import inlet_outlet_uniform_wind
from quadgsl.scenario import parse_scenario

TINY = """
name = "vtiny"
size = [3.0, 2.0]
height = 2.0
duration_s = 8.0
seed = 3
[inlet]
side = "west"
[outlet]
side = "east"
[source]
x = 1.0
y = 1.0
z = 0.3
release_rate = 20.0
[starts]
a = [2.5, 1.0]
"""

#: Corruptions the fuzz test runs (at least 1000, as the robustness issue asks).
N_FUZZ = 1200

Arrays = dict[str, np.ndarray]
Meta = dict[str, Any]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    sc = parse_scenario(TINY, "vtiny.toml")
    path = tmp_path_factory.mktemp("vfields") / "vtiny.npz"
    build_field(sc, path, wind=inlet_outlet_uniform_wind(sc), progress=False, wind_model="uniform")
    return path


def _parts(path: Path) -> tuple[Arrays, Meta]:
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(arrays.pop("meta").tobytes())
    return arrays, meta


def _write(path: Path, arrays: Arrays, meta: Any, fix_checksum: bool = True) -> None:
    """Save ``arrays`` and ``meta`` as a field file, with a recomputed checksum."""
    if fix_checksum and isinstance(meta, dict):
        meta["sha256"] = checksum(arrays)
    blob = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(path, meta=blob, **arrays)


def _expect_error(path: Path, arrays: Arrays, meta: Any, match: str) -> None:
    _write(path, arrays, meta)
    with pytest.raises(QuadgslError, match=match):
        load_field(path)


def test_shipped_and_built_fields_validate(tiny: Path) -> None:
    assert load_field("lab").meta["version"] == 3  # shipped: rebuilt in format 3
    f = load_field(tiny)
    assert f.meta["version"] == 3
    assert f.meta["scenario_hash"] == f.scenario.content_hash() == f.scenario_hash


@pytest.mark.parametrize(
    "name, value, match",
    [
        ("conc", lambda a: a.astype(np.float32) * np.nan, "conc: holds NaN"),
        ("conc", lambda a: -1 - a.astype(np.float32), "conc: values"),
        ("conc", lambda a: a.astype(np.complex64), "conc: dtype complex64"),
        ("conc", lambda a: a.astype(str), "conc: dtype <U"),
        ("conc", lambda a: a[:-1], "conc: .* frames, conc_times has"),
        ("conc", lambda a: a[:, :, :, :-1], "conc: grid"),
        ("conc", lambda a: a[0], "conc: 3-D"),
        ("wind_u", lambda a: a.astype(np.float32) + np.inf, "wind_u: holds NaN or infinite"),
        ("wind_u", lambda a: a.astype(np.float32) + 1e6, r"wind_u: \|wind\| reaches"),
        ("wind_v", lambda a: a[:, :-1], "wind_v: shape"),
        ("conc_times", lambda a: a[::-1].copy(), "conc_times: times are not increasing"),
        ("wind_times", lambda a: a * 1000, "wind_times: times .* outside"),
        ("fil_offsets", lambda a: a.astype(np.float64), "fil_offsets: dtype"),
        ("fil_offsets", lambda a: a + 1, "fil_offsets: must rise from 0"),
        ("fil", lambda a: a[:, :3], r"fil: shape .* expected \(S, 4\)"),
    ],
)
def test_bad_arrays_name_the_array(
    tmp_path: Path, tiny: Path, name: str, value: Callable[[np.ndarray], np.ndarray], match: str
) -> None:
    arrays, meta = _parts(tiny)
    arrays[name] = value(arrays[name])
    _expect_error(tmp_path / "bad.npz", arrays, meta, match)


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda m: m.pop("duration_s"), "meta duration_s: missing"),
        (lambda m: m.update(seed="3"), "meta seed: expected int"),
        (lambda m: m.update(seed=True), "meta seed: expected int"),
        (lambda m: m.update(steady_from_s=float("nan")), "meta steady_from_s: expected a finite"),
        (lambda m: m.update(steady_from_s=1e9), "meta steady_from_s: need 0 <="),
        (lambda m: m.update(duration_s=80.0), "meta duration_s: 80 s, the scenario says 8 s"),
        (
            lambda m: m["grids"].update(conc_cell=0.0),
            "meta grids.conc_cell: expected positive finite",
        ),
        (
            lambda m: m["grids"].pop("wind_store_cell"),
            "meta grids.wind_store_cell: expected a finite",
        ),
        (lambda m: m.update(grids=[1, 2]), "meta grids: expected dict"),
        (lambda m: m.update(scenario_toml="size = 3"), "embedded scenario"),
        (lambda m: m.pop("scenario_hash"), "meta scenario_hash: None is not the hash"),
        (lambda m: m.update(scenario_hash="0" * 64), "meta scenario_hash"),
        (lambda m: m.update(version=1.5), "version 1.5"),
    ],
)
def test_bad_meta_names_the_key(
    tmp_path: Path, tiny: Path, edit: Callable[[Meta], Any], match: str
) -> None:
    arrays, meta = _parts(tiny)
    edit(meta)
    _expect_error(tmp_path / "bad.npz", arrays, meta, match)


@pytest.mark.parametrize("version", [1, 2])
def test_old_format_files_are_refused_with_the_rebuild_command(
    tmp_path: Path, tiny: Path, version: int
) -> None:
    arrays, meta = _parts(tiny)
    meta["version"] = version
    _write(tmp_path / "old.npz", arrays, meta)
    name = meta["scenario_name"]
    for read in (load_field, read_field_meta):
        with pytest.raises(QuadgslError) as exc:
            read(tmp_path / "old.npz")
        msg = str(exc.value)
        assert "old.npz" in msg and f"format version {version}" in msg
        assert f"rebuild with `quadgsl fields build {name}`" in msg


def test_save_refuses_content_that_would_not_load(tmp_path: Path, tiny: Path) -> None:
    from quadgsl.plume.field import save_field

    arrays, meta = _parts(tiny)
    arrays["conc"] = arrays["conc"].astype(np.float32) * np.nan
    with pytest.raises(QuadgslError, match="conc: holds NaN"):
        save_field(tmp_path / "x.npz", arrays, meta)
    assert list(tmp_path.iterdir()) == []


# ---- structural fuzzing


def _bad_value(rng: np.random.Generator, a: np.ndarray) -> np.ndarray:
    """A structurally corrupted version of array ``a``."""
    kind = int(rng.integers(16))
    f = a.astype(np.float64)
    if kind == 0:
        return np.full_like(f, np.nan)
    if kind == 1:
        out = f.copy().ravel()
        if out.size:
            out[rng.integers(out.size)] = rng.choice([np.nan, np.inf, -np.inf])
        return out.reshape(f.shape)
    if kind == 2:
        return -1.0 - f
    if kind == 3:
        return f.astype(np.complex128)
    if kind == 4:
        return f.astype(str)
    if kind == 5:
        return a[: max(0, len(a) - int(rng.integers(1, 3)))] if a.ndim else a
    if kind == 6:
        return a.reshape(-1)
    if kind == 7:
        return a[None]
    if kind == 8:
        return np.zeros((0,) * max(1, a.ndim), a.dtype)
    if kind == 9:
        return np.asarray(1.0)
    if kind == 10:
        return f * rng.choice([1e6, 1e30, -1e3])
    if kind == 11:
        return a.T.copy()
    if kind == 12:
        return a[::-1].copy()
    if kind == 13:
        return (f > 0).astype(bool)
    if kind == 14:
        return f.astype(np.int64) + int(rng.integers(-5, 5))
    return np.concatenate([a, a]) if a.ndim else a


def _bad_meta_value(rng: np.random.Generator, v: Any) -> Any:
    choices: list[Any] = [None, "x", [], {}, True, -1, 0, 1e300, -1e-9, float("nan"), 3.5, 10**30]
    if isinstance(v, str):
        choices += [v[: len(v) // 2], v + "\x00", "name = 'x'\n" + v]
    return choices[int(rng.integers(len(choices)))]


def _corrupt(rng: np.random.Generator, arrays: Arrays, meta: Meta) -> tuple[Arrays, Any]:
    """One to three random structural corruptions of a field's arrays and meta."""
    arrays = dict(arrays)
    meta = json.loads(json.dumps(meta))
    for _ in range(int(rng.integers(1, 4))):
        op = int(rng.integers(8))
        names = sorted(arrays)
        if op <= 2 and names:
            name = names[int(rng.integers(len(names)))]
            arrays[name] = _bad_value(rng, arrays[name])
        elif op == 3 and names:
            arrays.pop(names[int(rng.integers(len(names)))])
        elif op == 4 and len(names) > 1:
            a, b = rng.choice(names, 2, replace=False)
            arrays[a], arrays[b] = arrays[b], arrays[a]
        elif op == 5:
            keys = sorted(meta)
            meta.pop(keys[int(rng.integers(len(keys)))], None)
        elif op == 6:
            keys = sorted(meta)
            k = keys[int(rng.integers(len(keys)))]
            meta[k] = _bad_meta_value(rng, meta[k])
        else:
            grids = meta.get("grids")
            if isinstance(grids, dict) and grids:
                k = sorted(grids)[int(rng.integers(len(grids)))]
                grids[k] = _bad_meta_value(rng, grids[k])
    return arrays, meta


def _samples_finite(f: Field, rng: np.random.Generator) -> None:
    lx, ly = f.scenario.size
    pts = rng.uniform([-1, -1, -1], [lx + 1, ly + 1, 3], size=(20, 3))
    for t in (-5.0, 0.0, 3.3, 1e7):
        assert np.isfinite(f.concentration(pts, t)).all()
        assert np.isfinite(f.wind(pts, t)).all()
        assert np.isfinite(f.filaments(t)).all()
    assert np.isfinite(f.concentration(pts, rng.uniform(-10, 1e5, 20))).all()
    assert np.isfinite(f.mean_wind()).all()
    info = f.info()
    assert "NaN" not in json.dumps(info) and "Infinity" not in json.dumps(info), json.dumps(info)


def test_structural_fuzz_only_quadgsl_errors(tmp_path: Path, tiny: Path) -> None:
    """N_FUZZ corruptions with a recomputed checksum (1200 run in about 10 s)."""
    arrays, meta = _parts(tiny)
    rng = np.random.default_rng(16)
    path = tmp_path / "fuzz.npz"
    loaded = refused = 0
    t0 = time.perf_counter()
    for i in range(N_FUZZ):
        with warnings.catch_warnings():  # lossy casts (complex, inf, huge) are part of the fuzz
            warnings.simplefilter("ignore")
            bad_arrays, bad_meta = _corrupt(rng, arrays, meta)
        try:
            _write(path, bad_arrays, bad_meta)
        except (ValueError, TypeError):  # numpy itself cannot store this corruption
            continue
        try:
            f = load_field(path)
        except QuadgslError:
            refused += 1
            continue
        except Exception as exc:  # pragma: no cover - the failure this test exists to catch
            raise AssertionError(f"corruption {i}: {type(exc).__name__}: {exc}") from exc
        loaded += 1
        _samples_finite(f, rng)
    assert refused + loaded >= 1000, (refused, loaded)
    assert refused > 900
    print(f"fuzz: {refused} refused, {loaded} loaded in {time.perf_counter() - t0:.1f} s")
