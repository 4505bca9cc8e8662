"""GADEN's openings (its ``outlets_models``: doors, windows) found in 3-D, and their roles.

Every outlet STL is scanned over its whole height (:func:`scan_openings`): it is cut at levels
one cell apart from its bottom to its top (at most :data:`MAX_SCAN_LEVELS`), the union of the
cross-sections is its footprint and the levels that cut it give its vertical extent, so a window
at 1.2–1.8 m is found whatever the slice height of the arena. The footprint is projected on the
arena wall it is nearest to.

Roles (:func:`assign_roles`): GADEN lists every door and window as an outlet, its CFD case
decides where air enters. The roles come from, in this order: the user (``inlet`` / ``outlet``:
an opening's name, i.e. its STL file stem, or a wall side); the CFD wind (:func:`csv_inflow`: the
mean inward normal wind through the opening's own area and heights; the most inflow is the inlet,
the most outflow the outlet); the widest opening is the outlet and the second widest the inlet;
one opening alone makes the opposite wall the inlet. A solved wind models one inlet and one
outlet; a CFD wind carries every opening, and each one's measured flow is reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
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
    shape = room.blocked.shape
    out = []
    for p in outlet_paths:
        mesh = read_mesh(p)
        lo = max(float(mesh.bounds[0][2]), room.floor)
        hi = min(float(mesh.bounds[1][2]), room.ceiling)
        if hi <= lo:
            continue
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
            continue
        z0 = max(lo, min(hit) - 0.5 * dz) - room.floor
        z1 = min(hi, max(hit) + 0.5 * dz) - room.floor
        out.append(GadenOpening(p.stem, p, op, round(z0, 6), round(z1, 6)))
    return out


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
    inlet and the outlet (``chosen_by``: "--inlet/--outlet", "csv inflow", "width", "opposite
    wall")."""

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


def assign_roles(
    ops: list[GadenOpening],
    inlet_arg: str | None,
    outlet_arg: str | None,
    size: tuple[float, float],
) -> Roles:
    """The scenario's inlet and outlet among ``ops`` (rules in the module docstring)."""
    if not ops:
        raise QuadgslError("no GADEN outlet reaches the arena's walls")
    by_width = sorted(ops, key=lambda go: -go.opening.width)
    flow = _by_flow(ops)
    chosen = "csv inflow" if flow else "width"
    out_go: GadenOpening | None = flow[0] if flow else by_width[0]
    if outlet_arg is not None:
        pick = _pick(outlet_arg, ops, "--outlet")
        on_side = [go for go in by_width if isinstance(pick, str) and go.opening.side == pick]
        out_go = pick if isinstance(pick, GadenOpening) else (on_side[0] if on_side else None)
        chosen = "--inlet/--outlet"
    outlet = out_go.opening if out_go is not None else _whole_wall(str(pick), size)
    rest = [go for go in (by_width if not flow else [flow[1]] + by_width) if go is not out_go]
    in_go: GadenOpening | None = next((go for go in rest if not _overlap(go.opening, outlet)), None)
    if inlet_arg is not None:
        ipick = _pick(inlet_arg, ops, "--inlet")
        in_go = ipick if isinstance(ipick, GadenOpening) else None
        inlet = in_go.opening if in_go is not None else _whole_wall(str(ipick), size)
        chosen = "--inlet/--outlet"
    elif in_go is not None:
        inlet = in_go.opening
    else:
        inlet = _whole_wall(OPPOSITE[outlet.side], size)
        chosen = "opposite wall" if chosen == "width" else chosen
    if _overlap(inlet, outlet):
        raise QuadgslError(
            f"inlet {inlet.side} {inlet.start:g}..{inlet.end:g} m overlaps the outlet "
            f"{outlet.side} {outlet.start:g}..{outlet.end:g} m: choose another --inlet/--outlet"
        )
    return Roles(inlet, outlet, out_go.path if out_go else None, _roles(ops, in_go, out_go), chosen)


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
