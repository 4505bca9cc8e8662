"""Replayable runs: what a walk or a mission records to be re-simulated and re-rendered.

:class:`RunRecorder` is attached to a :class:`quadgsl.sim.walk.Walker` (``walker.recorder``) and
called once per control period (the walker's log tick). It keeps

- the initial physics state (``mj_getState(mjSTATE_INTEGRATION)``: time, qpos, qvel, act,
  warm start, ctrl, applied forces) taken just before the first recorded period;
- ``ctrl (K, nu)``: the servo targets applied during every control period (all of them, so
  that the run re-simulates exactly);
- at the log rate (at the end of every ``state_every``-th period): ``t (N,)`` walker time (s),
  ``qpos (N, nq)``, ``qvel (N, nv)``, ``force (N, 12)`` actuator forces (N·m) and ``touch (N, 4)``
  foot touch-sensor forces (N; > 0 = in contact, legs FL, FR, RL, RR);
- ``meta``: the model's identity (terrain spec, start pose, physics step, robot parameters, the
  SHA-256 of the compiled model) and what kind of run it was.

Stored in a run's ``.npz`` under the keys ``replay_*`` (:data:`KEYS`, plus ``replay_meta_json``),
next to the run's own columns. :func:`load_run` reads them back as a :class:`ReplayRun`;
:func:`resimulate` rebuilds the world from the meta, restores the initial state and replays the
recorded ``ctrl``, returning the re-simulated qpos at the logged ticks (equal to the logged ones
bit for bit on the same machine and MuJoCo build).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl import QuadgslError
from quadgsl.robot.params import RobotParams, ServoParams
from quadgsl.robot.world import World, build_world
from quadgsl.terrain.mesh import MeshObstacle
from quadgsl.terrain.spec import TerrainSpec

#: Version of the replay layout written into ``meta["format"]``.
REPLAY_FORMAT = 1
#: The array keys (without the ``replay_`` prefix).
KEYS = ("initial_state", "ctrl", "t", "qpos", "qvel", "force", "touch")
PREFIX = "replay_"


def _mujoco() -> Any:
    import mujoco  # local: after quadgsl.robot.world chose the GL backend (see there)

    return mujoco


def model_sha256(model: Any) -> str:
    """SHA-256 (hex) of the compiled model's MJB serialisation (heightfield data included)."""
    mujoco = _mujoco()
    buf = np.empty(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buf)
    return hashlib.sha256(buf.tobytes()).hexdigest()


def terrain_to_dict(spec: TerrainSpec) -> dict[str, Any]:
    """``spec`` as JSON-ready values (:func:`terrain_from_dict` inverts it)."""
    d = {f.name: getattr(spec, f.name) for f in fields(spec) if f.init}
    d["meshes"] = [asdict(m) for m in spec.meshes]
    d["boxes"] = [list(b) for b in spec.boxes]
    d["box_heights"] = list(spec.box_heights)
    d["size"] = list(spec.size)
    return d


def terrain_from_dict(d: dict[str, Any]) -> TerrainSpec:
    """The TerrainSpec of :func:`terrain_to_dict`'s output."""
    kw = dict(d)
    kw["size"] = tuple(kw["size"])
    kw["boxes"] = tuple(tuple(b) for b in kw.get("boxes", ()))
    kw["box_heights"] = tuple(kw.get("box_heights", ()))
    kw["meshes"] = tuple(MeshObstacle(**m) for m in kw.get("meshes", ()))
    return TerrainSpec(**kw)


def params_to_dict(params: RobotParams) -> dict[str, Any]:
    return asdict(params)


def params_from_dict(d: dict[str, Any]) -> RobotParams:
    kw: dict[str, Any] = {
        k: tuple(v) if isinstance(v, list) else v for k, v in d.items() if k != "servo"
    }
    servo = dict(d["servo"])
    armature = servo.pop("armature", None)  # a log that stored the armature, not the rotor inertia
    if armature is not None:
        servo.setdefault(
            "rotor_inertia", float(armature) / float(servo.get("gear_ratio", 300)) ** 2
        )
    return RobotParams(**kw, servo=ServoParams(**servo))


def world_meta(
    world: World, kind: str, start: tuple[float, float, float], **extra: Any
) -> dict[str, Any]:
    """The identity of ``world`` for a replay log: terrain, start pose ``(x, y, yaw)``, physics
    step, robot parameters, model hash; ``kind`` ("walk"|"mission") and ``extra`` values."""
    return {
        "format": REPLAY_FORMAT,
        "kind": kind,
        "terrain": terrain_to_dict(world.terrain),
        "start": [float(v) for v in start],
        "timestep": float(world.timestep),
        "robot_params": params_to_dict(world.params),
        "model_sha256": model_sha256(world.model),
        **extra,
    }


class RunRecorder:
    """Records a run for replay (module docstring). ``start()`` before the first period,
    ``tick(t)`` after every control period (``t``: walker time, s), ``arrays()`` at the end."""

    def __init__(
        self,
        world: World,
        meta: dict[str, Any],
        dt: float,
        state_every: int = 1,
        capacity: int = 1024,
    ) -> None:
        if state_every < 1:
            raise QuadgslError(f"state_every must be >= 1, got {state_every}")
        mujoco = _mujoco()
        self.world = world
        self.meta = {**meta, "dt": float(dt), "state_every": int(state_every)}
        self.state_every = int(state_every)
        m, d = world.model, world.data
        self._spec = int(mujoco.mjtState.mjSTATE_INTEGRATION)
        self._get_state = mujoco.mj_getState
        self._m, self._d = m, d
        touch = [
            m.sensor_adr[world._id(mujoco.mjtObj.mjOBJ_SENSOR, f"{leg}_contact")]
            for leg in ("FL", "FR", "RL", "RR")
        ]
        self._touch_idx = np.asarray(touch)
        self._act = np.asarray(world.actuator_ids)
        cap = max(16, int(capacity))
        self._ctrl = np.empty((cap, m.nu))
        ns = cap // self.state_every + 2
        self._t = np.empty(ns)
        self._qpos = np.empty((ns, m.nq))
        self._qvel = np.empty((ns, m.nv))
        self._force = np.empty((ns, len(self._act)))
        self._touchbuf = np.empty((ns, 4))
        self.initial_state = np.zeros(0)
        self.k = self.n = 0

    def start(self) -> None:
        """Take the initial state (now) and clear the recording."""
        size = _mujoco().mj_stateSize(self._m, self._spec)
        self.initial_state = np.empty(size)
        self._get_state(self._m, self._d, self.initial_state, self._spec)
        self.k = self.n = 0

    def tick(self, t: float) -> None:
        """Record the period just stepped (its ctrl) and, every ``state_every`` periods, the
        state at walker time ``t`` (s)."""
        if self.k == len(self._ctrl):
            self._ctrl = np.concatenate([self._ctrl, np.empty_like(self._ctrl)])
        d = self._d
        self._ctrl[self.k] = d.ctrl
        self.k += 1
        if self.k % self.state_every:
            return
        n = self.n
        if n == len(self._t):
            for name in ("_t", "_qpos", "_qvel", "_force", "_touchbuf"):
                a = getattr(self, name)
                setattr(self, name, np.concatenate([a, np.empty_like(a)]))
        self._t[n] = t
        self._qpos[n] = d.qpos
        self._qvel[n] = d.qvel
        self._force[n] = d.actuator_force[self._act]
        self._touchbuf[n] = d.sensordata[self._touch_idx]
        self.n = n + 1

    def arrays(self) -> dict[str, np.ndarray]:
        """The recording as ``{replay_KEY: array}`` plus ``replay_meta_json`` (npz-ready)."""
        n = self.n
        out = {
            "initial_state": self.initial_state.copy(),
            "ctrl": self._ctrl[: self.k].copy(),
            "t": self._t[:n].copy(),
            "qpos": self._qpos[:n].copy(),
            "qvel": self._qvel[:n].copy(),
            "force": self._force[:n].copy(),
            "touch": self._touchbuf[:n].copy(),
        }
        arrays = {PREFIX + k: v for k, v in out.items()}
        arrays[PREFIX + "meta_json"] = np.array(json.dumps(self.meta))
        return arrays


@dataclass
class ReplayRun:
    """A recorded run (module docstring): ``meta`` and the arrays of :data:`KEYS`."""

    meta: dict[str, Any]
    initial_state: np.ndarray
    ctrl: np.ndarray
    t: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    force: np.ndarray
    touch: np.ndarray
    path: str = ""

    @property
    def contacts(self) -> np.ndarray:
        """``(N, 4)`` bool: foot FL, FR, RL, RR in contact at each logged tick."""
        return self.touch > 0.0

    def build_world(self) -> World:
        """The run's world rebuilt from its meta (terrain, start, physics step, robot)."""
        meta = self.meta
        return build_world(
            terrain_from_dict(meta["terrain"]),
            start=meta.get("start"),
            params=params_from_dict(meta["robot_params"]),
            timestep=float(meta["timestep"]),
        )

    def same_model(self, world: World) -> bool:
        """Whether ``world`` compiled to the recorded model (same MJB hash)."""
        return model_sha256(world.model) == self.meta.get("model_sha256")


def run_from_arrays(z: Any, path: str = "") -> ReplayRun:
    """A :class:`ReplayRun` from a mapping of npz arrays (``replay_*`` keys); QuadgslError naming
    ``path`` when they are missing (a log written without replay data)."""
    names = set(getattr(z, "files", z))
    missing = [k for k in (*KEYS, "meta_json") if PREFIX + k not in names]
    if missing:
        raise QuadgslError(
            f"{path or 'log'} has no replay data (missing "
            f"{', '.join(PREFIX + k for k in missing)}): it was written by an older quadgsl "
            "or without recording; run the walk or mission again (quadgsl walk --log, "
            "quadgsl run --out)"
        )
    meta = json.loads(str(z[PREFIX + "meta_json"][()]))
    if int(meta.get("format", 0)) > REPLAY_FORMAT:
        raise QuadgslError(
            f"{path}: replay format {meta.get('format')} is newer than this quadgsl reads "
            f"({REPLAY_FORMAT}); upgrade quadgsl"
        )
    arrays = {k: np.asarray(z[PREFIX + k]) for k in KEYS}
    return ReplayRun(meta=meta, path=str(path), **arrays)


def load_run(path: str | Path) -> ReplayRun:
    """Read the replay data of a walk log or a ``mission.npz`` (QuadgslError naming the file when
    it is missing, unreadable or has no replay data)."""
    p = Path(path)
    if not p.is_file():
        raise QuadgslError(f"replay log {p} does not exist")
    try:
        with np.load(p, allow_pickle=False) as z:
            return run_from_arrays(z, str(p))
    except (OSError, ValueError) as exc:
        raise QuadgslError(f"cannot read replay log {p}: {exc}") from None


def resimulate(run: ReplayRun, world: World | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Re-simulate ``run`` from its initial state with its recorded ``ctrl``; returns ``(qpos (N,
    nq), trunk (N, 3))``: the state and the trunk body's world position (what the walk log's
    x, y, z hold) at the logged ticks. QuadgslError when the rebuilt model is not the recorded one
    (the trajectory could not be the same)."""
    mujoco = _mujoco()
    if world is None:
        world = run.build_world()
        if not run.same_model(world):
            raise QuadgslError(
                f"{run.path or 'log'}: the rebuilt model differs from the recorded one "
                "(another robot model, terrain file or MuJoCo build); it can be rendered "
                "(quadgsl replay) but not re-simulated exactly"
            )
    m, d = world.model, world.data
    mujoco.mj_setState(m, d, run.initial_state, mujoco.mjtState.mjSTATE_INTEGRATION)
    substeps = int(round(float(run.meta["dt"]) / m.opt.timestep))
    every = int(run.meta["state_every"])
    qpos = np.empty((len(run.t), m.nq))
    trunk = np.empty((len(run.t), 3))
    xpos = d.xpos[world.trunk_body_id]
    n = 0
    for k, ctrl in enumerate(run.ctrl):
        d.ctrl[:] = ctrl
        mujoco.mj_step(m, d, substeps)
        if (k + 1) % every == 0 and n < len(qpos):
            qpos[n] = d.qpos
            trunk[n] = xpos
            n += 1
    return qpos[:n], trunk[:n]


def walk_recorder(
    walker: Any, start: tuple[float, float, float], capacity: int, **extra: Any
) -> RunRecorder:
    """A started recorder of every control period of ``walker`` (a walk: state at 100 Hz)."""
    world = walker.world
    rec = RunRecorder(
        world, world_meta(world, "walk", start, **extra), walker.dt, 1, capacity=capacity
    )
    rec.start()
    return rec


def mission_recorder(
    walker: Any, start: tuple[float, float, float], cfg: Any, scenario: str
) -> RunRecorder:
    """A started recorder of a mission's walker: ctrl every period, the state at ``cfg.log_hz``;
    the meta keeps the scenario name and the walker time of the launch (``cfg.settle_s``)."""
    world = walker.world
    every = max(1, int(round(1.0 / (float(cfg.log_hz) * walker.dt))))
    meta = world_meta(world, "mission", start, scenario=scenario, launch_t=float(cfg.settle_s))
    rec = RunRecorder(world, meta, walker.dt, every, capacity=4096)
    rec.start()
    return rec


def replay_arrays(walker: Any) -> dict[str, np.ndarray]:
    """The ``replay_*`` arrays of ``walker``'s recorder (empty without one)."""
    rec = getattr(walker, "recorder", None)
    return {} if rec is None else rec.arrays()
