"""The observation the policies see: a robot-centred ``(5, N, N)`` window of the navigation grid.

Channels (cell values; outside the map or never measured → 0 except the obstacle channel):

0. visits: ``min(P, visit_cap) / visit_cap`` with ``P`` the number of times the robot has been in
   the cell (its start counts once),
1. obstacles: 1 for a blocked cell or a cell outside the map, else 0,
2. concentration: ``log1p(c / conc_scale)`` of the newest measurement taken in that cell (ppm),
3. wind x (east) and 4. wind y (north) of the newest measurement there, divided by ``wind_scale``.

The robot is in the centre cell ``(N // 2, N // 2)``; row index grows northwards (``iy``) and
column eastwards (``ix``), as in the map.

Two options change the stack (both stored in the config, so checkpoints carry them):

- ``coarse = k > 0`` adds a second ``(5, N, N)`` window of ``k × k`` cells per pixel: the grid is
  cut into pixels aligned to cell ``(0, 0)`` (pixel ``(I, J)`` holds the cells ``I·k … I·k + k − 1``
  by ``J·k … J·k + k − 1``), and the window is the ``N × N`` pixels centred on the robot's pixel
  (``pos // k``): ``N·k`` cells, the whole of a 20–30 m map at ``k = 2``–4. A pixel pools its
  cells' channel values: visits the maximum, obstacles the fraction blocked (outside =
  blocked), concentration the maximum, wind the mean over the measured cells (visits > 0). The
  coarse channels follow the fine ones.
- ``blind = True`` drops the concentration and wind channels (of both windows): the network
  sees visits and obstacles only.

``ObsConfig.n_channels`` is the resulting channel count (5 by default). Same builder logic in
the batched environment (``env.GridEnv``) and the deployment builder
(``deploy.ObservationBuilder``).

Values are stored in ``ObsConfig.dtype`` (float16 by default: half the bytes to copy per window,
the precision the replay memory keeps anyway; relative rounding ≤ 2^-11 above 6.1e-5, absolute
≤ 3e-8 below). The environment returns windows of that dtype; the deployment builder returns
float32 windows holding the same rounded values, so the network sees identical inputs in
training, evaluation and deployment.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from quadgsl import QuadgslError
from quadgsl.io import DictRoundTrip

N_CHANNELS = 5
CH_VISITS, CH_OBSTACLE, CH_CONC, CH_WIND_X, CH_WIND_Y = range(N_CHANNELS)
#: the storage dtypes an ObsConfig accepts.
OBS_DTYPES = ("float16", "float32")


@dataclass(frozen=True)
class ObsConfig(DictRoundTrip):
    """How measurements become observation values (stored in every checkpoint)."""

    #: window side N (cells, odd): 31 cells = 15.5 m covers half of a 15 m arena in each direction.
    window: int = 31
    #: visit counts saturate here: beyond a few revisits more detail does not change the decision.
    visit_cap: int = 10
    #: ppm scale of the log1p concentration channel: resolves 0.1–100 ppm plumes (GADEN peaks
    #: ~10 ppm).
    conc_scale: float = 1.0
    #: m/s scale of the wind channels: indoor flows are 0.1–1 m/s.
    wind_scale: float = 1.0
    #: storage dtype of the window values: float16 halves the memory traffic of the batched windows.
    dtype: str = "float16"
    #: cells per pixel of a second, coarse window of the same side (0: none; 1–5): at N = 31,
    #: 2 reaches ±15.5 m around the robot, 4 ±31 m (a whole 30 m map from any cell of it).
    coarse: int = 0
    #: drop the concentration and wind channels (a policy that neither smells nor feels wind).
    blind: bool = False

    def __post_init__(self) -> None:
        if self.window < 3 or self.window % 2 == 0:
            raise QuadgslError(f"observation window must be odd and ≥ 3, got {self.window}")
        if self.dtype not in OBS_DTYPES:
            raise QuadgslError(f"observation dtype must be one of {OBS_DTYPES}, got {self.dtype!r}")
        if not 0 <= self.coarse <= 5:
            raise QuadgslError(
                f"observation coarse must be 0 (none) to 5 cells/pixel, got {self.coarse}"
            )

    @property
    def channels(self) -> tuple[int, ...]:
        """The channels kept of each window (all five; visits and obstacles when blind)."""
        return (CH_VISITS, CH_OBSTACLE) if self.blind else tuple(range(N_CHANNELS))

    @property
    def n_channels(self) -> int:
        """Channels of the observation: the kept channels of the fine (and coarse) window."""
        return len(self.channels) * (2 if self.coarse else 1)

    @property
    def pad(self) -> int:
        """Cells of "outside" padding the channel planes need around the map (the fine window's
        radius; at least ``k`` so that a pixel on the map's edge lies inside the planes)."""
        return max(self.radius, self.coarse)

    @property
    def plain(self) -> bool:
        """True for the single five-channel window (the observation is the fine crop itself)."""
        return not self.coarse and not self.blind

    def assemble(self, fine: np.ndarray, coarse: np.ndarray | None) -> np.ndarray:
        """The observation ``(B, n_channels, N, N)`` in the storage dtype from the fine windows
        ``(B, 5, N, N)`` and, with ``coarse``, the coarse windows ``(B, 5, N, N)``."""
        keep = list(self.channels)
        parts = [np.asarray(fine)[:, keep].astype(self.np_dtype, copy=False)]
        if self.coarse:
            if coarse is None:
                raise QuadgslError("a coarse observation needs the coarse window")
            parts.append(np.asarray(coarse)[:, keep].astype(self.np_dtype, copy=False))
        return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=1)

    def pool_blocks(self, blocks: np.ndarray) -> np.ndarray:
        """Pixel values ``(n, 5)`` in the storage dtype of cell blocks ``(n, 5, k, k)`` (values
        already rounded to the storage dtype; pooled in float32, one layout for every caller)."""
        x = np.ascontiguousarray(blocks, dtype=np.float32)
        out = np.empty((x.shape[0], N_CHANNELS), dtype=np.float32)
        out[:, CH_VISITS] = x[:, CH_VISITS].max(axis=(1, 2))
        out[:, CH_OBSTACLE] = x[:, CH_OBSTACLE].mean(axis=(1, 2))
        out[:, CH_CONC] = x[:, CH_CONC].max(axis=(1, 2))
        seen = (x[:, CH_VISITS] > 0).sum(axis=(1, 2)).astype(np.float32)
        wind = x[:, CH_WIND_X : CH_WIND_Y + 1].sum(axis=(2, 3))
        out[:, CH_WIND_X : CH_WIND_Y + 1] = wind / np.maximum(seen, 1.0)[:, None]
        return out.astype(self.np_dtype)

    @property
    def radius(self) -> int:
        """``N // 2``: cells from the centre to the window's edge."""
        return self.window // 2

    @property
    def np_dtype(self) -> np.dtype[np.floating[Any]]:
        """The storage dtype as a numpy dtype."""
        dt: np.dtype[np.floating[Any]] = np.dtype(self.dtype)
        return dt

    def quantize(self, values: ArrayLike) -> np.ndarray:
        """float32 copy of ``values`` rounded to the storage dtype (what the environment
        returns)."""
        return np.asarray(values, dtype=np.float32).astype(self.np_dtype).astype(np.float32)

    def visits_value(self, count: ArrayLike) -> np.ndarray:
        """Visits channel values (float32) of visit counts."""
        v: np.ndarray = np.minimum(count, self.visit_cap).astype(np.float32) / np.float32(
            self.visit_cap
        )
        return v

    def conc_value(self, c: ArrayLike) -> np.ndarray:
        """Concentration channel values (float32) of concentrations ``c`` (ppm)."""
        v: np.ndarray = np.log1p(
            np.maximum(np.asarray(c, dtype=np.float32), 0.0) / np.float32(self.conc_scale)
        )
        return v

    def wind_value(self, w: ArrayLike) -> np.ndarray:
        """Wind channel values (float32) of wind vectors ``w`` (m/s)."""
        v: np.ndarray = np.asarray(w, dtype=np.float32) / np.float32(self.wind_scale)
        return v
