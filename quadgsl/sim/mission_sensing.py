"""The robot's gas sensor and anemometer on a mission: the field seen through the mission clock,
the sensor models of :mod:`quadgsl.plume.sensors` read at the world pose of their sites
(``enose``, ``anemometer``), and the reading recorded for each reached cell.

**Field time** = ``MissionConfig.launch_offset_s`` + simulated seconds since launch; past the end
of the field's series it is replayed over the stationary part ``[steady_from_s, duration)``
(:func:`field_time`), as the grid environment replays it.

**The reading recorded for a cell** is the mean of the samples taken while the trunk is within
``MissionConfig.reading_radius`` of the cell centre on the final approach (the latest sample when
none falls in that window); wind likewise (vector mean, world frame).
"""

from __future__ import annotations

import numpy as np

from quadgsl.plume.sensors import Anemometer, GasSensor, SensorClock, gas_sensor_for
from quadgsl.robot.world import World
from quadgsl.sim.mission_setup import MissionField, MissionScenario


def field_time(
    t_since_launch: float, launch_offset_s: float, steady_from_s: float, duration_s: float
) -> float:
    """Field time (s) of a time since launch (s): ``launch_offset + t``; from ``duration_s`` on it
    is folded into the stationary part ``[steady_from_s, duration_s)`` (``steady_from_s`` =
    :attr:`quadgsl.search.maps.GridMaps.warmup_s`, the field's own ``steady_from_s``).

    The loop of :func:`quadgsl.plume.field.wrap_time`, with two differences at its edges that keep
    the recorded missions as they are: ``t = duration_s`` itself folds to ``steady_from_s`` (the
    same instant of the loop; ``wrap_time`` keeps ``duration_s``), and a time before 0 is returned
    as it is (``wrap_time`` clamps it; the field clamps it when sampled)."""
    t = launch_offset_s + float(t_since_launch)
    if t < duration_s:
        return t
    span = duration_s - steady_from_s
    if span <= 0:
        return float(duration_s)
    return steady_from_s + (t - steady_from_s) % span


class FoldedField:
    """A field seen through the mission clock: time ``t`` (s, monotonic from the field's start) is
    folded by :func:`field_time`'s rule, so the sensors (whose clocks need monotonic time) and the
    grid environment read the same frames."""

    def __init__(self, fld: MissionField, steady_from_s: float, duration_s: float) -> None:
        self.field = fld
        self.steady_from_s = float(steady_from_s)
        self.duration_s = float(duration_s)

    def fold(self, t: float) -> float:
        """The field time (s) of monotonic time ``t`` (s)."""
        return field_time(t, 0.0, self.steady_from_s, self.duration_s)

    def concentration(self, points: np.ndarray, t: float) -> np.ndarray:
        """Concentration ``(N,)`` ppm at world points ``(N, 3)`` m at monotonic time ``t`` s."""
        return np.asarray(self.field.concentration(points, self.fold(float(t))))

    def wind(self, points: np.ndarray, t: float) -> np.ndarray:
        """Wind ``(N, 3)`` m/s at world points ``(N, 3)`` m at monotonic time ``t`` s."""
        return np.asarray(self.field.wind(points, self.fold(float(t))))


def make_sensors(
    scenario: MissionScenario, rng: np.random.Generator
) -> tuple[GasSensor, Anemometer]:
    """``(gas_sensor, anemometer)`` of the plume area for the scenario's gas (CO2 → NDIR COZIR-like,
    otherwise a PID), reset with generators spawned from ``rng``."""
    gas = getattr(getattr(scenario, "source", None), "gas", "ethanol")
    g_rng, a_rng = rng.spawn(2)
    gas_sensor = gas_sensor_for(gas)
    anemometer = Anemometer()
    gas_sensor.reset(g_rng)
    anemometer.reset(a_rng)
    return gas_sensor, anemometer


def gas_reading(
    sensor: GasSensor, t: float, position: np.ndarray, rotation: np.ndarray, fld: FoldedField
) -> float:
    """The gas sensor's reading at a site pose (``position (3,)`` m, ``rotation (3, 3)``) as the
    concentration *above background* (ppm) — the quantity the policies were trained on (an NDIR
    CO2 reading minus its ambient ``background_ppm``, the calibration a deployed robot does in
    clean air; a MOX resistance inverted to ppm, as the grid environment's robot sensing does)."""
    r = sensor.sample(t, position, rotation, fld)
    to_ppm = getattr(sensor, "to_ppm", None)
    if to_ppm is not None:
        return float(to_ppm(r))
    return float(r) - float(getattr(sensor, "background_ppm", 0.0))


def wind_reading(
    sensor: Anemometer, t: float, position: np.ndarray, rotation: np.ndarray, fld: FoldedField
) -> np.ndarray:
    """The anemometer's reading at a site pose as a world-frame horizontal wind ``(2,)`` m/s."""
    r = sensor.sample(t, position, rotation, fld)
    return np.asarray(r.to_world(rotation), dtype=float).reshape(2)


class MissionSensors:
    """The mission's two sensors on the robot's sites, with their samples.

    :meth:`sense` runs once per control period: the gas sensor is read at its rate; the anemometer
    (it has no dynamics) only while the trunk is near the target centre, where its value can enter
    a cell's reading — the same readings as reading it all the time, for less work. Samples are
    kept in ``sample_t``, ``sample_gas``, ``sample_xyz`` (the enose position of each); times are s
    since launch. :meth:`take_reading` gives the reading of the cell just reached."""

    def __init__(
        self,
        world: World,
        scenario: MissionScenario,
        fld: FoldedField,
        launch_offset_s: float,
        rng: np.random.Generator,
    ) -> None:
        self.gas_sensor, self.anemometer = make_sensors(scenario, rng)
        self.field = fld
        self.launch_offset_s = float(launch_offset_s)
        self.gas_clock = SensorClock(self.gas_sensor.rate_hz, aligned=False)
        self.wind_clock = SensorClock(self.anemometer.rate_hz, aligned=False)
        self._data = world.data
        self._enose, self._anemo = world.site_id("enose"), world.site_id("anemometer")
        self.sample_t: list[float] = []
        self.sample_gas: list[float] = []
        self.sample_xyz: list[np.ndarray] = []
        self._gas_near: list[bool] = []
        self._wind: list[np.ndarray] = []
        self._wind_near: list[bool] = []
        self._since = (0, 0)  # first gas / wind sample of the current approach

    @property
    def gas_unit(self) -> str:
        """The unit of the gas readings."""
        return "ppm above background" if getattr(self.gas_sensor, "background_ppm", 0.0) else "ppm"

    def sense(self, t: float, near: bool) -> None:
        """Sample the sensors due at ``t`` (s since launch); ``near``: the trunk is within the
        reading radius of the target centre."""
        data = self._data
        t_abs = self.launch_offset_s + t  # monotonic field-clock time for the sensors
        if self.gas_clock.due(t):
            i = self._enose
            pos = data.site_xpos[i].copy()
            val = gas_reading(
                self.gas_sensor, t_abs, pos, data.site_xmat[i].reshape(3, 3), self.field
            )
            self.gas_clock.advance(t)
            self.sample_t.append(t)
            self.sample_gas.append(val)
            self.sample_xyz.append(pos)
            self._gas_near.append(near)
        if near and self.wind_clock.due(t):
            i = self._anemo
            rot = data.site_xmat[i].reshape(3, 3)
            wv = wind_reading(self.anemometer, t_abs, data.site_xpos[i].copy(), rot, self.field)
            self.wind_clock.advance(t)
            self._wind.append(wv)
            self._wind_near.append(near)

    def take_reading(self) -> tuple[float, np.ndarray]:
        """``(ppm above background, world wind (2,) m/s)`` recorded for the cell just reached
        (module docstring); the next reading starts from the following samples."""
        g0, w0 = self._since
        s_gas, w_vals = self.sample_gas, self._wind
        near_g = [g for g, n in zip(s_gas[g0:], self._gas_near[g0:]) if n]
        gas = float(np.mean(near_g)) if near_g else (s_gas[-1] if s_gas else 0.0)
        near_w = [w for w, n in zip(w_vals[w0:], self._wind_near[w0:]) if n]
        wind = np.mean(near_w, axis=0) if near_w else (w_vals[-1] if w_vals else np.zeros(2))
        self._since = (len(s_gas), len(w_vals))
        return gas, np.asarray(wind, dtype=float)
