"""The ``[wind]`` table of a scenario file: a solved inlet flow, or a CFD CSV series."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from quadgsl.scenario import limits as lim
from quadgsl.scenario.model import WIND_SOURCES, Wind

if TYPE_CHECKING:  # the checker lives in loading.py, which imports this module
    from quadgsl.scenario.loading import _Checker

#: Keys of the ``[wind]`` table.
WIND_KEYS = ("speed", "fluctuation", "source", "csv", "csv_dt", "csv_height", "csv_origin")


def _csv_prefix(ck: _Checker, w: Mapping[str, Any], base_dir: Path | None) -> str | None:
    """``wind.csv`` as a path prefix (relative paths resolved against ``base_dir``) whose folder
    exists; None when absent."""
    if "csv" not in w:
        return None
    p = Path(ck.text(ck.string(w, "csv", "wind.csv"), "wind.csv"))
    if not p.is_absolute() and base_dir is not None:
        p = base_dir / p
    if not p.parent.is_dir():
        raise ck.fail("wind.csv", f"folder {str(p.parent)!r} of the CSV series not found")
    return str(p)


def parse_wind(ck: _Checker, data: Mapping[str, Any], base_dir: Path | None) -> Wind:
    """The validated :class:`Wind` of ``data["wind"]`` (defaults where absent)."""
    w = ck.table(data, "wind")
    ck.known(w, "wind", WIND_KEYS)
    wd = Wind()
    csv = _csv_prefix(ck, w, base_dir)
    source = (
        ck.string(w, "source", "wind.source", "", choices=WIND_SOURCES) if "source" in w else None
    )
    if source in ("csv", "csv-zero") and csv is None:
        raise ck.fail("wind.source", f"{source!r} needs wind.csv (the CSV series' prefix)")
    if source == "solved" and csv is not None:
        raise ck.fail("wind.source", "'solved' contradicts wind.csv (drop one)")
    csv_dt = None
    if csv is not None:
        csv_dt = ck.number(w, "csv_dt", "wind.csv_dt", positive=True, maximum=lim.MAX_DURATION_S)
    elif "csv_dt" in w or "csv_height" in w or "csv_origin" in w:
        raise ck.fail("wind", "csv_dt, csv_height and csv_origin need wind.csv")
    height = (
        ck.number(w, "csv_height", "wind.csv_height", maximum=lim.MAX_HEIGHT_M)
        if "csv_height" in w
        else None
    )
    origin = ck.vector(w["csv_origin"], "wind.csv_origin", 3) if "csv_origin" in w else None
    return Wind(
        speed=ck.number(
            w, "speed", "wind.speed", wd.speed, positive=True, maximum=lim.MAX_WIND_SPEED
        ),
        fluctuation=ck.number(
            w,
            "fluctuation",
            "wind.fluctuation",
            wd.fluctuation,
            nonneg=True,
            maximum=lim.MAX_FLUCTUATION,
        ),
        source=source,
        csv=csv,
        csv_dt=csv_dt,
        csv_height=height,
        csv_origin=(origin[0], origin[1], origin[2]) if origin is not None else None,
    )
