"""The GADEN and CFD bad inputs of :mod:`bad_inputs`: GADEN folders generated in GADEN's layout
(:mod:`quadgsl.plume.gaden_synth`) with one bad value each, and CFD CSV series with absurd or
missing numbers. Each entry is ``(argv, setup, absent)``; :mod:`bad_inputs_cases` makes the
cases."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

Entry = tuple[list[str], Callable[[Path], None], list[str]]

IMPORT = ["import", "gaden", "{tmp}/rooms", "--simulation", "sim1", "--out", "{tmp}/o"]
BUILD = ["fields", "build", "test_00", "--out", "{tmp}/f.npz", "--no-progress"]


def _gaden(cell_size: str = "0.1", wind_value: float | None = None) -> Callable[[Path], None]:
    """A generated GADEN folder ``{tmp}/rooms``: GADEN's ``cell_size`` as given, and with
    ``wind_value`` one velocity of its second wind CSV replaced."""

    def make(tmp: Path) -> None:
        # quadgsl (numpy, trimesh) only for the GADEN cases' set-ups
        from quadgsl.plume.gaden_synth import LAYOUTS, write_gaden_folder

        sd = write_gaden_folder(tmp, "rooms", LAYOUTS["rooms"](), cell_size=cell_size)
        if wind_value is not None:
            _spoil(sd / "wind_simulations" / "wind" / "wind_at_cell_centers_1.csv", wind_value)

    return make


def _spoil(path: Path, value: float) -> None:
    from quadgsl.plume.openfoam import read_csv_frame, write_openfoam_csv  # as in _gaden

    fr = read_csv_frame(path)
    vel = fr.velocity.copy()
    vel[3, 0] = value
    write_openfoam_csv(path, fr.points, vel)


def _cfd(value: float) -> Callable[[Path], None]:
    """A CFD series ``{tmp}/cfd/flow_i.csv`` over test_00's arena with one bad velocity."""

    def make(tmp: Path) -> None:
        import numpy as np  # as in _gaden

        from quadgsl.plume.openfoam import write_openfoam_csv
        from quadgsl.scenario import load_scenario

        lx, ly = load_scenario("test_00").size
        xs, ys = np.arange(0.1, lx, 0.2), np.arange(0.1, ly, 0.2)
        g = np.stack(np.meshgrid(xs, ys, [0.3], indexing="ij"), -1).reshape(-1, 3)
        vel = np.zeros_like(g)
        vel[:, 0] = 0.3
        vel[5, 1] = value
        for k in range(2):
            write_openfoam_csv(tmp / "cfd" / f"flow_{k}.csv", g, vel)

    return make


def gaden_entries() -> list[Entry]:
    """GADEN ``cell_size`` -1, 0, NaN; wind CSV values 1e30 and NaN (import and fields build);
    --slice-height outside the walls; a missing CSV series."""
    out = ["{tmp}/o"]
    cfd = [*BUILD, "--wind-csv", "{tmp}/cfd/flow", "--wind-dt", "1"]
    return [
        (IMPORT, _gaden("-1"), out),
        (IMPORT, _gaden("0"), out),
        (IMPORT, _gaden(".nan"), out),
        (IMPORT, _gaden(wind_value=1e30), out),
        (IMPORT, _gaden(wind_value=float("nan")), out),
        ([*IMPORT, "--slice-height", "-1"], _gaden(), out),
        ([*IMPORT, "--inlet", "door9"], _gaden(), out),
        (cfd, _cfd(1e30), ["{tmp}/f.npz"]),
        (cfd, _cfd(float("nan")), ["{tmp}/f.npz"]),
        ([*BUILD, "--wind-csv", "{tmp}/none/flow", "--wind-dt", "1"], _cfd(0.0), ["{tmp}/f.npz"]),
        ([*cfd, "--slice-height", "9"], _cfd(0.0), ["{tmp}/f.npz"]),
    ]
