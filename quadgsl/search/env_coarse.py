"""The coarse window's planes of the batched environment (``ObsConfig.coarse = k``), and the
environment's optional state entries (coarse planes, per-episode concentration and sensor-noise
gains) and their draws.

The navigation grid is cut into ``k × k``-cell pixels aligned to cell ``(0, 0)`` of each
environment's (transformed) ``S × S`` grid: ``Sp = ceil(S / k)`` pixels a side, padded by
``R = N // 2`` pixels of "outside". A pixel's values are pooled from the fine channel planes
(:meth:`~quadgsl.search.obs.ObsConfig.pool_blocks`) when a measurement lands in one of its cells,
so an observation only copies the robot's ``N × N`` pixel window, as for the fine window.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from quadgsl import QuadgslError
from quadgsl.search.obs import CH_OBSTACLE, N_CHANNELS, ObsConfig


def check_stack(
    obstacle_tpl: np.ndarray, coarse_tpl: np.ndarray | None, s: int, obs: ObsConfig
) -> None:
    """QuadgslError when a map stack's templates were built for another observation window."""
    if obstacle_tpl.shape[-1] != s + 2 * obs.pad or (obs.coarse and coarse_tpl is None):
        raise QuadgslError("the map stack was built for another observation window")


def reset_pixels(env: Any, idx: np.ndarray, map_id: np.ndarray, tf: np.ndarray) -> None:
    """Coarse planes of envs ``idx`` at an episode start: empty, the map's obstacle pixels."""
    env.cplanes[idx] = 0.0
    env.cplanes[idx, CH_OBSTACLE] = env.stack.coarse_tpl[map_id, tf]


def draw_gains(env: Any, idx: np.ndarray) -> None:
    """The per-episode factors of envs ``idx`` at an episode start, each log-uniform in its
    range when one is set (training only): the concentration gain (``env.gain_range``), then
    the sensor-noise gain (``env.sensors.noise_range``), both from ``env.rng``."""
    sensors = env.sensors
    draws = [(env.gain_range, env.conc_gain)]
    if sensors is not None:
        draws.append((sensors.noise_range, sensors.noise_gain))
    for bounds, out in draws:
        if bounds is not None:
            lo, hi = np.log(bounds)
            out[idx] = np.exp(env.rng.uniform(lo, hi, size=idx.size))


def extra_state(env: Any) -> dict[str, np.ndarray]:
    """The optional state arrays of a ``GridEnv``: ``cplanes`` (coarse window),
    ``conc_gain`` and ``noise_gain`` (per-episode gains drawn)."""
    out = {}
    if env.cplanes is not None:
        out["cplanes"] = env.cplanes.copy()
    if env.gain_range is not None:
        out["conc_gain"] = env.conc_gain.copy()
    if env.sensors is not None and env.sensors.noise_range is not None:
        out["noise_gain"] = env.sensors.noise_gain.copy()
    return out


def set_extra_state(env: Any, state: dict[str, np.ndarray]) -> None:
    """Restore the entries of :func:`extra_state` present in ``state``."""
    if "cplanes" in state and env.cplanes is not None:
        env.cplanes[...] = np.asarray(state["cplanes"])
    if "conc_gain" in state:
        env.conc_gain[...] = np.asarray(state["conc_gain"])
    if "noise_gain" in state and env.sensors is not None:
        env.sensors.noise_gain[...] = np.asarray(state["noise_gain"])


def coarse_template(
    obstacle_tpl: np.ndarray, pad: int, s: int, obs: ObsConfig
) -> np.ndarray | None:
    """The coarse planes' obstacle channel ``(M, 8, Sp + 2R, Sp + 2R)`` from the fine obstacle
    templates ``(M, 8, S + 2·pad, S + 2·pad)`` (None without a coarse window)."""
    k = obs.coarse
    if not k:
        return None
    M, T = obstacle_tpl.shape[:2]
    sp, R = -(-s // k), obs.radius
    cells = obstacle_tpl[:, :, pad : pad + sp * k, pad : pad + sp * k]
    blocks = np.zeros((M * T * sp * sp, N_CHANNELS, k, k), dtype=np.float32)
    blocks[:, CH_OBSTACLE] = (
        cells.reshape(M, T, sp, k, sp, k).transpose(0, 1, 2, 4, 3, 5).reshape(-1, k, k)
    )
    tpl = np.ones((M, T, sp + 2 * R, sp + 2 * R), dtype=obs.np_dtype)
    tpl[:, :, R : R + sp, R : R + sp] = obs.pool_blocks(blocks)[:, CH_OBSTACLE].reshape(
        M, T, sp, sp
    )
    return tpl


def coarse_planes(tpl: np.ndarray | None, B: int, obs: ObsConfig) -> np.ndarray | None:
    """Zeroed coarse planes ``(B, 5, Sp + 2R, Sp + 2R)`` for ``B`` environments (None without a
    coarse window)."""
    if tpl is None:
        return None
    return np.zeros((B, N_CHANNELS, *tpl.shape[-2:]), dtype=obs.np_dtype)


def pool_pixels(env: Any, idx: np.ndarray) -> None:
    """Re-pool the pixel holding the current cell of each env of ``idx`` (a ``GridEnv``)."""
    k, R, pad = env.obs_cfg.coarse, env.obs_cfg.radius, env.r
    py, px = env.pos[idx, 0] // k, env.pos[idx, 1] // k
    off = np.arange(k)
    rows = pad + py[:, None] * k + off[None, :]  # (n, k) padded rows of the pixel's cells
    cols = pad + px[:, None] * k + off[None, :]
    ch = np.arange(N_CHANNELS)
    blocks = env.planes[
        idx[:, None, None, None],
        ch[None, :, None, None],
        rows[:, None, :, None],
        cols[:, None, None, :],
    ]
    env.cplanes[idx, :, R + py, R + px] = env.obs_cfg.pool_blocks(blocks)
