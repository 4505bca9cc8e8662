"""Infotaxis's plume-model constants from the scenario and the sensor (:func:`plume_constants`).

Vergassola's hit rate (:class:`quadgsl.search.baselines.Infotaxis`) has five constants. Under
robot sensing three are set from what the robot could know of its scenario and its sensor, never
fitted to a map's gas:

- wind speed ``V`` (m/s): the mean over the free cells of the field's time-mean wind speed over
  the looped frames (the direction stays the robot's measured mean wind);
- lifetime ``τ`` (s): the age at which a filament's peak concentration
  ``ppm_center · (σ0/σ)³``, ``σ² = σ0² + γ·age``, falls to the detection threshold, in
  [1, 1000] s;
- sensor radius ``a`` (m): the distance from a fresh filament's centre within which it reads
  above the threshold, ``σ0 · √(2 ln(ppm_center / threshold))``, in [0.05, cell] m.

The diffusivity ``D`` and the emission ``R`` stay the ``BaselineParams`` constants (0.2 m²/s,
1 hit/s), checked on training maps only (docs/policies.md): derived from the scenario — ``D`` as
the filaments' ``noise²/(2 dt) + γ/2`` plus the wind's Taylor diffusivity ``σ_u'² T_L``, ``R`` as
the release rate — they made infotaxis fail more often there (a plume model narrower than the
readings' detection envelope, and filaments that do not each lift a cell reading above the
threshold).

The filament parameters come from the scenario (``Scenario.filaments``): a mission passes its
scenario's; the grid looks the scenario up by its map's name and takes the format's defaults for
a map without a scenario file (generated and synthetic maps).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from quadgsl import QuadgslError
from quadgsl.scenario import FilamentParams, load_scenario
from quadgsl.search.baselines import BaselineParams
from quadgsl.search.maps import GridMaps


@dataclass(frozen=True)
class PlumeConstants:
    """Infotaxis's model constants of one scenario and sensor (module docstring), SI units."""

    #: mean wind speed (m/s), ≥ 0.
    wind_speed: float
    #: particle lifetime (s), in [1, 1000].
    lifetime: float
    #: sensor radius (m), in [0.05, cell].
    sensor_radius: float

    def apply(self, params: BaselineParams) -> BaselineParams:
        """``params`` with these infotaxis constants."""
        return replace(
            params,
            wind_speed=self.wind_speed,
            lifetime=self.lifetime,
            sensor_radius=self.sensor_radius,
        )


def mean_wind_speed(maps: GridMaps) -> float:
    """The mean (m/s) over a map's free cells of its time-mean wind speed over the looped
    frames (0 for a map without free cells)."""
    first, _ = maps.loop_frames
    free = ~maps.occupancy
    if not free.any():
        return 0.0
    mean = np.asarray(maps.wind[first:], dtype=np.float64)[:, free].mean(axis=0)
    return float(np.hypot(mean[:, 0], mean[:, 1]).mean())


@functools.lru_cache(maxsize=256)
def scenario_filaments(name: str) -> FilamentParams:
    """The filament parameters of the scenario named ``name``; the scenario format's defaults
    when no scenario file has that name."""
    try:
        return load_scenario(name).filaments
    except QuadgslError:
        return FilamentParams()


def plume_constants(
    maps: GridMaps, threshold: float, filaments: FilamentParams | None = None
) -> PlumeConstants:
    """Infotaxis's constants for ``maps`` read with a sensor of detection ``threshold`` (ppm
    above background); ``filaments`` default to those of the scenario of the map's name
    (:func:`scenario_filaments`)."""
    fp = scenario_filaments(maps.name) if filaments is None else filaments
    ratio = fp.ppm_center / max(float(threshold), 1e-9)
    life = (
        fp.sigma0**2 * (ratio ** (2.0 / 3.0) - 1.0) / fp.gamma
        if ratio > 1 and fp.gamma > 0
        else 1.0
    )
    radius = fp.sigma0 * math.sqrt(2.0 * math.log(ratio)) if ratio > 1 else 0.0
    return PlumeConstants(
        wind_speed=mean_wind_speed(maps),
        lifetime=float(np.clip(life, 1.0, 1000.0)),
        sensor_radius=float(np.clip(radius, 0.05, maps.cell)),
    )
