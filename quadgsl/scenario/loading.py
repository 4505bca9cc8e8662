"""Scenario files: strict validation of parsed TOML, loading, saving and name resolution.

Every problem raises :class:`quadgsl.QuadgslError` naming the file and the key (an unknown key, a
negative size, a source or start inside an obstacle or outside the arena, an inlet equal to the
outlet...). :func:`scenario_from_dict` reads the tables in the order of the file layout (see
:mod:`quadgsl.scenario`), one parser per table.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from quadgsl import SCENARIOS, QuadgslError
from quadgsl.io import atomic_write
from quadgsl.scenario import limits as lim
from quadgsl.scenario.loading_wind import parse_wind
from quadgsl.scenario.model import (
    GASES,
    SIDES,
    TERRAIN_KINDS,
    Box,
    FilamentParams,
    Mesh,
    Opening,
    Scenario,
    Source,
    TerrainParams,
)

_TOP_KEYS = {
    "name", "description", "size", "height", "duration_s", "seed", "inlet", "outlet", "wind",
    "source", "filaments", "obstacles", "meshes", "starts", "terrain",
}  # fmt: skip


class _Checker:
    """Reads typed values out of parsed TOML tables, raising errors that name the file and key."""

    def __init__(self, where: str):
        self.where = where

    def fail(self, key: str, msg: str) -> QuadgslError:
        return QuadgslError(f"{self.where}: {key}: {msg}")

    def table(self, data: Mapping[str, Any], key: str, required: bool = False) -> dict[str, Any]:
        if key not in data:
            if required:
                raise self.fail(key, "missing required table")
            return {}
        val = data[key]
        if not isinstance(val, dict):
            raise self.fail(key, f"expected a table, got {type(val).__name__}")
        return val

    def known(self, data: Mapping[str, Any], prefix: str, keys: set[str] | tuple[str, ...]) -> None:
        for k in data:
            if k not in keys:
                name = f"{prefix}.{k}" if prefix else k
                raise self.fail(name, f"unknown key (known: {', '.join(sorted(keys))})")

    def number(
        self,
        data: Mapping[str, Any],
        key: str,
        name: str,
        default: Any = None,
        positive: bool = False,
        nonneg: bool = False,
        maximum: float | None = None,
        minimum: float | None = None,
    ) -> float:
        if key not in data:
            if default is None:
                raise self.fail(name, "missing required value")
            return float(default)
        val = data[key]
        if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
            raise self.fail(name, f"expected a finite number, got {val!r}")
        if positive and val <= 0:
            raise self.fail(name, f"must be positive, got {val}")
        if nonneg and val < 0:
            raise self.fail(name, f"must not be negative, got {val}")
        if maximum is not None and val > maximum:
            raise self.fail(name, f"{val:g} is above the limit of {maximum:g}")
        if minimum is not None and val < minimum:
            raise self.fail(name, f"{val:g} is below the limit of {minimum:g}")
        return float(val)

    def integer(self, data: Mapping[str, Any], key: str, name: str, default: int) -> int:
        val = data.get(key, default)
        if isinstance(val, bool) or not isinstance(val, int):
            raise self.fail(name, f"expected an integer, got {val!r}")
        return int(val)

    def string(
        self,
        data: Mapping[str, Any],
        key: str,
        name: str,
        default: str | None = None,
        choices: tuple[str, ...] | None = None,
    ) -> str:
        if key not in data:
            if default is None:
                raise self.fail(name, "missing required value")
            return default
        val = data[key]
        if not isinstance(val, str):
            raise self.fail(name, f"expected a string, got {val!r}")
        if choices is not None and val not in choices:
            raise self.fail(name, f"{val!r} is not one of {', '.join(choices)}")
        return val

    def name(self, value: str, key: str) -> str:
        """``value`` when it is a safe name (:func:`quadgsl.scenario.limits.name_problem`)."""
        problem = lim.name_problem(value)
        if problem is not None:
            raise self.fail(key, f"{value!r} {problem}")
        return value

    def text(self, value: str, key: str, max_len: int | None = None) -> str:
        """``value`` when it holds no control character or surrogate (and fits ``max_len``)."""
        problem = lim.text_problem(value)
        if problem is not None:
            raise self.fail(key, problem)
        if max_len is not None and len(value) > max_len:
            raise self.fail(key, f"is {len(value)} characters long (at most {max_len})")
        return value

    def boolean(self, data: Mapping[str, Any], key: str, name: str, default: bool) -> bool:
        val = data.get(key, default)
        if not isinstance(val, bool):
            raise self.fail(name, f"expected true or false, got {val!r}")
        return val

    def vector(self, val: Any, name: str, n: int) -> tuple[float, ...]:
        if (
            not isinstance(val, list)
            or len(val) != n
            or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in val)
        ):
            raise self.fail(name, f"expected a list of {n} numbers, got {val!r}")
        if not all(math.isfinite(v) for v in val):
            raise self.fail(name, f"expected finite numbers, got {val!r}")
        return tuple(float(v) for v in val)


def _fields(cls: type) -> set[str]:
    """The field names of the dataclass ``cls`` (the keys its TOML table may hold)."""
    return {f.name for f in dataclasses.fields(cls)}


def _size(ck: _Checker, data: Mapping[str, Any]) -> tuple[float, float]:
    if "size" not in data:
        raise ck.fail("size", "missing required value [Lx, Ly]")
    lx, ly = ck.vector(data["size"], "size", 2)
    if lx <= 0 or ly <= 0:
        raise ck.fail("size", f"sizes must be positive, got [{lx:g}, {ly:g}]")
    if max(lx, ly) > lim.MAX_SIZE_M:
        raise ck.fail(
            "size", f"[{lx:g}, {ly:g}] has a side above the limit of {lim.MAX_SIZE_M:g} m"
        )
    return lx, ly


def _opening(ck: _Checker, data: Mapping[str, Any], key: str, size: tuple[float, float]) -> Opening:
    t = ck.table(data, key, required=True)
    ck.known(t, key, {"side", "start", "end"})
    side = ck.string(t, "side", f"{key}.side", choices=SIDES)
    wall = size[1] if side in ("west", "east") else size[0]
    start = ck.number(t, "start", f"{key}.start", default=0.0)
    end = ck.number(t, "end", f"{key}.end", default=wall)
    if not (0.0 <= start < end <= wall + 1e-9):
        raise ck.fail(
            f"{key}.start/end",
            f"need 0 <= start < end <= {wall:g} (the {side} wall), got {start:g}..{end:g}",
        )
    return Opening(side, start, min(end, wall))


def _openings(
    ck: _Checker, data: Mapping[str, Any], size: tuple[float, float]
) -> tuple[Opening, Opening]:
    """``(inlet, outlet)``: the ``[inlet]`` and ``[outlet]`` tables, which must not overlap."""
    inlet = _opening(ck, data, "inlet", size)
    outlet = _opening(ck, data, "outlet", size)
    if inlet.side == outlet.side and inlet.start < outlet.end and outlet.start < inlet.end:
        raise ck.fail("outlet", f"overlaps the inlet on the {inlet.side} wall (inlet = outlet)")
    return inlet, outlet


def _obstacles(ck: _Checker, data: Mapping[str, Any], size: tuple[float, float]) -> list[Box]:
    lx, ly = size
    obs_list = data.get("obstacles", [])
    if not isinstance(obs_list, list):
        raise ck.fail("obstacles", "expected an array of tables [[obstacles]]")
    obstacles = []
    for i, o in enumerate(obs_list):
        key = f"obstacles[{i}]"
        if not isinstance(o, dict):
            raise ck.fail(key, "expected a table")
        ck.known(o, key, _fields(Box))
        box = Box(
            cx=ck.number(o, "cx", f"{key}.cx"),
            cy=ck.number(o, "cy", f"{key}.cy"),
            sx=ck.number(o, "sx", f"{key}.sx", positive=True),
            sy=ck.number(o, "sy", f"{key}.sy", positive=True),
            sz=ck.number(o, "sz", f"{key}.sz", default=Box.sz, positive=True),
            yaw=ck.number(o, "yaw", f"{key}.yaw", default=0.0),
        )
        if not (0 <= box.cx <= lx and 0 <= box.cy <= ly):
            raise ck.fail(
                key, f"centre ({box.cx:g}, {box.cy:g}) is outside the arena {lx:g} x {ly:g}"
            )
        obstacles.append(box)
    return obstacles


def _meshes(ck: _Checker, data: Mapping[str, Any], base_dir: Path | None) -> list[Mesh]:
    mesh_list = data.get("meshes", [])
    if not isinstance(mesh_list, list):
        raise ck.fail("meshes", "expected an array of tables [[meshes]]")
    meshes = []
    for i, m in enumerate(mesh_list):
        key = f"meshes[{i}]"
        if not isinstance(m, dict):
            raise ck.fail(key, "expected a table")
        ck.known(m, key, {"path", "offset", "scale"})
        p = Path(ck.text(ck.string(m, "path", f"{key}.path"), f"{key}.path"))
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        if not p.is_file():
            raise ck.fail(f"{key}.path", f"STL file {str(p)!r} not found")
        ox, oy, oz = ck.vector(m.get("offset", [0.0, 0.0, 0.0]), f"{key}.offset", 3)
        scale = ck.number(m, "scale", f"{key}.scale", default=1.0, positive=True)
        meshes.append(Mesh(str(p.resolve()), (ox, oy, oz), scale))
    return meshes


def _source(
    ck: _Checker,
    data: Mapping[str, Any],
    size: tuple[float, float],
    height: float,
    obstacles: list[Box],
) -> Source:
    lx, ly = size
    s = ck.table(data, "source", required=True)
    ck.known(s, "source", _fields(Source))
    source = Source(
        x=ck.number(s, "x", "source.x"),
        y=ck.number(s, "y", "source.y"),
        z=ck.number(s, "z", "source.z", default=Source.z, nonneg=True),
        release_rate=ck.number(
            s,
            "release_rate",
            "source.release_rate",
            Source.release_rate,
            positive=True,
            maximum=lim.MAX_RELEASE_RATE,
        ),
        gas=ck.string(s, "gas", "source.gas", default=Source.gas, choices=GASES),
    )
    where = f"({source.x:g}, {source.y:g}, {source.z:g})"
    if not (0 < source.x < lx and 0 < source.y < ly and source.z < height):
        raise ck.fail("source", f"{where} is outside the arena {lx:g} x {ly:g} x {height:g}")
    for i, b in enumerate(obstacles):
        if b.contains_xy(source.x, source.y) and source.z < b.sz:
            raise ck.fail("source", f"{where} is inside obstacles[{i}]")
    return source


def _filaments(ck: _Checker, data: Mapping[str, Any], duration: float) -> FilamentParams:
    f = ck.table(data, "filaments")
    ck.known(f, "filaments", _fields(FilamentParams))
    fd = FilamentParams()
    fil = FilamentParams(
        ppm_center=ck.number(
            f,
            "ppm_center",
            "filaments.ppm_center",
            fd.ppm_center,
            positive=True,
            maximum=lim.MAX_PPM,
        ),
        sigma0=ck.number(
            f, "sigma0", "filaments.sigma0", fd.sigma0, positive=True, maximum=lim.MAX_SIGMA0_M
        ),
        gamma=ck.number(
            f, "gamma", "filaments.gamma", fd.gamma, nonneg=True, maximum=lim.MAX_GAMMA
        ),
        noise=ck.number(
            f, "noise", "filaments.noise", fd.noise, nonneg=True, maximum=lim.MAX_NOISE_M
        ),
        variable_rate=ck.boolean(
            f, "variable_rate", "filaments.variable_rate", default=fd.variable_rate
        ),
        dt=ck.number(
            f,
            "dt",
            "filaments.dt",
            fd.dt,
            positive=True,
            minimum=lim.MIN_FILAMENT_DT,
            maximum=lim.MAX_FILAMENT_DT,
        ),
    )
    if fil.dt > duration:
        raise ck.fail("filaments.dt", f"{fil.dt:g} s is longer than duration_s = {duration:g} s")
    return fil


def _starts(
    ck: _Checker, data: Mapping[str, Any], size: tuple[float, float], obstacles: list[Box]
) -> dict[str, tuple[float, float]]:
    lx, ly = size
    starts: dict[str, tuple[float, float]] = {}
    for k, v in ck.table(data, "starts").items():
        ck.name(k, f"starts.{k}")
        x, y = ck.vector(v, f"starts.{k}", 2)
        if not (0 <= x <= lx and 0 <= y <= ly):
            raise ck.fail(f"starts.{k}", f"({x:g}, {y:g}) is outside the arena {lx:g} x {ly:g}")
        for i, b in enumerate(obstacles):
            if b.contains_xy(x, y):
                raise ck.fail(f"starts.{k}", f"({x:g}, {y:g}) is inside obstacles[{i}]")
        starts[k] = (x, y)
    return starts


def _terrain(
    ck: _Checker, data: Mapping[str, Any], size: tuple[float, float]
) -> TerrainParams | None:
    if "terrain" not in data:
        return None
    lx, ly = size
    t = ck.table(data, "terrain")
    ck.known(t, "terrain", _fields(TerrainParams))
    td = TerrainParams()
    region = None
    if "region" in t:
        x0, y0, x1, y1 = ck.vector(t["region"], "terrain.region", 4)
        region = (x0, y0, x1, y1)
        if not (0 <= x0 < x1 <= lx and 0 <= y0 < y1 <= ly):
            raise ck.fail(
                "terrain.region",
                f"need 0 <= x0 < x1 <= {lx:g}, 0 <= y0 < y1 <= {ly:g}, got {list(region)}",
            )
    return TerrainParams(
        kind=ck.string(t, "kind", "terrain.kind", default=td.kind, choices=TERRAIN_KINDS),
        bump_height=ck.number(
            t, "bump_height", "terrain.bump_height", default=td.bump_height, nonneg=True
        ),
        bump_spacing=ck.number(
            t, "bump_spacing", "terrain.bump_spacing", default=td.bump_spacing, positive=True
        ),
        region=region,
        seed=ck.integer(t, "seed", "terrain.seed", default=td.seed),
    )


def scenario_from_dict(
    data: Mapping[str, Any],
    where: str = "<scenario>",
    base_dir: Path | None = None,
    default_name: str = "scenario",
) -> Scenario:
    """Validate parsed TOML ``data`` and build a :class:`Scenario`. ``where`` names the file in
    errors; ``base_dir`` resolves relative mesh paths."""
    ck = _Checker(where)
    ck.known(data, "", _TOP_KEYS)
    name = ck.name(ck.string(data, "name", "name", default=default_name), "name")
    description = ck.text(
        ck.string(data, "description", "description", default=""),
        "description",
        lim.DESCRIPTION_MAX,
    )
    size = _size(ck, data)
    height = ck.number(data, "height", "height", 3.0, positive=True, maximum=lim.MAX_HEIGHT_M)
    duration = ck.number(
        data, "duration_s", "duration_s", 300.0, positive=True, maximum=lim.MAX_DURATION_S
    )
    seed = ck.integer(data, "seed", "seed", default=0)
    inlet, outlet = _openings(ck, data, size)
    wind = parse_wind(ck, data, base_dir)
    obstacles = _obstacles(ck, data, size)
    meshes = _meshes(ck, data, base_dir)
    source = _source(ck, data, size, height, obstacles)
    fil = _filaments(ck, data, duration)
    starts = _starts(ck, data, size, obstacles)
    terrain = _terrain(ck, data, size)
    return Scenario(
        name=name,
        size=size,
        inlet=inlet,
        outlet=outlet,
        source=source,
        height=height,
        obstacles=tuple(obstacles),
        meshes=tuple(meshes),
        wind=wind,
        filaments=fil,
        duration_s=duration,
        starts=starts,
        seed=seed,
        terrain=terrain,
        description=description,
    )


def resolve_named_file(name_or_path: str | Path, folder: Path, suffix: str, what: str) -> Path:
    """A path to an existing file, or ``folder/NAME{suffix}`` for a bare shipped name; a clear
    QuadgslError (listing the shipped names) otherwise."""
    p = Path(name_or_path)
    if p.suffix == suffix or p.exists() or "/" in str(name_or_path):
        if not p.is_file():
            raise QuadgslError(f"{p}: {what} file not found")
        return p
    cand = folder / f"{name_or_path}{suffix}"
    if not cand.is_file():
        known = sorted(q.stem for q in folder.glob(f"*{suffix}"))
        raise QuadgslError(
            f"unknown {what} {str(name_or_path)!r} (shipped: {', '.join(known) or 'none'})"
        )
    return cand


def resolve_scenario_path(name_or_path: str | Path) -> Path:
    """A path to an existing file, or ``scenarios/NAME.toml`` for a bare name."""
    return resolve_named_file(name_or_path, SCENARIOS, ".toml", "scenario")


def parse_scenario(
    text: str,
    where: str = "<scenario>",
    base_dir: Path | None = None,
    default_name: str = "scenario",
) -> Scenario:
    """Parse and validate scenario TOML ``text``."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise QuadgslError(f"{where}: malformed TOML: {exc}") from None
    return scenario_from_dict(data, where, base_dir, default_name)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load and validate a scenario: a TOML path, or a bare name for ``scenarios/NAME.toml``."""
    p = resolve_scenario_path(name_or_path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise QuadgslError(f"{p}: cannot read scenario: {exc}") from None
    sc = parse_scenario(text, str(p), p.parent, default_name=p.stem)
    return dataclasses.replace(sc, path=str(p))


def save_scenario(scenario: Scenario, path: str | Path) -> Path:
    """Write ``scenario`` as TOML to ``path`` atomically; returns the path."""
    path = Path(path)
    text = scenario.to_toml()
    parse_scenario(text, str(path), path.parent)  # never write a file we could not read back
    with atomic_write(path, "w") as fh:
        fh.write(text)
    return path
