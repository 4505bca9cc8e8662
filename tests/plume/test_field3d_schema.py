"""Schema checks of the format-3 arrays: coordinate vectors, the vertical wind, the level axes."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from quadgsl import QuadgslError
from quadgsl.plume.field import load_field
from quadgsl.plume.fieldfile import checksum


@pytest.mark.parametrize(
    "name, value, match",
    [
        ("conc_x", lambda a: a + 0.1, "conc_x: not the cell centres"),
        ("conc_y", lambda a: a[:-1], "conc_y: 11 entries for 12 grid y cells"),
        ("conc_z", lambda a: a[::-1].copy(), "conc_z: levels are not strictly increasing"),
        ("conc_z", lambda a: a + 5.0, r"conc_z: levels .* outside \[0, 2\]"),
        ("wind_z", lambda a: a[::-1].copy(), "wind_z: levels are not strictly increasing"),
        ("wind_x", lambda a: a * 2, "wind_x: not the cell centres"),
        ("wind_w", lambda a: a[:, :-1], "wind_w: shape"),
        ("wind_w", lambda a: a.astype(np.float32) + 1e6, r"wind_w: \|wind\| reaches"),
        ("wind_u", lambda a: a[:, 0], "wind_u: 3-D"),
    ],
)
def test_bad_format3_arrays_name_the_array(
    tmp_path: Path,
    tiny_field: Path,
    name: str,
    value: Callable[[np.ndarray], np.ndarray],
    match: str,
) -> None:
    with np.load(tiny_field) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(arrays.pop("meta").tobytes())
    arrays[name] = value(arrays[name])
    meta["sha256"] = checksum(arrays)
    blob = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez_compressed(tmp_path / "bad.npz", meta=blob, **arrays)
    with pytest.raises(QuadgslError, match=match) as exc:
        load_field(tmp_path / "bad.npz")
    assert "bad.npz" in str(exc.value)


def test_a_given_2d_wind_is_stored_the_same_at_every_level(tiny_field: Path) -> None:
    f = load_field(tiny_field)  # built with --uniform-wind
    pts = np.array([[1.5, 1.0, z] for z in (0.1, 0.6, 1.5)])
    w = f.wind(pts, 3.0)
    np.testing.assert_allclose(w, np.repeat(w[:1], 3, axis=0))
    assert np.all(w[:, 2] == 0.0)
    assert f.meta["air"] is None
