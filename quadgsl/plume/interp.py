"""Interpolation on the plume's regular grids: the time fold, time brackets and grid corners.

Grids are cell-centred (docs/design.md): cell ``(iy, ix)`` of side ``cell`` m has its centre at
``(origin_x + (ix + 0.5)·cell, origin_y + (iy + 0.5)·cell)``; arrays are indexed ``[iy, ix]`` and
flattened row-major (flat index ``iy·nx + ix``). Bilinear sampling is between the four nearest cell
centres and clamps at the border (a point beyond the outermost centres takes the border value).

Time: :func:`wrap_time` is the one fold of episode times into a stored span: ``t < 0`` clamps to 0;
``t > duration`` loops the stationary part ``[steady_from_s, duration]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

#: Float arrays of the samplers (m, s, m/s, ppm).
FloatArray = npt.NDArray[np.float64]
#: Index arrays (flat or per-axis grid indices).
IndexArray = npt.NDArray[np.intp]


def wrap_time(t: npt.ArrayLike, duration: float, steady_from_s: float) -> npt.NDArray[np.float64]:
    """Map times ``t`` (s, any shape) into ``[0, duration]``: clamp below 0, and loop
    ``[steady_from_s, duration]`` above ``duration``:
    ``t → steady_from_s + (t − steady_from_s) mod (duration − steady_from_s)``. When the loop is
    empty (``steady_from_s >= duration``) times clamp to ``duration``."""
    tt: FloatArray = np.maximum(np.asarray(t, dtype=np.float64), 0.0)
    period = duration - steady_from_s
    if period <= 0:
        return np.minimum(tt, duration)
    over = tt > duration
    if np.any(over):
        tt = tt.copy()
        tt[over] = steady_from_s + np.mod(tt[over] - steady_from_s, period)
    return tt


def time_bracket(times: npt.NDArray[np.float64], t: float) -> tuple[int, int, float]:
    """``(i0, i1, w)`` such that a value at ``t`` is ``(1-w)·a[i0] + w·a[i1]`` for samples ``a`` at
    increasing ``times (T,)`` s (clamped at the ends: ``w = 0`` there)."""
    n = len(times)
    if n == 1 or t <= times[0]:
        return 0, 0, 0.0
    if t >= times[-1]:
        return n - 1, n - 1, 0.0
    i1 = int(np.searchsorted(times, t, side="right"))
    i0 = i1 - 1
    w = (t - times[i0]) / (times[i1] - times[i0])
    return i0, i1, float(w)


def frame_coord(times: npt.NDArray[np.float64], tw: npt.NDArray[np.float64]) -> FloatArray:
    """Fractional frame index ``(N,)`` of the (already wrapped) times ``tw (N,)`` s in
    ``times (T,)``, clamped to ``[0, T − 1]`` (a division when the frames are evenly spaced)."""
    n = len(times)
    if n < 2:
        return np.zeros(len(tw))
    d = np.diff(times)
    out: FloatArray
    if np.allclose(d, d[0]):
        out = np.clip((tw - times[0]) / d[0], 0.0, n - 1.0)
    else:
        out = np.interp(tw, times, np.arange(n, dtype=np.float64))
    return out


def level_weights(
    levels: npt.NDArray[np.float64], z: npt.NDArray[np.float64]
) -> tuple[IndexArray, IndexArray, FloatArray]:
    """Linear interpolation between increasing ``levels (nz,)`` m at heights ``z (N,)`` m, clamped
    between the extreme levels: ``(iz0, iz1, w)`` with the value ``(1-w)·a[iz0] + w·a[iz1]``."""
    if len(levels) == 1:
        zero = np.zeros(len(z), dtype=np.intp)
        return zero, zero, np.zeros(len(z))
    zc = np.clip(z, levels[0], levels[-1])
    iz = np.clip(np.searchsorted(levels, zc, side="right") - 1, 0, len(levels) - 2)
    wz = (zc - levels[iz]) / (levels[iz + 1] - levels[iz])
    return iz, iz + 1, wz


def centre_coord(x: npt.ArrayLike, cell: float, n: int) -> FloatArray:
    """Fractional cell-centre index of world coordinates ``x`` (m, grid origin at 0) on an axis of
    ``n`` cells of ``cell`` m, clamped to ``[0, n − 1]``."""
    return np.clip(np.asarray(x, dtype=np.float64) / cell - 0.5, 0.0, n - 1.0)


def lower_corner(g: FloatArray, n: int) -> tuple[IndexArray, FloatArray]:
    """Lower corner index (at most ``n − 2``, so that ``i + 1`` exists when ``n > 1``) and the
    fraction towards the upper corner, of clamped fractional indices ``g``."""
    i = np.minimum(g.astype(np.intp), max(n - 2, 0))
    return i, g - i


def clamp_index(g: npt.NDArray[np.floating], n: int) -> IndexArray:
    """The cell holding each scaled coordinate ``g`` (a position divided by the cell size),
    clamped to ``[0, n − 1]``."""
    return np.clip(g.astype(np.intp), 0, n - 1)


class Bilinear(NamedTuple):
    """The four corners (flat indices ``iy·nx + ix``) and weights of bilinear interpolation."""

    i00: IndexArray
    i01: IndexArray
    i10: IndexArray
    i11: IndexArray
    w00: FloatArray
    w01: FloatArray
    w10: FloatArray
    w11: FloatArray

    def gather(self, flat: npt.NDArray[np.floating], base: IndexArray | int = 0) -> FloatArray:
        """Interpolated values ``(N,)`` of the flat grid ``flat`` at offset ``base`` (a frame or
        a level's start in a flattened stack of grids)."""
        return (
            self.w00 * flat[base + self.i00]
            + self.w01 * flat[base + self.i01]
            + self.w10 * flat[base + self.i10]
            + self.w11 * flat[base + self.i11]
        )


def bilinear_corners(gx: FloatArray, gy: FloatArray, nx: int, ny: int) -> Bilinear:
    """Bilinear corners and weights at clamped fractional cell-centre indices ``gx, gy (N,)`` on an
    ``(ny, nx)`` grid."""
    ix, fx = lower_corner(gx, nx)
    iy, fy = lower_corner(gy, ny)
    ix1 = np.minimum(ix + 1, nx - 1)
    iy1 = np.minimum(iy + 1, ny - 1)
    return Bilinear(
        iy * nx + ix,
        iy * nx + ix1,
        iy1 * nx + ix,
        iy1 * nx + ix1,
        (1 - fx) * (1 - fy),
        fx * (1 - fy),
        (1 - fx) * fy,
        fx * fy,
    )


def bilinear_weights(x: npt.ArrayLike, y: npt.ArrayLike, cell: float, nx: int, ny: int) -> Bilinear:
    """Bilinear corners and weights at world points ``x, y (N,)`` m on a cell-centred ``(ny, nx)``
    grid of ``cell`` m with its origin at 0 (clamped at the border)."""
    return bilinear_corners(centre_coord(x, cell, nx), centre_coord(y, cell, ny), nx, ny)


def sample_4d(
    grid: npt.NDArray[np.float32],
    times: FloatArray,
    levels: FloatArray,
    cell: float,
    p: FloatArray,
    tw: FloatArray,
) -> FloatArray:
    """Quadrilinear (t, z, y, x) interpolation of ``grid (T, nz, ny, nx)`` (frames at ``times``,
    heights ``levels`` m, cell-centred ``cell``-m cells from 0) at points ``p (N, 3)`` m and wrapped
    times ``tw (N,)`` s, clamped at every border: one gather of the 16 corners per point, reduced
    axis by axis."""
    nt, nz, ny, nx = grid.shape
    ix, fx = lower_corner(centre_coord(p[:, 0], cell, nx), nx)
    iy, fy = lower_corner(centre_coord(p[:, 1], cell, ny), ny)
    iz, _, fz = level_weights(levels, p[:, 2])
    it, ft = lower_corner(frame_coord(times, tw), nt)
    plane = ny * nx
    steps = [
        (nz * plane if nt > 1 else 0),
        (plane if nz > 1 else 0),
        (nx if ny > 1 else 0),
        (1 if nx > 1 else 0),
    ]
    offs = np.array(
        [
            a * steps[0] + b * steps[1] + c * steps[2] + d * steps[3]
            for a in (0, 1)
            for b in (0, 1)
            for c in (0, 1)
            for d in (0, 1)
        ]
    )
    base = ((it * nz + iz) * ny + iy) * nx + ix
    v = grid.ravel()[base[:, None] + offs[None, :]].reshape(-1, 2, 2, 2, 2)
    v = v[..., 0] + (v[..., 1] - v[..., 0]) * fx.astype(np.float32)[:, None, None, None]
    v = v[..., 0] + (v[..., 1] - v[..., 0]) * fy.astype(np.float32)[:, None, None]
    v = v[..., 0] + (v[..., 1] - v[..., 0]) * fz.astype(np.float32)[:, None]
    v = v[..., 0] + (v[..., 1] - v[..., 0]) * ft.astype(np.float32)
    out: FloatArray = v.astype(np.float64)
    return out


def cell_centres(n: int, cell: float, origin: float = 0.0) -> FloatArray:
    """Centres ``(n,)`` m of ``n`` cells of ``cell`` m along an axis starting at ``origin``."""
    return np.asarray(origin + (np.arange(n) + 0.5) * cell, dtype=np.float64)


__all__: Sequence[str] = [
    "Bilinear",
    "FloatArray",
    "IndexArray",
    "bilinear_corners",
    "bilinear_weights",
    "cell_centres",
    "centre_coord",
    "clamp_index",
    "frame_coord",
    "level_weights",
    "lower_corner",
    "sample_4d",
    "time_bracket",
    "wrap_time",
]
