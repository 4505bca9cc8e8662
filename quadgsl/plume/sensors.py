"""Sensor models: MOX (Figaro, as GADEN models them), PID, NDIR CO2 (COZIR-like) and a 2-D
ultrasonic anemometer.

Every sensor samples a :class:`quadgsl.plume.field.Field` (anything with ``concentration(points,
t)`` and ``wind(points, t)``) at a pose: ``position (3,)`` m in the world frame and ``rotation
(3, 3)`` whose columns are the sensor's x, y, z axes in the world frame (MuJoCo's ``site_xmat``
reshaped to 3x3). A sensor measures at its own rate: ``sample(t, ...)`` takes a new measurement
when ``t`` reaches the next tick of its clock (``k / rate_hz``) and otherwise returns the last
reading (a zero-order hold). Noise comes only from the generator given to ``reset(rng)``.

Dynamics use the elapsed time between measurements, so a sensor sampled slower than its rate
still integrates correctly (the first-order filter ``α = Δt / (τ + Δt)`` of GADEN). The models
themselves are the array functions of :mod:`quadgsl.plume.sensor_batch`, called here with N = 1
(the grid environment calls them over its whole batch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from quadgsl import QuadgslError
from quadgsl.plume import sensor_batch as sb
from quadgsl.scenario.gases import GAS_TABLE, PID_LAMP_EV, pid_detects


class Sampled(Protocol):
    """What a sensor samples: ``concentration (N,)`` ppm and ``wind (N, 3)`` m/s at world points
    ``(N, 3)`` m and time ``t`` s."""

    def concentration(self, points: np.ndarray, t: float) -> np.ndarray: ...

    def wind(self, points: np.ndarray, t: float) -> np.ndarray: ...


class GasSensor(Protocol):
    """A gas sensor (:class:`MoxSensor`, :class:`PidSensor`, :class:`Co2Sensor`): its rate (Hz),
    ``reset(rng)`` and ``sample(t, position (3,), rotation (3, 3), field) -> reading``."""

    rate_hz: float

    def reset(self, rng: np.random.Generator) -> None: ...

    def sample(
        self, t: float, position: np.ndarray, rotation: np.ndarray, field: Sampled
    ) -> float: ...


@dataclass(frozen=True)
class MoxModel:
    """A Figaro MOX sensor's response: ``RS/R0 = A · C^B`` (C in ppm), capped at the clean-air
    ratio."""

    name: str
    a: float
    b: float
    clean_air_ratio: float
    r0: float  # ohm
    tau_rise: float  # s
    tau_decay: float  # s


#: TGS2620 on ethanol (GADEN's simulated_mox_sensor table; see docs/references.md).
TGS2620 = MoxModel(
    "TGS2620", a=62.32, b=-0.7155, clean_air_ratio=21.0, r0=3000.0, tau_rise=2.96, tau_decay=15.71
)


class SensorClock:
    """When a sensor sampled at ``rate_hz`` (Hz) takes its next measurement; times in s.

    ``aligned=True``: measurements fall on the clock ticks ``k / rate_hz`` (a sensor's fixed
    sampling grid). ``aligned=False``: one period after the previous measurement, the schedule
    starting at the first one; after a gap longer than a period it restarts from the current time
    instead of catching up in a burst.
    """

    def __init__(self, rate_hz: float, aligned: bool = True) -> None:
        rate = float(rate_hz)
        if not (rate > 0.0 and math.isfinite(rate)):
            raise QuadgslError(f"sensor rate_hz must be a positive finite number, got {rate_hz!r}")
        self.rate_hz = rate
        self.period = 1.0 / rate
        self.aligned = bool(aligned)
        self.last_t: float | None = None
        self.next_t = -math.inf

    def reset(self) -> None:
        """Forget every measurement: the next call of :meth:`due` is True."""
        self.last_t = None
        self.next_t = -math.inf

    def due(self, t: float) -> bool:
        """Whether a measurement is due at time ``t``."""
        return t >= self.next_t - 1e-9

    def advance(self, t: float) -> float:
        """Register a measurement at ``t``; returns the elapsed time since the previous one (s)."""
        dt = 0.0 if self.last_t is None else max(0.0, t - self.last_t)
        if self.aligned:
            self.next_t = (math.floor(t * self.rate_hz + 1e-6) + 1) / self.rate_hz
        else:
            self.next_t = (t if self.last_t is None else self.next_t) + self.period
            if self.next_t <= t:
                self.next_t = t + self.period
        self.last_t = t
        return dt


def _point(position: np.ndarray) -> np.ndarray:
    p = np.asarray(position, dtype=np.float64).reshape(-1)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise QuadgslError(f"sensor position must be 3 finite numbers, got {position!r}")
    return p.reshape(1, 3)


@dataclass
class MoxSensor:
    """Metal-oxide gas sensor: reading = resistance RS (ohm). Falls when gas arrives (τ_rise) and
    recovers more slowly (τ_decay); the steady response is ``R0 · min(clean, A · C^B)``."""

    model: MoxModel = TGS2620
    rate_hz: float = 10.0  # GADEN's MOX sampling rate
    noise_rel: float = 0.01  # relative std of the resistance read-out noise (ADC + heater drift)

    def __post_init__(self) -> None:
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.clock = SensorClock(self.rate_hz)
        self._reading = 0.0
        self._ratio = self.model.clean_air_ratio  # filtered RS/R0, starts in clean air

    def steady_ratio(self, ppm: float) -> float:
        """RS/R0 after a long exposure to ``ppm``."""
        m = self.model
        return float(sb.mox_steady_ratio(ppm, m.a, m.b, m.clean_air_ratio))

    def to_ppm(self, reading: float) -> float:
        """A resistance reading (ohm) inverted to ppm (GADEN's power law; 0 in clean air)."""
        m = self.model
        return float(sb.mox_ppm(reading, m.a, m.b, m.clean_air_ratio, m.r0))

    def sample(self, t: float, position: np.ndarray, rotation: np.ndarray, field: Sampled) -> float:
        if self.clock.due(t):
            dt = self.clock.advance(t)
            c = float(field.concentration(_point(position), t)[0])
            m = self.model
            target = sb.mox_steady_ratio(c, m.a, m.b, m.clean_air_ratio)
            self._ratio = float(sb.mox_update(self._ratio, target, dt, m.tau_rise, m.tau_decay))
            z = self.rng.standard_normal()
            self._reading = float(sb.mox_read(self._ratio, z, m.r0, self.noise_rel))
        return self._reading


@dataclass
class PidSensor:
    """Photo-ionisation detector: fast, linear, reading in ppm (never negative)."""

    rate_hz: float = 10.0  # a typical PID logging rate
    tau: float = 0.1  # s: PIDs respond within a fraction of a second
    noise_ppm: float = 0.02  # ppm std: ppb-class instruments

    def __post_init__(self) -> None:
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.clock = SensorClock(self.rate_hz)
        self._reading = 0.0
        self._level = 0.0

    def sample(self, t: float, position: np.ndarray, rotation: np.ndarray, field: Sampled) -> float:
        if self.clock.due(t):
            dt = self.clock.advance(t)
            c = float(field.concentration(_point(position), t)[0])
            self._level = float(sb.pid_update(self._level, c, dt, self.tau))
            z = float(self.rng.standard_normal())
            self._reading = float(sb.pid_read(self._level, z, self.noise_ppm))
        return self._reading


@dataclass
class Co2Sensor:
    """NDIR CO2 sensor like the paper's COZIR: reading = ambient background + plume excess (ppm),
    noise ~10 ppm, fast rate, integer ppm output."""

    rate_hz: float = 10.0  # COZIR high-speed streaming (the paper: "high measurement frequency")
    tau: float = 0.5  # s: a short digital filter of the optical cell
    noise_ppm: float = 10.0  # the paper: noise below 10 ppm
    background_ppm: float = 420.0  # outdoor-like ambient CO2; the field stores the excess only
    resolution_ppm: float = 1.0  # COZIR reports whole ppm

    def __post_init__(self) -> None:
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.clock = SensorClock(self.rate_hz)
        self._reading = 0.0
        self._level: float | None = None

    def sample(self, t: float, position: np.ndarray, rotation: np.ndarray, field: Sampled) -> float:
        if self.clock.due(t):
            dt = self.clock.advance(t)
            c = float(field.concentration(_point(position), t)[0])
            fresh = self._level is None
            prev = 0.0 if self._level is None else self._level
            level = float(sb.co2_update(prev, fresh, c, dt, self.tau))
            self._level = level
            z = float(self.rng.standard_normal())
            self._reading = float(
                sb.co2_read(level, z, self.noise_ppm, self.background_ppm, self.resolution_ppm)
            )
        return self._reading


@dataclass(frozen=True)
class WindReading:
    """A 2-D anemometer reading in the sensor frame: ``speed`` (m/s) and ``direction`` (rad, the
    direction the air moves *towards*, counter-clockwise from the sensor's x axis)."""

    speed: float
    direction: float

    @property
    def upwind(self) -> float:
        """Where the wind comes from (rad, sensor frame), in (−π, π]."""
        return math.atan2(-math.sin(self.direction), -math.cos(self.direction))

    @property
    def vector(self) -> np.ndarray:
        """``(2,)`` wind in the sensor's horizontal plane (m/s)."""
        return np.array(
            [self.speed * math.cos(self.direction), self.speed * math.sin(self.direction)]
        )

    def to_world(self, rotation: np.ndarray) -> np.ndarray:
        """``(2,)`` world-frame (x, y) wind, assuming the sensor plane is level (the body PID keeps
        it so)."""
        r = np.asarray(rotation, dtype=float).reshape(3, 3)
        v: np.ndarray = r[:, 0] * self.vector[0] + r[:, 1] * self.vector[1]
        return v[:2]


@dataclass
class Anemometer:
    """2-D ultrasonic anemometer (like the paper's PR-3003): measures the wind projected onto the
    sensor's own x-y plane, so a tilted body reads a distorted wind. Gaussian noise on speed and
    direction."""

    rate_hz: float = 20.0  # GADEN's anemometer rate
    noise_speed: float = 0.01  # m/s std (GADEN)
    noise_direction: float = 0.1  # rad std (GADEN)

    def __post_init__(self) -> None:
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.clock = SensorClock(self.rate_hz)
        self._reading = WindReading(0.0, 0.0)

    def sample(
        self, t: float, position: np.ndarray, rotation: np.ndarray, field: Sampled
    ) -> WindReading:
        if self.clock.due(t):
            self.clock.advance(t)
            w = np.asarray(field.wind(_point(position), t), dtype=float).reshape(3)
            r = np.asarray(rotation, dtype=float).reshape(3, 3)
            ws = r.T @ w  # world wind in the sensor frame
            z = self.rng.standard_normal(2)  # speed noise, then direction noise
            speed, direction = sb.anemometer_read(ws[:2], z, self.noise_speed, self.noise_direction)
            self._reading = WindReading(float(speed), float(direction))
        return self._reading


def make_sensor(kind: str, **kwargs: Any) -> Any:
    """A sensor by name: ``mox`` | ``pid`` | ``co2`` | ``anemometer``."""
    kinds = {"mox": MoxSensor, "pid": PidSensor, "co2": Co2Sensor, "anemometer": Anemometer}
    if kind not in kinds:
        raise QuadgslError(f"unknown sensor {kind!r} (one of {', '.join(kinds)})")
    return kinds[kind](**kwargs)


def gas_sensor_for(gas: str, **kwargs: Any) -> PidSensor | Co2Sensor:
    """The natural gas sensor for a scenario's gas: CO2 → NDIR, a gas a PID ionizes → PID (ppm);
    any other gas (methane, hydrogen, ...: :func:`quadgsl.scenario.gases.pid_detects`) has no
    sensor model here and raises naming it."""
    if gas == "co2":
        return Co2Sensor(**kwargs)
    if not pid_detects(gas):
        seen = ", ".join(g for g in GAS_TABLE if g == "co2" or pid_detects(g))
        raise QuadgslError(
            f"gas {gas!r}: no sensor model (a {PID_LAMP_EV:g} eV PID does not ionize it); "
            f"modelled gases: {seen}"
        )
    return PidSensor(**kwargs)


__all__ = [
    "TGS2620",
    "Anemometer",
    "Co2Sensor",
    "GasSensor",
    "MoxModel",
    "MoxSensor",
    "PidSensor",
    "Sampled",
    "SensorClock",
    "WindReading",
    "gas_sensor_for",
    "make_sensor",
]  # fmt: skip
