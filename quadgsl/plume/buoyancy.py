"""Buoyancy of a filament from its gas's specific gravity (GADEN's table).

A filament's centre holds the gas at mole fraction ``x = x0·(σ0/σ)³`` (``x0`` at release: the
filament's own ``ppm_center·10⁻⁶`` for a dilute release, or a given fraction up to 1 for a
pure-gas release such as dry ice). The mixture's density excess over air is
``Δρ/ρ_air = (SG − 1)·x`` (``SG`` the gas's specific gravity), its reduced gravity
``g' = g·(SG − 1)·x``, and the filament drifts vertically at the velocity scale of a buoyant puff,
``w_b = −sign(g')·sqrt(|g'|·σ)`` (a thermal of radius σ; order-one coefficient taken as 1).
GADEN's filament simulator carries the same specific-gravity term, disabled in its code.

Magnitudes (``w_b`` of a fresh filament, σ0 = 0.1 m): ethanol (SG 1.0378) at 10 ppm: 6·10⁻⁴ m/s
(sinking); CO2 (SG 1.52) at the lab's 400 ppm: 0.014 m/s; both far below the filament noise
(0.02 m per 0.1 s step) and the wind, and falling as ``σ^-1`` with age. A pure CO2 release
(``x0 = 1``): 0.71 m/s, the slumping dense cloud near the source.
"""

from __future__ import annotations

import numpy as np

from quadgsl.plume.interp import FloatArray

#: Standard gravity (m/s²).
G = 9.80665


def reduced_gravity(specific_gravity: float, fraction: FloatArray) -> FloatArray:
    """``g' = g·(SG − 1)·x`` (m/s², > 0 sinks) of a mixture holding the gas at mole fraction
    ``fraction``."""
    out: FloatArray = G * (specific_gravity - 1.0) * fraction
    return out


def buoyant_velocity(
    sigma: FloatArray, x0: float, sigma0: float, specific_gravity: float
) -> FloatArray:
    """Vertical drift ``(M,)`` m/s (up positive) of filaments of width ``sigma (M,)`` m released
    at mole fraction ``x0`` with width ``sigma0`` m (module docstring)."""
    x = x0 * (sigma0 / sigma) ** 3
    gp = reduced_gravity(specific_gravity, x)
    out: FloatArray = -np.sign(gp) * np.sqrt(np.abs(gp) * sigma)
    return out


__all__ = ["G", "buoyant_velocity", "reduced_gravity"]
