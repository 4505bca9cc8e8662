"""GADEN's openings (its ``outlets_models``: doors, windows) found in 3-D, and their roles.

Every outlet STL is scanned over its whole height (:func:`scan_openings`): it is cut at levels
one cell apart from its bottom to its top (at most :data:`MAX_SCAN_LEVELS`), the union of the
cross-sections is its footprint and the levels that cut it give its vertical extent, so a window
at 1.2–1.8 m is found whatever the slice height of the arena. The footprint is projected on the
arena wall it is nearest to. An STL holding several pieces (all the windows of a building in one
file) gives one opening per connected piece, named ``STEM#1``, ``STEM#2``, ... west to east.

Roles (:func:`assign_roles`): GADEN lists every door and window as an outlet, its CFD case
decides where air enters. The roles come from, in this order: the user (``inlet`` / ``outlet``:
an opening's name, i.e. its STL file stem, or a wall side); the CFD wind (:func:`csv_inflow`: the
mean inward normal wind through the opening's own area and heights; the most inflow is the inlet,
the most outflow the outlet); else the opening nearest the gas source is the inlet and the one
farthest from it the outlet (so that a solved flow carries the gas across the arena); one opening
alone is the outlet and the opposite wall the inlet. A solved wind models one inlet and one
outlet; a CFD wind carries every opening, and each one's measured flow is reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from quadgsl import QuadgslError
from quadgsl.plume.gaden_geometry import Arena, RoomSlice, footprint, read_mesh
from quadgsl.plume.openfoam import read_csv_frame
from quadgsl.scenario import SIDES, Opening

#: Most cut levels per outlet STL (a 3 m door at 0.1 m cells needs 30; 16 levels still find any
#: opening taller than 1/16 of its mesh's height).
MAX_SCAN_LEVELS = 16
#: CSV files read to measure the flow through the openings (evenly spread over the series).
FLOW_FILES = 5
#: Mean normal speed (m/s) under which an opening counts as carrying no flow.
NO_FLOW = 1e-3

OPPOSITE = {"west": "east", "east": "west", "south": "north", "north": "south"}


@dataclass(frozen=True)
class GadenOpening:
    """One outlet STL seen from the arena: ``opening`` on the arena wall, its height range
    ``z0..z1`` (m above the floor), ``inflow`` (m/s, mean inward normal CFD wind; None without
    CSV or without CFD cells next to it) and its ``role``: "inlet", "outlet" (the scenario's),
    "inflow"/"outflow" (carried by the CFD wind only), "no-flow" or "unused" (no CFD wind)."""

    name: str
    path: Path
    opening: Opening
    z0: float
    z1: float
    inflow: float | None = None
    role: str = "unused"

    def as_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "stl": str(self.path),
            "side": self.opening.side,
            "start": self.opening.start,
            "end": self.opening.end,
            "z": [round(self.z0, 3), round(self.z1, 3)],
            "inflow": None if self.inflow is None else round(self.inflow, 4),
            "role": self.role,
        }


def _project(fp: np.ndarray, room: RoomSlice, arena: Arena) -> Opening | None:
    """The footprint ``fp`` (room grid) projected on the arena wall nearest its centre; None when
    it misses the arena's walls."""
    cell = room.cell
    ny, nx = arena.shape
    ys, xs = np.nonzero(fp)
    if len(xs) == 0:
        return None
    ax0, ax1 = xs.min() - arena.ix0, xs.max() - arena.ix0 + 1
    ay0, ay1 = ys.min() - arena.iy0, ys.max() - arena.iy0 + 1
    cxm, cym = 0.5 * (ax0 + ax1), 0.5 * (ay0 + ay1)
    dist = {"west": abs(cxm), "east": abs(cxm - nx), "south": abs(cym), "north": abs(cym - ny)}
    side = min(dist, key=lambda s: dist[s])
    a0, a1 = (ay0, ay1) if side in ("west", "east") else (ax0, ax1)
    n_along = ny if side in ("west", "east") else nx
    a0, a1 = max(0, a0), min(n_along, a1)
    if a1 <= a0:
        return None
    return Opening(side, round(float(a0) * cell, 6), round(float(a1) * cell, 6))


def scan_openings(outlet_paths: list[Path], room: RoomSlice, arena: Arena) -> list[GadenOpening]:
    """Every outlet STL that reaches the arena's walls, scanned over its height (module doc)."""
    out = []
    for p in outlet_paths:
        parts = _parts(read_mesh(p))
        for k, mesh in enumerate(parts):
            name = p.stem if len(parts) == 1 else f"{p.stem}#{k + 1}"
            go = _scan(mesh, name, p, room, arena)
            if go is not None:
                out.append(go)
    return out


def _parts(mesh: trimesh.Trimesh) -> list[trimesh.Trimesh]:
    """The connected pieces of an outlet STL (one file may hold several doors or windows),
    ordered west to east, then south to north."""
    merged = trimesh.Trimesh(vertices=mesh.vertices, faces=mesh.faces, process=True)
    parts = list(merged.split(only_watertight=False)) if len(merged.faces) else []
    if len(parts) <= 1:
        return [mesh]
    return sorted(parts, key=lambda m: (round(float(m.bounds[0][0]), 3), float(m.bounds[0][1])))


def _scan(
    mesh: trimesh.Trimesh, name: str, p: Path, room: RoomSlice, arena: Arena
) -> GadenOpening | None:
    """One outlet piece cut over its height and projected on the arena's walls (None: misses)."""
    shape = room.blocked.shape
    lo = max(float(mesh.bounds[0][2]), room.floor)
    hi = min(float(mesh.bounds[1][2]), room.ceiling)
    if hi <= lo:
        return None
    n = int(np.clip(math.ceil((hi - lo) / room.cell - 1e-6), 1, MAX_SCAN_LEVELS))
    dz = (hi - lo) / n
    fp = np.zeros(shape, bool)
    hit = []
    for k in range(n):
        z = lo + (k + 0.5) * dz
        f = footprint(mesh, z, room.origin, shape, room.cell)
        if f.any():
            fp |= f
            hit.append(z)
    op = _project(fp, room, arena) if hit else None
    if op is None:
        return None
    z0 = max(lo, min(hit) - 0.5 * dz) - room.floor
    z1 = min(hi, max(hit) + 0.5 * dz) - room.floor
    return GadenOpening(name, p, op, round(z0, 6), round(z1, 6))


def _frames(files: list[Path]) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(points, velocity)`` of up to :data:`FLOW_FILES` files spread evenly over the series."""
    idx = sorted(
        {int(round(i)) for i in np.linspace(0, len(files) - 1, min(FLOW_FILES, len(files)))}
    )
    out = []
    for i in idx:
        fr = read_csv_frame(files[i])
        out.append((fr.points, fr.velocity))
    return out


def csv_inflow(
    files: list[Path],
    openings: list[GadenOpening],
    arena: Arena,
    floor: float,
) -> list[float | None]:
    """The mean inward normal CFD wind (m/s) through each opening: over the CFD cell centres
    within the opening's span along its wall and its heights, from one CFD spacing outside the
    wall plane to two inside, and over up to :data:`FLOW_FILES` files. None where no cell centre
    lies there."""
    if not files or not openings:
        return [None] * len(openings)
    frames = _frames(files)
    pts0 = frames[0][0]
    d, _ = cKDTree(pts0).query(pts0, k=2)
    h = float(np.median(d[:, 1])) if len(pts0) > 1 else arena.cell
    lx, ly = arena.size
    ox, oy = arena.origin
    res: list[float | None] = []
    for go in openings:
        op = go.opening
        vals = []
        for pts, vel in frames:
            x, y, z = pts[:, 0] - ox, pts[:, 1] - oy, pts[:, 2] - floor
            along = y if op.side in ("west", "east") else x
            depth = {"west": x, "east": lx - x, "south": y, "north": ly - y}[op.side]
            nrm = {"west": vel[:, 0], "east": -vel[:, 0], "south": vel[:, 1], "north": -vel[:, 1]}
            sel = (
                (along >= op.start - 0.5 * h)
                & (along <= op.end + 0.5 * h)
                & (z >= go.z0 - 0.5 * h)
                & (z <= go.z1 + 0.5 * h)
                & (depth >= -h)
                & (depth <= 2 * h)
            )
            if sel.any():
                vals.append(float(nrm[op.side][sel].mean()))
        res.append(float(np.mean(vals)) if vals else None)
    return res


def _whole_wall(side: str, size: tuple[float, float]) -> Opening:
    return Opening(side, 0.0, size[1] if side in ("west", "east") else size[0])


def _pick(arg: str, ops: list[GadenOpening], flag: str) -> GadenOpening | str:
    """The opening called ``arg``, or the side ``arg`` (a str) when it names a wall."""
    for go in ops:
        if go.name == arg:
            return go
    if arg in SIDES:
        return arg
    names = ", ".join(go.name for go in ops) or "none"
    raise QuadgslError(
        f"{flag} {arg!r}: neither a wall ({'|'.join(SIDES)}) nor an opening ({names})"
    )


def _overlap(a: Opening, b: Opening) -> bool:
    return a.side == b.side and a.start < b.end and b.start < a.end


@dataclass(frozen=True)
class Roles:
    """The scenario's ``inlet`` and ``outlet``, every opening with its role, and what chose the
    inlet and the outlet (``chosen_by``: "--inlet/--outlet", "csv inflow", "source and distance",
    "width", "opposite wall")."""

    inlet: Opening
    outlet: Opening
    outlet_stl: Path | None
    openings: tuple[GadenOpening, ...]
    chosen_by: str


def _by_flow(ops: list[GadenOpening]) -> tuple[GadenOpening, GadenOpening] | None:
    """(most outflow, most inflow) when the CFD wind flows through the openings, else None."""
    flows = [(go.inflow, go) for go in ops if go.inflow is not None]
    if len(flows) < 2 or max(abs(f) for f, _ in flows) < NO_FLOW:
        return None
    flows.sort(key=lambda fg: fg[0])
    out, inn = flows[0], flows[-1]
    if out[0] > -NO_FLOW or inn[0] < NO_FLOW:
        return None
    return out[1], inn[1]


def _user(
    arg: str, ops: list[GadenOpening], flag: str, size: tuple[float, float], whole: bool
) -> tuple[GadenOpening | None, Opening]:
    """The opening or wall the user named: a wall is the whole wall (``whole``), else its widest
    opening (the whole wall when it has none)."""
    pick = _pick(arg, ops, flag)
    if isinstance(pick, GadenOpening):
        return pick, pick.opening
    on_side = sorted((go for go in ops if go.opening.side == pick), key=lambda g: -g.opening.width)
    if whole or not on_side:
        return None, _whole_wall(pick, size)
    return on_side[0], on_side[0].opening


def _dist(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def _auto(
    ops: list[GadenOpening], size: tuple[float, float], source: tuple[float, float] | None
) -> tuple[GadenOpening, GadenOpening | None, str]:
    """``(outlet, inlet, chosen_by)`` without the user: the CFD flow, else the opening nearest
    the source is the inlet and the one farthest from it the outlet, else width."""
    flow = _by_flow(ops)
    if flow:
        return flow[0], flow[1], "csv inflow"
    by_width = sorted(ops, key=lambda go: -go.opening.width)
    if len(ops) < 2 or source is None:
        return by_width[0], (by_width[1] if len(ops) > 1 else None), "width"
    src = source
    inn = min(by_width, key=lambda go: _dist(go.opening.centre(size), src))
    c_in = inn.opening.centre(size)
    rest = [go for go in by_width if go is not inn]
    out = max(rest, key=lambda go: _dist(go.opening.centre(size), c_in))
    return out, inn, "source and distance"


def assign_roles(
    ops: list[GadenOpening],
    inlet_arg: str | None,
    outlet_arg: str | None,
    size: tuple[float, float],
    source: tuple[float, float] | None = None,
) -> Roles:
    """The scenario's inlet and outlet among ``ops`` (rules in the module docstring); ``source``:
    the gas source ``(x, y)`` in the arena's frame."""
    if not ops:
        raise QuadgslError("no GADEN outlet reaches the arena's walls")
    auto_out, in_go, chosen = _auto(ops, size, source)
    out_go: GadenOpening | None = auto_out
    outlet = auto_out.opening
    inlet = in_go.opening if in_go is not None else None
    if outlet_arg is not None:
        out_go, outlet = _user(outlet_arg, ops, "--outlet", size, whole=False)
    if inlet_arg is not None:
        in_go, inlet = _user(inlet_arg, ops, "--inlet", size, whole=True)
    if outlet_arg is not None or inlet_arg is not None:
        chosen = "--inlet/--outlet"
    clash = inlet is not None and (
        (in_go is out_go and in_go is not None) or _overlap(inlet, outlet)
    )
    if clash and inlet_arg is None:  # re-choose the inlet around the user's outlet
        free = [go for go in ops if go is not out_go and not _overlap(go.opening, outlet)]
        c = source if source is not None else outlet.centre(size)
        pick = (min if source is not None else max)(
            free, key=lambda go: _dist(go.opening.centre(size), c), default=None
        )
        in_go, inlet = pick, (pick.opening if pick is not None else None)
    elif clash and outlet_arg is None and inlet is not None:  # the outlet around the user's inlet
        free = [go for go in ops if go is not in_go and not _overlap(go.opening, inlet)]
        c_in = inlet.centre(size)
        if free:
            out_go = max(free, key=lambda go: _dist(go.opening.centre(size), c_in))
            outlet = out_go.opening
    if inlet is None:
        inlet = _whole_wall(OPPOSITE[outlet.side], size)
        chosen = chosen if chosen == "--inlet/--outlet" else "opposite wall"
    if _overlap(inlet, outlet):
        raise QuadgslError(
            f"inlet {inlet.side} {inlet.start:g}..{inlet.end:g} m overlaps the outlet "
            f"{outlet.side} {outlet.start:g}..{outlet.end:g} m: choose another --inlet/--outlet"
        )
    stl = out_go.path if out_go is not None else None
    return Roles(inlet, outlet, stl, _roles(ops, in_go, out_go), chosen)


def _roles(
    ops: list[GadenOpening], in_go: GadenOpening | None, out_go: GadenOpening | None
) -> tuple[GadenOpening, ...]:
    out = []
    for go in ops:
        if go is in_go:
            role = "inlet"
        elif go is out_go:
            role = "outlet"
        elif go.inflow is None:
            role = "unused"
        elif go.inflow > NO_FLOW:
            role = "inflow"
        elif go.inflow < -NO_FLOW:
            role = "outflow"
        else:
            role = "no-flow"
        out.append(replace(go, role=role))
    return tuple(out)


__all__ = [
    "FLOW_FILES",
    "MAX_SCAN_LEVELS",
    "NO_FLOW",
    "GadenOpening",
    "Roles",
    "assign_roles",
    "csv_inflow",
    "scan_openings",
]
