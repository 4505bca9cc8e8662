"""The height-aware air through the CLI: samples vary with z, the pure-release option, old files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from quadgsl.cli import main


def _last_json(capsys: pytest.CaptureFixture[str]) -> dict:  # type: ignore[type-arg]
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_sample_varies_with_height_in_a_shipped_field(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["fields", "sample", "lab", "--time", "100", "--json"]
    for z in (0.1, 0.3, 0.6, 1.0, 1.5):
        args += ["--at", f"2,3.25,{z}"]
    assert main(args) == 0
    out = _last_json(capsys)
    speed = np.linalg.norm(np.array(out["wind"][0]), axis=1)
    assert len(set(np.round(speed, 6))) == 5
    assert speed[3] >= 1.2 * speed[0]  # the fan's jet above the floor's boundary layer
    info_args = ["fields", "info", "lab", "--json"]
    assert main(info_args) == 0
    info = _last_json(capsys)
    assert info["format_version"] == 3 and info["wind_grid"]["z_levels"][-1] >= 1.5


def test_source_fraction_out_of_range_is_one_clear_error(
    tiny_scenario: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "x.npz"
    args = ["fields", "build", str(tiny_scenario), "--out", str(out), "--uniform-wind"]
    assert main([*args, "--source-fraction", "2"]) != 0
    assert "source_fraction must be in [0, 1]" in capsys.readouterr().err
    assert not out.exists()


def test_an_old_format_file_names_the_rebuild_command(
    tiny_field: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from quadgsl.plume.fieldfile import checksum

    with np.load(tiny_field) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(arrays.pop("meta").tobytes())
    meta["version"] = 2
    meta["sha256"] = checksum(arrays)
    old = tmp_path / "old.npz"
    blob = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez_compressed(old, meta=blob, **arrays)
    assert main(["fields", "info", str(old)]) != 0
    err = capsys.readouterr().err
    assert "old.npz: field format version 2" in err
    assert f"rebuild with `quadgsl fields build {meta['scenario_name']}`" in err
