"""External CFD wind: the cell-centre CSV files ParaView exports from an OpenFOAM case.

GADEN users run OpenFOAM, then ParaView's "Cell Centers" filter and "Save Data" as CSV, one file per
time instant ``NAME_i.csv`` (``i = 0, 1, ...``). Each file has one header line naming the columns —
``U:0,U:1,U:2,Points:0,Points:1,Points:2`` (or Points first, possibly quoted, possibly with extra
columns such as ``p``; ParaView 5.10+ writes ``U_0`` instead of ``U:0``, accepted too) — and one
row per CFD cell centre. :func:`read_openfoam_series` regrids the scattered cell centres of one
horizontal slice onto a regular grid of square cells and returns a :class:`WindSeries`.

Frames: the CSV's own frame (metres). Obstacles are the grid cells with no CFD cell centre within
``max_distance`` (OpenFOAM meshes have no cells inside obstacles).
"""

from __future__ import annotations

import csv
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

from quadgsl import QuadgslError
from quadgsl.io import atomic_write
from quadgsl.plume.interp import FloatArray, IndexArray, cell_centres
from quadgsl.plume.windseries import WindSeries

#: Barycentric interpolation of grid points in a triangulation: ``(inside (M,) bool,
#: vertex ids (K, 3), weights (K, 3))`` for the K queries inside.
Barycentric = tuple[npt.NDArray[np.bool_], IndexArray, FloatArray]

#: Columns read from every file (x/y velocity and position are required; z is optional).
REQUIRED = ("U:0", "U:1", "Points:0", "Points:1")
OPTIONAL = ("U:2", "Points:2")

#: Fastest CFD velocity accepted (m/s): indoor and wind-tunnel cases stay far below it, so a
#: larger value is a corrupt or unit-confused export.
MAX_CSV_SPEED = 100.0

_SUFFIX = re.compile(r"^(?P<stem>.*)_(?P<i>\d+)\.csv$", re.IGNORECASE)


@dataclass(frozen=True)
class CsvFrame:
    """One file's data: ``points (N, 3)`` m (z = 0 when absent) and ``velocity (N, 3)`` m/s."""

    path: Path
    points: FloatArray
    velocity: FloatArray


def _canonical(name: str) -> str:
    """``' "U_0" '`` → ``U:0``; other names are returned stripped."""
    n = name.strip().strip('"').strip("'").strip()
    m = re.fullmatch(r"(U|Points)[:_](\d)", n)
    return f"{m.group(1)}:{m.group(2)}" if m else n


def read_csv_frame(path: str | Path) -> CsvFrame:
    """Read one ParaView cell-centre CSV. Missing column → ``QuadgslError`` naming the file and
    the column; unreadable numbers → ``QuadgslError`` naming the file."""
    path = Path(path)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            header = next(csv.reader(fh), None)
    except OSError as exc:
        raise QuadgslError(f"{path}: cannot read wind CSV: {exc}") from None
    except UnicodeDecodeError:
        raise QuadgslError(f"{path}: wind CSV is not text") from None
    if not header:
        raise QuadgslError(f"{path}: empty wind CSV (no header line)")
    names = [_canonical(h) for h in header]
    for name in REQUIRED:
        if name not in names:
            raise QuadgslError(f"{path}: missing column {name} (have: {', '.join(names)})")
    cols = [names.index(c) for c in REQUIRED] + [
        names.index(c) if c in names else -1 for c in OPTIONAL
    ]
    use = sorted({c for c in cols if c >= 0})
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=use, ndmin=2, dtype=np.float64)
    except (ValueError, IndexError) as exc:
        raise QuadgslError(f"{path}: malformed wind CSV: {exc}") from None
    if data.shape[0] == 0:
        raise QuadgslError(f"{path}: wind CSV has no data rows")
    pos = {c: use.index(c) for c in use}

    def col(k: int) -> FloatArray:
        return data[:, pos[k]] if k >= 0 else np.zeros(len(data))

    ux, uy, px, py, uz, pz = (col(c) for c in cols)
    _check_values(path, data, [names[c] for c in use])
    return CsvFrame(path, np.stack([px, py, pz], 1), np.stack([ux, uy, uz], 1))


def _check_values(path: Path, data: FloatArray, names: list[str]) -> None:
    """Refuse non-finite numbers and velocities above :data:`MAX_CSV_SPEED`, naming the file, the
    data row (1 = the first after the header) and the column."""
    bad = ~np.isfinite(data)
    vel = np.array([_canonical(n).startswith("U:") for n in names])
    fast = np.zeros_like(bad)
    fast[:, vel] = np.abs(np.where(bad[:, vel], 0.0, data[:, vel])) > MAX_CSV_SPEED
    for what, m in (("non-finite value", bad), ("velocity above the limit", fast)):
        if m.any():
            r, c = (int(i) for i in np.argwhere(m)[0])
            limit = f" of {MAX_CSV_SPEED:g} m/s" if what.startswith("velocity") else ""
            raise QuadgslError(
                f"{path}: row {r + 1}, column {names[c]}: {what}{limit}: {data[r, c]!r} "
                f"({int(m.sum())} such values)"
            )


def series_files(source: str | Path | Sequence[str | Path]) -> list[Path]:
    """The files of a series ordered by their integer suffix ``i`` of ``NAME_i.csv``.

    ``source``: a list of files; one ``.csv`` file; a prefix ``dir/NAME`` (files
    ``dir/NAME_i.csv``); or a directory holding one series.
    """
    if isinstance(source, (list, tuple)):
        files = [Path(p) for p in source]
    else:
        assert isinstance(source, (str, Path))
        src = Path(source)
        if src.is_dir():
            files = sorted(src.glob("*.csv"))
            stems = {m.group("stem") for f in files if (m := _SUFFIX.match(f.name))}
            if len(stems) > 1:
                raise QuadgslError(
                    f"{src}: several wind series in one folder ({', '.join(sorted(stems))}); "
                    "give the prefix"
                )
        elif src.suffix.lower() == ".csv" and src.is_file():
            files = [src]
        else:
            files = sorted(src.parent.glob(f"{src.name}_*.csv"))
            files = [
                f for f in files if (m := _SUFFIX.match(f.name)) and m.group("stem") == src.name
            ]
    if not files:
        raise QuadgslError(f"{source}: no wind CSV files (expected NAME_0.csv, NAME_1.csv, ...)")

    def key(p: Path) -> tuple[int, str]:
        m = _SUFFIX.match(p.name)
        return (int(m.group("i")) if m else -1, p.name)

    return sorted(files, key=key)


def _slice(frame: CsvFrame, height: float | None) -> IndexArray:
    """Row indices of the points of the horizontal layer nearest ``height`` (all rows when
    ``height`` is None or the data are flat). OpenFOAM meshes (snappyHexMesh) are not layered
    exactly: the band is half the median 3-D spacing of the cell centres around ``height`` (widened
    to one spacing when empty), and of points sharing an (x, y) the one nearest ``height`` is
    kept."""
    z = frame.points[:, 2]
    if height is None or np.ptp(z) < 1e-9:
        return np.arange(len(z))
    d, _ = cKDTree(frame.points).query(frame.points, k=2)
    spacing = float(np.median(d[:, 1]))
    dz = np.abs(z - height)
    rows = np.nonzero(dz <= 0.5 * spacing + 1e-9)[0]
    if len(rows) < 3:
        rows = np.nonzero(dz <= spacing + 1e-9)[0]
    if len(rows) < 3:
        raise QuadgslError(
            f"{frame.path}: no cell centres near z = {height:g} m "
            f"(z spans {z.min():g}..{z.max():g} m)"
        )
    rows = rows[np.argsort(dz[rows], kind="stable")]
    key = np.round(frame.points[rows, :2] / max(1e-3 * spacing, 1e-9)).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    return np.sort(rows[first])


def _barycentric(pts: FloatArray, q: FloatArray) -> Barycentric | None:
    """Delaunay triangulation of ``pts (N, 2)`` and the barycentric weights of the queries
    ``q (M, 2)`` inside it: ``(inside (M,) bool, vertex ids (K, 3), weights (K, 3))``, or None for
    degenerate layouts. (matplotlib's trapezoid-map finder: fast and robust when queries sit
    exactly on data points or edges, where scipy's ``find_simplex`` can be very slow.)"""
    import matplotlib.tri as mtri  # matplotlib is heavy; only the linear CSV import needs it

    try:
        tri = mtri.Triangulation(pts[:, 0], pts[:, 1])
        simp = np.asarray(tri.get_trifinder()(q[:, 0], q[:, 1]))
    except (ValueError, RuntimeError):  # collinear or duplicate points
        return None
    inside = simp >= 0
    ids = tri.triangles[simp[inside]]
    a, b, c = pts[ids[:, 0]], pts[ids[:, 1]], pts[ids[:, 2]]
    p = q[inside]
    det = (b[:, 1] - c[:, 1]) * (a[:, 0] - c[:, 0]) + (c[:, 0] - b[:, 0]) * (a[:, 1] - c[:, 1])
    ok = np.abs(det) > 1e-15
    det = np.where(ok, det, 1.0)
    w0 = (
        (b[:, 1] - c[:, 1]) * (p[:, 0] - c[:, 0]) + (c[:, 0] - b[:, 0]) * (p[:, 1] - c[:, 1])
    ) / det
    w1 = (
        (c[:, 1] - a[:, 1]) * (p[:, 0] - c[:, 0]) + (a[:, 0] - c[:, 0]) * (p[:, 1] - c[:, 1])
    ) / det
    bary = np.stack([w0, w1, 1 - w0 - w1], 1)
    if not ok.all():  # flat triangles: nearest instead
        keep = np.nonzero(inside)[0][ok]
        inside = np.zeros(len(q), bool)
        inside[keep] = True
        ids, bary = ids[ok], bary[ok]
    return inside, ids, bary


def _regular_grid(
    pts: FloatArray,
    spacing: float,
    cell: float,
    origin: tuple[float, float] | None,
    size: tuple[float, float] | None,
) -> tuple[tuple[float, float], int, int, FloatArray]:
    """``(origin, nx, ny, centres (ny·nx, 2))`` of the regular grid of ``cell`` m; a missing
    ``origin``/``size`` is the bounding box of ``pts (N, 2)`` grown by half the CFD spacing."""
    if origin is None or size is None:
        lo = pts.min(axis=0) - 0.5 * spacing
        hi = pts.max(axis=0) + 0.5 * spacing
        origin = (float(lo[0]), float(lo[1])) if origin is None else origin
        size = (float(hi[0] - origin[0]), float(hi[1] - origin[1])) if size is None else size
    nx, ny = max(1, int(round(size[0] / cell))), max(1, int(round(size[1] / cell)))
    gx, gy = np.meshgrid(cell_centres(nx, cell, origin[0]), cell_centres(ny, cell, origin[1]))
    return origin, nx, ny, np.stack([gx.ravel(), gy.ravel()], 1)


def read_openfoam_series(
    source: str | Path | Sequence[str | Path],
    cell: float,
    dt: float,
    height: float | None = None,
    origin: tuple[float, float] | None = None,
    size: tuple[float, float] | None = None,
    method: str = "linear",
    max_distance: float | None = None,
) -> WindSeries:
    """Read a series of ParaView cell-centre CSVs and regrid it onto ``cell``-metre cells.

    ``dt``: the time between consecutive files (s); frame ``k`` (k-th smallest suffix) is at
    ``k·dt``. ``height``: keep the layer of CFD cell centres nearest this z (m) (None: all points,
    for 2-D data). ``origin``/``size``: the regular grid's SW corner and extent (m, CSV frame);
    default: the bounding box of the points grown by half the CFD spacing. ``method``: "linear"
    (barycentric in the Delaunay triangulation of the slice, nearest outside its hull) or
    "nearest". ``max_distance``: grid cells farther than this from every CFD cell centre are
    obstacles (default: the larger of ``cell`` and the CFD spacing). Returns a
    :class:`WindSeries` whose ``origin`` is ``origin``.
    """
    if not cell > 0 or not dt > 0:
        raise QuadgslError(f"wind CSV import: cell and dt must be positive, got {cell}, {dt}")
    if method not in ("linear", "nearest"):
        raise QuadgslError(f"wind CSV import: method must be linear|nearest, got {method!r}")
    files = series_files(source)
    first = read_csv_frame(files[0])
    keep = _slice(first, height)
    pts = first.points[keep, :2]
    tree = cKDTree(pts)
    d, _ = tree.query(pts, k=2)
    spacing = float(np.median(d[:, 1])) if len(pts) > 1 else cell
    origin, nx, ny, q = _regular_grid(pts, spacing, cell, origin, size)
    dist, near = tree.query(q)
    limit = max(cell, spacing) if max_distance is None else float(max_distance)
    mask = (dist > limit).reshape(ny, nx)
    weights = _barycentric(pts, q) if method == "linear" and len(pts) >= 3 else None
    u = np.zeros((len(files), ny, nx), np.float32)
    v = np.zeros_like(u)
    for k, f in enumerate(files):
        fr = first if k == 0 else read_csv_frame(f)
        if k > 0 and (
            len(fr.points) != len(first.points)
            or not np.allclose(fr.points, first.points, atol=1e-6)
        ):
            raise QuadgslError(f"{f}: cell centres differ from those of {files[0].name}")
        vel = fr.velocity[keep, :2]
        val = vel[near]
        if weights is not None:
            inside, idx, bary = weights
            val[inside] = np.einsum("nk,nkc->nc", bary, vel[idx])
        val[mask.ravel()] = 0.0
        u[k] = val[:, 0].reshape(ny, nx)
        v[k] = val[:, 1].reshape(ny, nx)
    times = dt * np.arange(len(files))
    return WindSeries(times, u, v, cell, (float(origin[0]), float(origin[1])), mask)


def write_openfoam_csv(
    path: str | Path,
    points: npt.ArrayLike,
    velocity: npt.ArrayLike,
    points_first: bool = False,
    extra: dict[str, npt.ArrayLike] | None = None,
) -> Path:
    """Write one ParaView-style cell-centre CSV (for tests and for exporting our own wind):
    ``points (N, 3)`` m, ``velocity (N, 3)`` m/s, ``extra`` columns ``(N,)`` by name; quoted
    headers as ParaView writes them."""
    pts = np.asarray(points, float).reshape(-1, 3)
    vel = np.asarray(velocity, float).reshape(-1, 3)
    ucols = ['"U:0"', '"U:1"', '"U:2"']
    pcols = ['"Points:0"', '"Points:1"', '"Points:2"']
    blocks = [pcols, ucols] if points_first else [ucols, pcols]
    arrays = [pts, vel] if points_first else [vel, pts]
    header = blocks[0] + blocks[1]
    data = np.concatenate(arrays, 1)
    for name, col in (extra or {}).items():
        header.append(f'"{name}"')
        data = np.concatenate([data, np.asarray(col, float).reshape(-1, 1)], 1)
    with atomic_write(path, "w") as fh:
        fh.write(",".join(header) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.6g")
    return Path(path)


__all__ = [
    "MAX_CSV_SPEED",
    "CsvFrame",
    "read_csv_frame",
    "read_openfoam_series",
    "series_files",
    "write_openfoam_csv",
]
