"""GADEN scenario folders generated in GADEN's own layout and formats (for tests and examples).

:func:`write_gaden_folder` writes ``cad_models/*.stl`` (the walls with their holes, inner walls,
one STL per opening), ``params/preproc_params.yaml`` and ``params/gaden_params.yaml`` (ROS 2
parameter files with ``$(var ...)`` substitutions, as GADEN's launch files use them),
``simulations/sim1.yaml`` and, with a wind, ``wind_simulations/wind/wind_at_cell_centers_i.csv``
(ParaView cell-centre exports on a 3-D lattice of cell centres). Everything is drawn in GADEN's
frame with the room's interior starting at ``origin``; openings are holes in the walls closed by
their own outlet STL, at their own heights. :data:`LAYOUTS` builds GADEN's test environments'
kinds: rooms with doors and windows at several heights, a maze, a snake, an empty room with a
zero wind.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from quadgsl.plume.openfoam import write_openfoam_csv

#: A wind: CFD cell centres ``(N, 3)`` m (GADEN frame) → velocities ``(N, 3)`` m/s at frame k.
WindFn = Callable[[np.ndarray, int], np.ndarray]


@dataclass(frozen=True)
class Aperture:
    """An opening in wall ``side``: along-wall interval ``start..end`` (m from the wall's south or
    west end of the interior), heights ``z0..z1`` (m above the floor), STL file stem ``name``."""

    name: str
    side: str
    start: float
    end: float
    z0: float = 0.0
    z1: float = 2.0


@dataclass(frozen=True)
class Layout:
    """A room: interior ``size`` (m), wall ``height``, ``apertures``, inner walls
    ``(x0, y0, x1, y1)`` (interior frame, full height), the ``source`` and the ``wind``."""

    size: tuple[float, float]
    apertures: tuple[Aperture, ...]
    inner: tuple[tuple[float, float, float, float], ...] = ()
    source: tuple[float, float, float] = (0.5, 0.5, 0.5)
    wind: WindFn | None = None
    height: float = 2.5
    extra_sim: dict[str, object] = field(default_factory=dict)


def _box(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> trimesh.Trimesh:
    ext = np.subtract(hi, lo)
    m = trimesh.creation.box(extents=ext)
    m.apply_translation(np.add(lo, hi) / 2)
    return trimesh.Trimesh(vertices=m.vertices, faces=m.faces, process=False)


def _wall(side: str, lay: Layout, t: float, holes: list[Aperture]) -> list[trimesh.Trimesh]:
    """The wall ``side`` (thickness ``t``, corners included on south/north) minus its holes."""
    lx, ly, h = lay.size[0], lay.size[1], lay.height
    n = ly if side in ("west", "east") else lx
    a_lo, a_hi = (0.0, n) if side in ("west", "east") else (-t, n + t)
    cuts = sorted(holes, key=lambda a: a.start)
    pieces: list[tuple[float, float, float, float]] = []  # (a0, a1, z0, z1)
    a = a_lo
    for hole in cuts:
        pieces.append((a, hole.start, 0.0, h))
        pieces += [(hole.start, hole.end, 0.0, hole.z0), (hole.start, hole.end, hole.z1, h)]
        a = hole.end
    pieces.append((a, a_hi, 0.0, h))
    out = []
    for a0, a1, z0, z1 in pieces:
        if a1 - a0 > 1e-9 and z1 - z0 > 1e-9:
            out.append(_slab(side, a0, a1, z0, z1, lx, ly, t))
    return out


def _slab(
    side: str, a0: float, a1: float, z0: float, z1: float, lx: float, ly: float, t: float
) -> trimesh.Trimesh:
    if side == "west":
        return _box((-t, a0, z0), (0.0, a1, z1))
    if side == "east":
        return _box((lx, a0, z0), (lx + t, a1, z1))
    if side == "south":
        return _box((a0, -t, z0), (a1, 0.0, z1))
    return _box((a0, ly, z0), (a1, ly + t, z1))


def _lattice(lay: Layout, spacing: float) -> np.ndarray:
    """CFD cell centres ``(N, 3)`` (interior frame) outside the inner walls."""
    xs = np.arange(spacing / 2, lay.size[0], spacing)
    ys = np.arange(spacing / 2, lay.size[1], spacing)
    zs = np.arange(spacing / 2, lay.height, spacing)
    g = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), -1).reshape(-1, 3)
    keep = np.ones(len(g), bool)
    for x0, y0, x1, y1 in lay.inner:
        keep &= ~((g[:, 0] > x0) & (g[:, 0] < x1) & (g[:, 1] > y0) & (g[:, 1] < y1))
    return g[keep]


def _yaml_list(items: list[str]) -> str:
    return "".join(f'      - "$(var pkg_dir)/scenarios/$(var scenario)/cad_models/{s}.stl"\n'
                   for s in items)  # fmt: skip


def write_gaden_folder(
    root: str | Path,
    name: str,
    lay: Layout,
    origin: tuple[float, float] = (1.0, 2.0),
    wall: float = 0.2,
    cell_size: str = "0.1",
    frames: int = 2,
    spacing: float = 0.2,
    sim_time: float = 4.0,
    gas_type: str = "0",
) -> Path:
    """Write the GADEN folder ``root/name`` of layout ``lay`` (module doc); ``cell_size`` and
    ``gas_type`` are written as given (YAML text). Returns the folder."""
    sd = Path(root) / name
    for sub in ("cad_models", "params", "simulations"):
        (sd / sub).mkdir(parents=True, exist_ok=True)
    shift = np.array([origin[0], origin[1], 0.0])
    walls = []
    for side in ("west", "east", "south", "north"):
        walls += _wall(side, lay, wall, [a for a in lay.apertures if a.side == side])
    for x0, y0, x1, y1 in lay.inner:
        walls.append(_box((x0, y0, 0.0), (x1, y1, lay.height)))
    mesh = trimesh.util.concatenate(walls)
    mesh.apply_translation(shift)
    mesh.export(sd / "cad_models" / f"{name}_walls.stl")  # type: ignore[no-untyped-call]
    lx, ly = lay.size
    for a in lay.apertures:
        m = _slab(a.side, a.start, a.end, a.z0, a.z1, lx, ly, wall)
        m.apply_translation(shift)
        m.export(sd / "cad_models" / f"{a.name}.stl")
    sx, sy, sz = lay.source
    (sd / "params" / "preproc_params.yaml").write_text(
        "gaden_preprocessing:\n  ros__parameters:\n"
        f"    cell_size: {cell_size}\n    models:\n" + _yaml_list([f"{name}_walls"])
        + "    outlets_models:\n" + _yaml_list([a.name for a in lay.apertures])
        + f"    empty_point_x: {sx + origin[0]}\n    empty_point_y: {sy + origin[1]}\n"
        f"    empty_point_z: {sz}\n"
        '    wind_files: "$(var pkg_dir)/scenarios/$(var scenario)/wind_simulations/'
        '$(var wind_sim_path)"\n'
    )  # fmt: skip
    (sd / "params" / "gaden_params.yaml").write_text(
        "gaden_filament_simulator:\n  ros__parameters:\n    wind_time_step: 1.0\n"
    )
    extra = "".join(f"{k}: {v}\n" for k, v in lay.extra_sim.items())
    (sd / "simulations" / "sim1.yaml").write_text(
        f"source_x: {sx + origin[0]}\nsource_y: {sy + origin[1]}\nsource_z: {sz}\n"
        f"sim_time: {sim_time}\ntime_step: 0.1\nnum_filaments_sec: 10\nvariable_rate: true\n"
        "ppm_filament_center: 10\nfilament_initial_std: 10\nfilament_growth_gamma: 10\n"
        f"filament_noise_std: 0.02\ngas_type: {gas_type}\ntemperature: 298\n"
        'wind_sim_path: "wind/wind_at_cell_centers"\n' + extra
    )
    if lay.wind is not None:
        pts = _lattice(lay, spacing) + shift
        for k in range(frames):
            write_openfoam_csv(
                sd / "wind_simulations" / "wind" / f"wind_at_cell_centers_{k}.csv",
                pts,
                lay.wind(pts, k),
                points_first=bool(k % 2),
            )
    return sd


def _uniform(u: float, v: float) -> WindFn:
    def wind(p: np.ndarray, k: int) -> np.ndarray:
        n = len(p)
        return np.stack([np.full(n, u * (1 + 0.05 * k)), np.full(n, v), np.zeros(n)], 1)

    return wind


def rooms() -> Layout:
    """Two rooms (an inner wall at x = 3 m with a 1 m door), a west and a south door, a north
    window at 1.2–1.8 m and an east window at 1.5–2.1 m; CFD air enters by the west door and
    leaves by the east window."""
    return Layout(
        size=(6.0, 4.0),
        apertures=(
            Aperture("door_west_outlet", "west", 0.5, 1.5, 0.0, 2.0),
            Aperture("door_south_outlet", "south", 4.2, 5.0, 0.0, 2.0),
            Aperture("window_north_outlet", "north", 4.0, 5.0, 1.2, 1.8),
            Aperture("window_east_outlet", "east", 2.5, 3.5, 1.5, 2.1),
        ),
        inner=((2.9, 0.0, 3.1, 1.5), (2.9, 2.5, 3.1, 4.0)),
        source=(1.0, 3.0, 0.5),
        wind=_uniform(0.4, 0.0),
    )


def maze() -> Layout:
    """A 10 m x 6 m maze of 0.2 m walls with 1 m passages, doors west and east, no wind."""
    return Layout(
        size=(10.0, 6.0),
        apertures=(
            Aperture("door_in_outlet", "west", 0.2, 1.2),
            Aperture("door_out_outlet", "east", 4.8, 5.8),
        ),
        inner=(
            (1.9, 0.0, 2.1, 4.5), (2.1, 4.5, 3.2, 4.7), (4.0, 1.2, 4.2, 6.0),
            (6.0, 0.0, 6.2, 2.5), (6.0, 3.5, 6.2, 4.8), (7.8, 1.2, 8.0, 6.0),
        ),
        source=(9.0, 1.0, 0.5),
    )  # fmt: skip


def snake() -> Layout:
    """A 10 m x 6 m serpentine: walls alternately from the south and the north wall, leaving
    1 m gaps at their ends; doors west and east, no wind."""
    return Layout(
        size=(10.0, 6.0),
        apertures=(
            Aperture("door_in_outlet", "west", 0.2, 1.2),
            Aperture("door_out_outlet", "east", 4.8, 5.8),
        ),
        inner=tuple(
            (x, 0.0 if i % 2 == 0 else 1.0, x + 0.2, 5.0 if i % 2 == 0 else 6.0)
            for i, x in enumerate((2.0, 4.0, 6.0, 8.0))
        ),
        source=(9.0, 1.0, 0.5),
    )


def empty_room() -> Layout:
    """An empty 10 m x 6 m room with a door at each end and an all-zero CFD wind."""
    return Layout(
        size=(10.0, 6.0),
        apertures=(
            Aperture("door_left_outlet", "west", 2.5, 3.5),
            Aperture("door_right_outlet", "east", 2.5, 3.5),
        ),
        source=(2.0, 3.0, 0.5),
        wind=lambda p, k: np.zeros((len(p), 3)),
    )


#: The generated kinds of GADEN's test environments.
LAYOUTS: dict[str, Callable[[], Layout]] = {
    "rooms": rooms,
    "maze": maze,
    "snake": snake,
    "empty_room": empty_room,
}

__all__ = ["LAYOUTS", "Aperture", "Layout", "WindFn", "write_gaden_folder"]
