"""How the grid environment senses: ``ideal`` (the cell's field value) or ``robot`` (the robot's
sensors).

``robot`` sensing (:class:`GridSensors`) gives every environment of a batch the body's sensors, run
by the array models of :mod:`quadgsl.plume.sensor_batch` (the code the body's sensor objects
call):

- the field is sampled at the e-nose height of :class:`quadgsl.robot.params.RobotParams` on flat
  ground (:func:`enose_height`, ≈ 0.24 m; maps loaded with ``load_maps(spec, z=enose_height())``)
  instead of the source height;
- the gas sensor is the scenario's (:func:`gas_sensor_kind`: CO2 → the NDIR sensor, other gases →
  the PID, or the MOX TGS2620 when asked), with its noise and first-order dynamics: during a move
  of ``T`` s (2.5 s orthogonal, 3.54 s diagonal at 0.2 m/s) it takes ``floor(T · rate)``
  measurements of the concentration of the cell it walks to (held over the move, the grid's
  frame rule), its state carried from one cell to the next;
- the reading recorded for the cell, as on a mission (``quadgsl.sim.mission_sensing``): the mean
  of the samples taken over the final approach, the last ``reading_radius / speed`` s of the move
  (0.75 s: 8 gas samples at 10 Hz), in ppm above background (NDIR minus its 420 ppm ambient;
  MOX resistance inverted to ppm); the wind the vector mean of the anemometer's noisy samples
  over the same window (15 at 20 Hz).
- at an episode start the robot has stood one orthogonal move time in its start cell (the
  sensor state starts as on a mission: PID and NDIR at the first measured value, MOX in clean
  air).

Noise (``draw``): by default (``mean``) the grid draws the noise of each cell *reading*, not of
each sample: one float32 block of standard normals per step, one for the gas reading and two for
the wind of each environment, with the mean and variance of the mean of the ``k`` per-sample
readings (:func:`quadgsl.plume.sensor_batch.pid_mean_read` and its neighbours: exact in
distribution for the Gaussian, unclamped part; the PID's and the anemometer's clamp at 0 enter
through their moments, NDIR rounding as a uniform error). The body draws every sample
(``samples``, kept for comparison; the MOX, whose inversion is not linear, always draws its
samples). Sensor noise comes from a generator spawned from the environment's (``ideal`` never
draws it, so ideal runs stay as they were).

Noise-level randomization (training, ``DQNConfig.noise_gain``): ``GridSensors.noise_range =
(lo, hi)`` multiplies every standard-normal draw of an episode (gas and wind, reading or sample)
by one factor per environment, drawn log-uniformly at the episode's start. It scales the noise's
spread exactly for the Gaussian parts (NDIR, the unclamped PID and anemometer); the means of the
clamped parts (the PID at 0 ppm, the anemometer's direction bias) stay those of the nominal σ.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from quadgsl import QuadgslError
from quadgsl.plume import sensor_batch as sb
from quadgsl.plume.sensors import Anemometer, Co2Sensor, MoxSensor, PidSensor, gas_sensor_for
from quadgsl.robot.params import DEFAULT_PARAMS, RobotParams
from quadgsl.scenario import FilamentParams
from quadgsl.search.baselines import BaselineParams
from quadgsl.search.infotaxis_model import PlumeConstants, plume_constants
from quadgsl.search.maps import GridMaps

#: the sensing modes of ``EnvConfig.sensing``.
SENSING_MODES = ("ideal", "robot")
#: the gas sensors of ``EnvConfig.gas_sensor``: ``auto`` = the scenario's gas picks it.
GAS_SENSORS = ("auto", "pid", "co2", "mox")
#: k of the detection threshold: background mean + k · σ of the clean-air per-cell reading.
THRESHOLD_K = 3.0
#: how the grid draws the noise of a cell reading (module docstring).
NOISE_DRAWS = ("mean", "samples")

GasModel = PidSensor | Co2Sensor | MoxSensor


def check_sensing(mode: str, what: str = "sensing") -> str:
    """``mode`` if it is a sensing mode, else one QuadgslError naming the choices."""
    if mode not in SENSING_MODES:
        raise QuadgslError(f"unknown {what} {mode!r} (one of {', '.join(SENSING_MODES)})")
    return mode


def enose_height(params: RobotParams = DEFAULT_PARAMS) -> float:
    """Height (m) of the e-nose above flat ground at the stance pose: trunk centre + the site's
    z offset (≈ 0.236 m)."""
    return float(params.stance_height + params.enose_pos[2])


def sensing_height(mode: str) -> float | None:
    """The height (m) to sample the maps at for a sensing mode (None: the source height)."""
    return enose_height() if check_sensing(mode) == "robot" else None


def gas_sensor_kind(gas: str, choice: str = "auto") -> str:
    """``pid`` | ``co2`` | ``mox``: the gas sensor of a scenario's gas (``auto``: CO2 → NDIR,
    otherwise the PID, as on a mission) or the one asked."""
    if choice not in GAS_SENSORS:
        raise QuadgslError(f"unknown gas sensor {choice!r} (one of {', '.join(GAS_SENSORS)})")
    if choice != "auto":
        return choice
    return "co2" if isinstance(gas_sensor_for(gas), Co2Sensor) else "pid"


def gas_model(kind: str) -> GasModel:
    """The sensor object holding the parameters of a gas sensor kind (its defaults)."""
    models: dict[str, type[GasModel]] = {"pid": PidSensor, "co2": Co2Sensor, "mox": MoxSensor}
    return models[kind]()


def _samples(duration: float, rate: float, window: float) -> tuple[int, int]:
    """``(n, k)``: measurements during ``duration`` s at ``rate`` Hz and the last ``k`` of them
    that fall in the final ``window`` s."""
    n = max(1, int(math.floor(duration * rate + 1e-9)))
    return n, min(n, max(1, int(math.floor(window * rate + 0.5 + 1e-9))))


class _GasKind:
    """The per-move constants of one gas sensor kind: the decay powers ``q^j`` of the recorded
    samples ``(moves, k)`` and ``q^n`` of the whole move ``(moves,)`` (per time constant)."""

    def __init__(self, kind: str, durations: np.ndarray, window: float) -> None:
        self.kind, self.model = kind, gas_model(kind)
        rate = self.model.rate_hz
        counts = [_samples(float(d), rate, window) for d in durations]
        self.k = min(k for _, k in counts)
        n = np.array([c[0] for c in counts], dtype=np.float64)
        j = n[:, None] - self.k + 1 + np.arange(self.k)[None, :]  # indices of recorded samples
        taus = (
            (self.model.model.tau_rise, self.model.model.tau_decay)
            if isinstance(self.model, MoxSensor)
            else (self.model.tau,)
        )
        q = [float(sb.decay_factor(t, 1.0 / rate)) for t in taus]
        self.q_read = [qq**j for qq in q]  # [(moves, k)] per time constant
        self.q_mean = [qr.mean(axis=1) for qr in self.q_read]  # [(moves,)]
        self.q_move = [qq**n for qq in q]  # [(moves,)]

    def initial(self, c: np.ndarray) -> np.ndarray:
        """The state at the first measurement of an episode (PID / NDIR: ``c``; MOX: clean)."""
        if isinstance(self.model, MoxSensor):
            return np.full(c.shape, self.model.model.clean_air_ratio)
        return c

    def sense_mean(
        self, level: np.ndarray, c: np.ndarray, move: np.ndarray, z: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`sense` with the reading's noise drawn for the mean of the ``k`` samples, from
        one standard normal ``z (n,)`` per reading (PID and NDIR only)."""
        m = self.model
        gap = level - c
        mean_state = c + gap * self.q_mean[0][move]
        new = c + gap * self.q_move[0][move]
        if isinstance(m, Co2Sensor):
            return sb.co2_mean_read(mean_state, z, m.noise_ppm, m.resolution_ppm, self.k), new
        assert isinstance(m, PidSensor)
        return sb.pid_mean_read(mean_state, z, m.noise_ppm, self.k), new

    def sense(
        self,
        level: np.ndarray,
        c: np.ndarray,
        move: np.ndarray,
        rng: np.random.Generator,
        scale: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(reading ppm above background (n,), new state (n,))`` after a move of kind ``move``
        (0 orthogonal, 1 diagonal) towards true concentration ``c (n,)`` from state ``level``,
        each of the ``k`` recorded samples drawn (the draws times ``scale (n,)`` when given)."""
        m = self.model
        z = rng.standard_normal((len(c), self.k))
        if scale is not None:
            z *= scale[:, None]
        if isinstance(m, MoxSensor):
            mm = m.model
            target = sb.mox_steady_ratio(c, mm.a, mm.b, mm.clean_air_ratio)
            rise = target < level
            qr = np.where(rise[:, None], self.q_read[0][move], self.q_read[1][move])
            qn = np.where(rise, self.q_move[0][move], self.q_move[1][move])
            states = target[:, None] + (level - target)[:, None] * qr
            res = sb.mox_read(states, z, mm.r0, m.noise_rel)
            ppm = sb.mox_ppm(res, mm.a, mm.b, mm.clean_air_ratio, mm.r0)
            return ppm.mean(axis=1), target + (level - target) * qn
        states = c[:, None] + (level - c)[:, None] * self.q_read[0][move]
        new = c + (level - c) * self.q_move[0][move]
        if isinstance(m, Co2Sensor):
            r = sb.co2_read(states, z, m.noise_ppm, m.background_ppm, m.resolution_ppm)
            return r.mean(axis=1) - m.background_ppm, new
        return sb.pid_read(states, z, m.noise_ppm).mean(axis=1), new


class GridSensors:
    """The robot sensors of ``B`` grid environments (module docstring).

    ``kinds (M,)``: the gas sensor kind of each map; ``move_s (2,)``: the durations (s) of an
    orthogonal and a diagonal move; ``window_s``: the final-approach window (s) a cell's reading
    averages over; ``rng``: the noise generator; ``draw``: ``mean`` (the noise of each reading)
    or ``samples`` (of each sample, as the body), module docstring."""

    def __init__(
        self,
        kinds: list[str],
        num_envs: int,
        move_s: tuple[float, float],
        window_s: float,
        rng: np.random.Generator,
        draw: str = "mean",
    ) -> None:
        if draw not in NOISE_DRAWS:
            raise QuadgslError(f"unknown noise draw {draw!r} (one of {', '.join(NOISE_DRAWS)})")
        self.rng, self.draw = rng, draw
        durations = np.asarray(move_s, dtype=np.float64)
        names = sorted(set(kinds))
        self.kinds = [_GasKind(k, durations, window_s) for k in names]
        self.map_kind = np.array([names.index(k) for k in kinds], dtype=np.int64)
        self.anemometer = Anemometer()
        self.k_wind = min(
            _samples(float(d), self.anemometer.rate_hz, window_s)[1] for d in durations
        )
        #: the gas sensor state of each environment (ppm, or RS/R0 for a MOX).
        self.level = np.zeros(int(num_envs))
        #: ``(lo, hi)``: a per-episode factor on every noise draw, log-uniform (training only;
        #: ``quadgsl.search.env_coarse.draw_gains``); None: the sensors' own noise.
        self.noise_range: tuple[float, float] | None = None
        #: the noise factor of each environment's episode (1 unless ``noise_range`` is set).
        self.noise_gain = np.ones(int(num_envs), dtype=np.float32)

    def sense(
        self,
        idx: np.ndarray,
        map_id: np.ndarray,
        c: np.ndarray,
        w: np.ndarray,
        move: np.ndarray | None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Readings ``(gas ppm above background (n,), wind (n, 2) m/s)`` of envs ``idx`` on maps
        ``map_id`` after a move (``move (n,)``: 0 orthogonal, 1 diagonal; None: the episode
        start) towards the true cell values ``c (n,)`` ppm and ``w (n, 2)`` m/s."""
        c = np.asarray(c, dtype=np.float64)
        w = np.asarray(w, dtype=np.float32)
        scale = None if self.noise_range is None else self.noise_gain[idx]
        if self.draw == "samples":
            gas = self._gas(idx, map_id, c, move, None, scale)
            return gas, self._wind(w, scale)
        z = self.rng.standard_normal((3, len(idx)), dtype=np.float32)
        if scale is not None:
            z *= scale
        gas = self._gas(idx, map_id, c, move, z[0], scale)
        an = self.anemometer
        wind = sb.anemometer_mean_read(
            w, z[1:].T, an.noise_speed, an.noise_direction, self.k_wind
        ).astype(np.float32, copy=False)
        return gas, wind

    def _gas(
        self,
        idx: np.ndarray,
        map_id: np.ndarray,
        c: np.ndarray,
        move: np.ndarray | None,
        z: np.ndarray | None,
        scale: np.ndarray | None = None,
    ) -> np.ndarray:
        """The gas readings of :meth:`sense` (``z (n,)``: one draw per reading for the ``mean``
        draws of a PID / NDIR, already scaled; None: every sample drawn, times ``scale (n,)``
        when given); updates the sensor states."""
        gas = np.empty(len(idx))
        mv = np.zeros(len(idx), dtype=np.int64) if move is None else move
        if len(self.kinds) == 1:
            groups: list[tuple[_GasKind, Any]] = [(self.kinds[0], slice(None))]
        else:
            groups = [(g, self.map_kind[map_id] == i) for i, g in enumerate(self.kinds)]
        for g, sel in groups:
            cs = c[sel]
            level = g.initial(cs) if move is None else self.level[idx[sel]]
            if z is None or g.kind == "mox":
                sc = None if scale is None else scale[sel]
                gas[sel], self.level[idx[sel]] = g.sense(level, cs, mv[sel], self.rng, sc)
            else:
                gas[sel], self.level[idx[sel]] = g.sense_mean(level, cs, mv[sel], z[sel])
        return gas

    def _wind(self, w: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
        """The wind reading ``(n, 2)``: the vector mean of the anemometer's samples over the
        window (float32: the precision of the observation channels); draws times ``scale``."""
        an = self.anemometer
        z = self.rng.standard_normal((len(w), self.k_wind, 2), dtype=np.float32)
        if scale is not None:
            z *= scale[:, None, None]
        speed, direction = sb.anemometer_read(
            w[:, None, :], z, an.noise_speed, an.noise_direction, wrap=False
        )
        out = np.empty((len(w), 2), dtype=np.float32)
        np.mean(speed * np.cos(direction), axis=1, out=out[:, 0])
        np.mean(speed * np.sin(direction), axis=1, out=out[:, 1])
        return out


@functools.lru_cache(maxsize=32)
def detection_threshold(
    kind: str,
    move_s: tuple[float, float] = (2.5, 2.5 * math.sqrt(2)),
    window_s: float = 0.75,
    k: float = THRESHOLD_K,
    cells: int = 20000,
) -> float:
    """The plume detection threshold (ppm above background) of a gas sensor kind: the mean plus
    ``k`` standard deviations of its per-cell reading in clean air, estimated from ``cells``
    simulated readings (fixed seed: the same threshold every call)."""
    sensors = GridSensors([kind], cells, move_s, window_s, np.random.default_rng(0))
    idx = np.arange(cells)
    zero, still = np.zeros(cells), np.zeros((cells, 2))
    first, _ = sensors.sense(idx, np.zeros(cells, dtype=np.int64), zero, still, None)
    moved, _ = sensors.sense(idx, np.zeros(cells, dtype=np.int64), zero, still, idx % 2)
    readings = np.concatenate([first, moved])
    return float(readings.mean() + k * readings.std())


def sensing_summary(kind: str) -> dict[str, Any]:
    """The noise figures of a gas sensor kind as the docs list them: per-sample σ, samples per
    cell reading and the detection threshold (ppm)."""
    m = gas_model(kind)
    sigma = getattr(m, "noise_ppm", None)
    return {
        "sensor": kind,
        "rate_hz": m.rate_hz,
        "sample_sigma": sigma if sigma is not None else getattr(m, "noise_rel", None),
        "threshold_ppm": detection_threshold(kind),
    }


def policy_sensing(policy: Any) -> str | None:
    """The sensing mode a policy was trained with (its checkpoint's ``EnvConfig.sensing``; a
    checkpoint stored without one is ``ideal``), None for a policy without a checkpoint."""
    cfg = getattr(policy, "env_cfg", None)
    mode = getattr(cfg, "sensing", None)
    return None if mode is None else str(mode)


def resolve_sensing(asked: str | None, policies: Mapping[str, Any]) -> str:
    """The one sensing mode of a run of ``policies`` (spec → batched policy).

    ``asked`` (``--sensing``) must be a sensing mode and match every checkpoint's; without it the
    run takes the checkpoints' common mode, or ``robot`` when no policy has a checkpoint. A policy
    trained with another mode than asked, or checkpoints of different modes, raise one
    QuadgslError."""
    if asked is not None:
        check_sensing(asked, "sensing mode")
    trained = {s: m for s, p in policies.items() if (m := policy_sensing(p)) is not None}
    if asked is not None:
        bad = {s: m for s, m in trained.items() if m != asked}
        if bad:
            spec, mode = next(iter(bad.items()))
            raise QuadgslError(
                f"policy {spec!r} was trained with {mode} sensing, asked --sensing {asked}: pass "
                f"--sensing {mode} or a policy trained with {asked} sensing"
            )
        return asked
    modes = sorted(set(trained.values()))
    if len(modes) > 1:
        listed = ", ".join(f"{s}: {m}" for s, m in trained.items())
        raise QuadgslError(
            f"the policies were trained with different sensing modes ({listed}); pass --sensing"
        )
    return modes[0] if modes else "robot"


def sensed_params(
    params: BaselineParams,
    kind: str,
    move_s: tuple[float, float],
    window_s: float,
    maps: GridMaps | None = None,
    filaments: FilamentParams | None = None,
) -> BaselineParams:
    """Baseline constants for robot sensing with a gas sensor kind: the plume detection
    threshold from the sensor model (:func:`detection_threshold`, replacing the fixed
    ``params.threshold``), infotaxis's detection window = the orthogonal move time and, given
    the ``maps`` searched, infotaxis's plume model from the scenario and that threshold
    (:func:`quadgsl.search.infotaxis_model.plume_constants`; ``filaments``: the scenario's,
    default looked up by the map's name)."""
    threshold = detection_threshold(kind, move_s, window_s)
    out = replace(params, threshold=threshold, sample_s=float(move_s[0]))
    if maps is None:
        return out
    key = (id(maps), threshold, filaments)
    hit = _PLUME_CACHE.get(key)
    if hit is None or hit[0] is not maps:
        if len(_PLUME_CACHE) >= 64:
            _PLUME_CACHE.clear()
        hit = (maps, plume_constants(maps, threshold, filaments))
        _PLUME_CACHE[key] = hit
    return hit[1].apply(out)


#: plume constants per searched map (the maps are kept so that their ``id`` stays theirs).
_PLUME_CACHE: dict[tuple[Any, ...], tuple[GridMaps, PlumeConstants]] = {}


def env_sensor_kind(env: Any, b: int) -> str | None:
    """The gas sensor kind of environment ``b`` of a GridEnv (None: ideal sensing)."""
    sensors = getattr(env, "sensors", None)
    if sensors is None:
        return None
    kind: str = sensors.kinds[int(sensors.map_kind[env.map_id[b]])].kind
    return kind
