"""Deployment observation builder: sparse measurement records → the policy's window.

On a robot the measurements arrive as ``(position (x, y) m, time s, concentration ppm, wind
(wx, wy) m/s)`` records at arbitrary places of a map of any size. They are appended to a growing
buffer; at each decision :meth:`ObservationBuilder.build` rasterises the records that fall in the
robot-centred window onto the navigation grid (newest record per cell wins; visits count the
records flagged ``visit=True``, one per arrival in a cell) and crops the obstacle layer from the
known occupancy grid (outside the map = obstacle). For the same history it equals the grid
environment's observation (tested).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from quadgsl import QuadgslError
from quadgsl.search.maps import free_headings
from quadgsl.search.obs import (
    CH_CONC,
    CH_OBSTACLE,
    CH_VISITS,
    CH_WIND_X,
    CH_WIND_Y,
    N_CHANNELS,
    ObsConfig,
)

#: a world position ``(x, y)`` m (further entries ignored).
Position = Sequence[float] | np.ndarray


class ObservationBuilder:
    """``ObservationBuilder(occupancy (ny, nx) bool, cell m, obs_cfg)``; world frame x east,
    y north, origin at the map's south-west corner."""

    _FIELDS = ("x", "y", "t", "c", "wx", "wy", "visit")

    def __init__(
        self,
        occupancy: np.ndarray,
        cell: float = 0.5,
        obs_cfg: ObsConfig = ObsConfig(),  # noqa: B008 (frozen)
    ) -> None:
        occ = np.asarray(occupancy, dtype=bool)
        if occ.ndim != 2 or occ.size == 0:
            raise QuadgslError(f"occupancy must be a non-empty 2-D grid, got shape {occ.shape}")
        self.occupancy, self.cell, self.cfg = occ, float(cell), obs_cfg
        #: Allowed moves ``(ny, nx, 8)`` bool of a clearance navigation grid (None: every move
        #: between free cells).
        self.moves: np.ndarray | None = None
        self._buf = np.zeros((64, len(self._FIELDS)), dtype=np.float64)
        self.n = 0

    def __len__(self) -> int:
        return self.n

    def add(
        self,
        position: Position,
        t: float,
        concentration: float,
        wind: ArrayLike,
        visit: bool = True,
    ) -> None:
        """Append one record (amortised O(1): the buffer doubles when full)."""
        if self.n == len(self._buf):
            self._buf = np.concatenate([self._buf, np.zeros_like(self._buf)])
        w = np.asarray(wind, dtype=float).ravel()
        self._buf[self.n] = (
            position[0],
            position[1],
            t,
            concentration,
            w[0],
            w[1],
            1.0 if visit else 0.0,
        )
        self.n += 1

    @property
    def records(self) -> np.ndarray:
        """``(n, 7)`` records ``[x, y, t, concentration, wx, wy, visit]`` in insertion order."""
        return self._buf[: self.n]

    def cell_of(self, position: Position) -> tuple[int, int]:
        """``(iy, ix)`` of a world position (may lie outside the map)."""
        return int(np.floor(position[1] / self.cell)), int(np.floor(position[0] / self.cell))

    def free_headings(self, position: Position) -> np.ndarray:
        """``(8,)`` bool: headings whose next cell is inside the map and free."""
        return free_headings(self.occupancy, self.cell_of(position), self.moves)

    def build(self, position: Position) -> np.ndarray:
        """The ``(C, N, N)`` float32 observation centred on the cell of ``position`` (``C =
        obs_cfg.n_channels``: the fine window, and the coarse one with ``obs_cfg.coarse``), its
        values rounded to ``obs_cfg.dtype`` as the grid environment stores them."""
        cfg = self.cfg
        N, r = cfg.window, cfg.radius
        cy, cx = self.cell_of(position)
        fine = cfg.quantize(self._raster(cy - r, cx - r, N))
        if cfg.plain:
            return fine
        coarse = None
        if cfg.coarse:
            k = cfg.coarse
            # the N × N pixels around the robot's pixel (pixels aligned to cell (0, 0))
            crop = cfg.quantize(self._raster((cy // k - r) * k, (cx // k - r) * k, N * k))
            blocks = crop.reshape(N_CHANNELS, N, k, N, k).transpose(1, 3, 0, 2, 4)
            pix = cfg.pool_blocks(blocks.reshape(N * N, N_CHANNELS, k, k))
            coarse = pix.reshape(N, N, N_CHANNELS).transpose(2, 0, 1)[None]
        out: np.ndarray = cfg.assemble(fine[None], coarse)[0].astype(np.float32)
        return out

    def _raster(self, row0: int, col0: int, N: int) -> np.ndarray:
        """The ``(5, N, N)`` float32 channel values of the ``N × N`` cells from cell
        ``(row0, col0)`` up."""
        cfg = self.cfg
        ny, nx = self.occupancy.shape
        obs = np.zeros((N_CHANNELS, N, N), dtype=np.float32)
        rows = row0 + np.arange(N)
        cols = col0 + np.arange(N)
        rin = (rows >= 0) & (rows < ny)
        cin = (cols >= 0) & (cols < nx)
        obst = np.ones((N, N), dtype=np.float32)
        obst[np.ix_(rin, cin)] = self.occupancy[np.ix_(rows[rin], cols[cin])]
        obs[CH_OBSTACLE] = obst
        if self.n == 0:
            return obs
        rec = self.records
        iy = np.floor(rec[:, 1] / self.cell).astype(np.int64) - row0
        ix = np.floor(rec[:, 0] / self.cell).astype(np.int64) - col0
        keep = (iy >= 0) & (iy < N) & (ix >= 0) & (ix < N)
        # inside the map only (a record outside the map has no cell)
        keep &= (iy + row0 >= 0) & (iy + row0 < ny) & (ix + col0 >= 0) & (ix + col0 < nx)
        if not keep.any():
            return obs
        sel = np.flatnonzero(keep)
        flat = iy[sel] * N + ix[sel]
        visits = np.bincount(flat, weights=rec[sel, 6], minlength=N * N).reshape(N, N)
        obs[CH_VISITS] = cfg.visits_value(visits)
        # newest per cell: order by (time, insertion), keep the last of each cell
        order = np.lexsort((sel, rec[sel, 2]))
        f_ord = flat[order][::-1]
        _, first = np.unique(f_ord, return_index=True)
        newest = sel[order][::-1][first]
        cells = flat[order][::-1][first]
        oy, ox = cells // N, cells % N
        obs[CH_CONC, oy, ox] = cfg.conc_value(rec[newest, 3].astype(np.float32))
        obs[CH_WIND_X, oy, ox] = cfg.wind_value(rec[newest, 4].astype(np.float32))
        obs[CH_WIND_Y, oy, ox] = cfg.wind_value(rec[newest, 5].astype(np.float32))
        return obs
