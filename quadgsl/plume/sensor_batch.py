"""The sensor models of :mod:`quadgsl.plume.sensors` as array functions over a batch of N sensors.

One implementation for both users: the per-sensor objects of the body (``PidSensor``,
``Co2Sensor``, ``MoxSensor``, ``Anemometer``) call these functions with N = 1 at every
measurement, and the grid environment calls them with N = the number of environments (and a
second axis for the samples taken during a move). Every argument broadcasts; values are float64;
concentrations in ppm, times in s, winds in m/s.

Dynamics (GADEN's first-order filter): a measurement ``Δt`` after the previous one moves the
sensor's state towards its target by ``α = Δt / (τ + Δt)``. Held at a constant input and sampled
every ``Δ`` s, the state after ``j`` samples is ``target + (state − target) · q^j`` with
``q = τ / (τ + Δ)`` (:func:`decay_factor`; the closed form of ``j`` filter steps).

Noise: the standard normal draws ``z`` are arguments (drawn by the caller from its own
generator), so a batch and N scalar sensors fed the same draws give the same readings.

Means of ``k`` readings (the ``*_mean_read`` functions): the reading a grid cell records is the
mean of ``k`` samples; these draw that mean directly from one standard normal per value (two
for a wind), a Gaussian with the mean and variance of the mean of ``k`` per-sample readings
(exact for the linear, unclamped part; the clamp at 0 of a PID or an anemometer speed enters
through the moments of the rectified Gaussian; NDIR rounding enters as a uniform error of one
resolution step). The MOX inversion is not linear, so its samples are drawn one by one.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.special import ndtr

#: smallest concentration (ppm) the MOX power law is evaluated at (below: clean air).
_PPM_FLOOR = 1e-12


def decay_factor(tau: ArrayLike, dt: ArrayLike) -> np.ndarray:
    """``q = τ / (τ + Δt)``: the share of the gap to the target left after one filter step of
    ``Δt`` s (``1 − α``)."""
    t = np.asarray(tau, dtype=np.float64)
    out: np.ndarray = t / (t + np.asarray(dt, dtype=np.float64))
    return out


# ------------------------------------------------------------------------------------ PID
def pid_update(level: ArrayLike, c: ArrayLike, dt: ArrayLike, tau: float) -> np.ndarray:
    """PID state (ppm) after a measurement of true concentration ``c`` ``dt`` s after the
    previous one (``dt = 0``, the first measurement: the state jumps to ``c``)."""
    lv = np.asarray(level, dtype=np.float64)
    cc = np.asarray(c, dtype=np.float64)
    d = np.asarray(dt, dtype=np.float64)
    out: np.ndarray = np.where(d > 0, lv + d / (tau + d) * (cc - lv), lv + (cc - lv))
    return out


def pid_read(level: ArrayLike, z: ArrayLike, noise_ppm: float) -> np.ndarray:
    """PID reading (ppm, never negative) of state ``level`` with standard normal draws ``z``."""
    out: np.ndarray = np.maximum(
        0.0, np.asarray(level, dtype=np.float64) + noise_ppm * np.asarray(z)
    )
    return out


# ------------------------------------------------------------------------------------ CO2
def co2_update(
    level: ArrayLike, fresh: ArrayLike, c: ArrayLike, dt: ArrayLike, tau: float
) -> np.ndarray:
    """NDIR state (ppm of plume excess) after a measurement of ``c``; ``fresh`` (bool): no
    measurement yet, the state starts at ``c``."""
    lv = np.asarray(level, dtype=np.float64)
    cc = np.asarray(c, dtype=np.float64)
    d = np.asarray(dt, dtype=np.float64)
    out: np.ndarray = np.where(fresh, cc, lv + d / (tau + d) * (cc - lv))
    return out


def co2_read(
    level: ArrayLike, z: ArrayLike, noise_ppm: float, background_ppm: float, resolution_ppm: float
) -> np.ndarray:
    """NDIR reading (total ppm: background + excess + noise, rounded to the resolution, never
    negative)."""
    raw = background_ppm + np.asarray(level, dtype=np.float64) + noise_ppm * np.asarray(z)
    out: np.ndarray = np.maximum(0.0, np.round(raw / resolution_ppm) * resolution_ppm)
    return out


# ------------------------------------------------------------------------------------ MOX
def mox_steady_ratio(c: ArrayLike, a: float, b: float, clean_air_ratio: float) -> np.ndarray:
    """``RS/R0`` after a long exposure to ``c`` ppm: ``min(clean, A · C^B)``, clean air at
    ``c ≤ 0``."""
    cc = np.asarray(c, dtype=np.float64)
    law = a * np.maximum(cc, _PPM_FLOOR) ** b
    out: np.ndarray = np.where(cc <= 0, clean_air_ratio, np.minimum(clean_air_ratio, law))
    return out


def mox_tau(ratio: ArrayLike, target: ArrayLike, tau_rise: float, tau_decay: float) -> np.ndarray:
    """The MOX time constant (s): ``τ_rise`` while gas arrives (the ratio falls), else
    ``τ_decay``."""
    out: np.ndarray = np.where(np.asarray(target) < np.asarray(ratio), tau_rise, tau_decay)
    return out


def mox_update(
    ratio: ArrayLike, target: ArrayLike, dt: ArrayLike, tau_rise: float, tau_decay: float
) -> np.ndarray:
    """Filtered ``RS/R0`` after a measurement whose steady ratio is ``target``."""
    r = np.asarray(ratio, dtype=np.float64)
    tg = np.asarray(target, dtype=np.float64)
    d = np.asarray(dt, dtype=np.float64)
    alpha = d / (mox_tau(r, tg, tau_rise, tau_decay) + d)
    out: np.ndarray = r + alpha * (tg - r)
    return out


def mox_read(ratio: ArrayLike, z: ArrayLike, r0: float, noise_rel: float) -> np.ndarray:
    """MOX reading: resistance ``RS`` (ohm) with relative read-out noise."""
    rs = r0 * np.asarray(ratio, dtype=np.float64)
    out: np.ndarray = rs * (1.0 + noise_rel * np.asarray(z))
    return out


def mox_ppm(
    resistance: ArrayLike, a: float, b: float, clean_air_ratio: float, r0: float
) -> np.ndarray:
    """The inversion of a MOX reading to ppm: ``C = (RS / (R0 · A))^(1/B)`` below the clean-air
    ratio, 0 at or above it."""
    ratio = np.asarray(resistance, dtype=np.float64) / r0
    safe = np.clip(ratio, 1e-12, clean_air_ratio)
    out: np.ndarray = np.where(ratio >= clean_air_ratio, 0.0, (safe / a) ** (1.0 / b))
    return out


# -------------------------------------------------------------------------- means of k
def rectified_moments(mean: ArrayLike, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """``(E[X⁺], E[(X⁺)²])`` of ``X⁺ = max(0, X)``, ``X ~ N(mean, sigma²)``, ``sigma > 0``."""
    m = np.asarray(mean)
    u = m / sigma
    cdf = ndtr(u)
    pdf = np.exp(-0.5 * u * u) * (1.0 / math.sqrt(2.0 * math.pi))
    m1: np.ndarray = m * cdf + sigma * pdf
    m2: np.ndarray = (m * m + sigma * sigma) * cdf + (m * sigma) * pdf
    return m1, m2


def pid_mean_read(level: ArrayLike, z: ArrayLike, noise_ppm: float, k: int) -> np.ndarray:
    """The mean (ppm, never negative) of ``k`` PID readings of mean state ``level``, from one
    standard normal draw ``z`` per value (module docstring)."""
    m1, m2 = rectified_moments(np.asarray(level, dtype=np.float64), noise_ppm)
    sd = np.sqrt(np.maximum(m2 - m1 * m1, 0.0) / k)
    out: np.ndarray = np.maximum(0.0, m1 + sd * np.asarray(z))
    return out


def co2_mean_read(
    level: ArrayLike, z: ArrayLike, noise_ppm: float, resolution_ppm: float, k: int
) -> np.ndarray:
    """The mean of ``k`` NDIR readings of mean plume excess ``level`` (ppm above the
    background), from one standard normal draw ``z`` per value (module docstring)."""
    sd = math.sqrt((noise_ppm**2 + resolution_ppm**2 / 12.0) / k)
    out: np.ndarray = np.asarray(level, dtype=np.float64) + sd * np.asarray(z)
    return out


def anemometer_mean_read(
    wind_xy: ArrayLike, z: ArrayLike, noise_speed: float, noise_direction: float, k: int
) -> np.ndarray:
    """The vector mean ``(..., 2)`` m/s of ``k`` anemometer readings of winds ``wind_xy
    (..., 2)``, from two standard normal draws ``z (..., 2)`` per wind (along the wind, across
    it). Per sample, speed ``S = max(0, s + σ_s z₁)`` and direction ``θ + σ_d z₂``; along the
    wind the sample is ``S cos(σ_d z₂)``, across it ``S sin(σ_d z₂)`` (uncorrelated), so the mean
    has mean ``E[S] e^(−σ_d²/2)`` along, 0 across, and variances ``(E[S²] (1 + e^(−2σ_d²))/2 −
    E[S]² e^(−σ_d²)) / k`` along, ``E[S²] (1 − e^(−2σ_d²))/2 / k`` across. Computed in the dtype
    of the inputs."""
    w = np.asarray(wind_xy)
    zz = np.asarray(z)
    speed = np.hypot(w[..., 0], w[..., 1])
    m1, m2 = rectified_moments(speed, noise_speed)
    a, c2 = math.exp(-0.5 * noise_direction**2), math.exp(-2.0 * noise_direction**2)
    along = a * m1 + np.sqrt(np.maximum(0.5 * (1 + c2) * m2 - a * a * m1 * m1, 0) / k) * zz[..., 0]
    across = np.sqrt((0.5 * (1 - c2) / k) * m2) * zz[..., 1]
    safe = np.where(speed > 0, speed, 1)
    ux = np.where(speed > 0, w[..., 0] / safe, 1)
    uy = w[..., 1] / safe
    out: np.ndarray = np.stack([along * ux - across * uy, along * uy + across * ux], axis=-1)
    return out


# ----------------------------------------------------------------------------- anemometer
def anemometer_read(
    wind_xy: ArrayLike,
    z: ArrayLike,
    noise_speed: float,
    noise_direction: float,
    wrap: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """``(speed, direction)`` readings of horizontal winds ``wind_xy (..., 2)`` m/s in the
    sensor frame with standard normal draws ``z (..., 2)`` (speed noise, then direction noise):
    speed ≥ 0 m/s, direction (rad, where the air moves towards) in (−π, π] (``wrap=False``: not
    folded, for a caller that only takes its sine and cosine). Computed in the dtype of the
    inputs (float32 inputs: float32 readings)."""
    w = np.asarray(wind_xy)
    zz = np.asarray(z)
    speed = np.maximum(0.0, np.hypot(w[..., 0], w[..., 1]) + noise_speed * zz[..., 0])
    direction = np.arctan2(w[..., 1], w[..., 0]) + noise_direction * zz[..., 1]
    if not wrap:
        return speed, direction
    return speed, np.arctan2(np.sin(direction), np.cos(direction))


__all__ = [
    "anemometer_mean_read",
    "anemometer_read",
    "co2_mean_read",
    "co2_read",
    "co2_update",
    "decay_factor",
    "mox_ppm",
    "mox_read",
    "mox_steady_ratio",
    "mox_tau",
    "mox_update",
    "pid_mean_read",
    "pid_read",
    "pid_update",
    "rectified_moments",
]  # fmt: skip
