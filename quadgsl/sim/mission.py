"""The end-to-end gas-source search: the navigation policy drives the full-body walking robot.

One mission = one episode of the grid environment played by the MuJoCo robot:

1. The robot stands at the start cell centre on the scenario's rugged map (heightfield bumps and
   obstacle blocks). The navigation grid is the scenario's occupancy, dilated by the robot's
   footprint radius (:attr:`quadgsl.robot.params.RobotParams.footprint_radius`), and is known.
2. At each decision the policy reads the window observation built by the deployment
   :class:`~quadgsl.search.deploy.ObservationBuilder` from the robot's own sparse sensor history
   ``(cell, time, concentration, wind)`` and picks one of 8 headings (0 = east, counter-clockwise in
   45° steps).
3. The robot walks to the centre of the neighbouring cell in that heading under the three-layer
   controller. It is omnidirectional: the body is not turned; a body-frame velocity command points
   at the target centre from the *current* trunk position (so drift is corrected continuously) and a
   small yaw-rate feedback holds the start yaw (:func:`velocity_command`).
4. While it walks, the gas sensor and the anemometer are sampled from the field at the world pose of
   the sensor sites (``enose``, ``anemometer``) at their own rates with their own noise/dynamics.
   **The reading recorded for a cell** is the mean of the samples taken while the trunk is within
   ``MissionConfig.reading_radius`` of the cell centre on the final approach (the latest sample when
   none falls in that window); wind likewise (vector mean, world frame).
5. **Field time** = ``MissionConfig.launch_offset_s`` (30 s: the paper launches the robot after 30 s of
   dispersion) + simulated seconds since launch. Past the end of the field's time series the field is
   replayed from ``launch_offset_s`` (a stationary, periodic continuation; see :func:`field_time`).
6. The episode ends as in the grid environment: success when the robot's cell is the source cell or
   one of its 8 neighbours; failure on a move into an obstacle / off the map (the move is not
   executed — the grid is known, the environment counts it as a collision) or after ``max_steps``
   decisions; also when the robot falls (trunk tilt or height out of bounds), when it cannot reach a
   cell within ``cell_timeout_s`` (stuck) or at ``time_limit_s``.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from quadgsl import QuadgslError

#: Grid offsets (d_iy, d_ix) of the 8 headings: 0 = east, counter-clockwise in 45° steps.
HEADING_OFFSETS: tuple[tuple[int, int], ...] = tuple(
    (int(round(math.sin(k * math.pi / 4))), int(round(math.cos(k * math.pi / 4)))) for k in range(8)
)


@dataclass(frozen=True)
class MissionConfig:
    """Parameters of the mission loop (defaults reproduce the paper's set-up)."""

    #: Navigation cell (m): the paper grids its arenas into 0.5 m cells; the DQN was trained on it.
    cell: float = 0.5
    #: Field time at launch (s): the paper starts the robot after 30 s of gas dispersion.
    launch_offset_s: float = 30.0
    #: Decision budget: the grid environment's 450-step episode limit (paper, training).
    max_steps: int = 450
    #: Simulated-time cap (s): 450 cells at ~3 s each plus margin; ends hopeless missions.
    time_limit_s: float = 1800.0
    #: Walking speed command (m/s): a safe trot speed for this small robot on rough ground.
    speed: float = 0.25
    #: Position gain (1/s) of the approach: speed = min(speed, k·distance), slows down near a centre.
    position_gain: float = 2.5
    #: Minimum speed (m/s) on the approach so the gait never stalls short of the target.
    min_speed: float = 0.06
    #: Yaw-rate feedback gain (1/s) holding the start yaw (the body is not turned).
    yaw_gain: float = 1.0
    #: Yaw-rate command limit (rad/s): small corrections only.
    max_yaw_rate: float = 0.4
    #: Arrival tolerance (m): trunk within this of the cell centre counts as arrived (about a
    #: third of a foot step; well inside the 0.5 m cell).
    arrive_tolerance: float = 0.07
    #: Radius (m) around the target centre inside which samples make the cell's recorded reading.
    reading_radius: float = 0.15
    #: Time (s) allowed to reach one neighbouring cell (a diagonal 0.71 m needs ~3 s at 0.25 m/s).
    cell_timeout_s: float = 20.0
    #: Standing time (s) before launch: let the robot settle on the uneven ground.
    settle_s: float = 1.0
    #: Fall: trunk tilt (rad) from upright beyond this (60°) ...
    fall_tilt: float = 1.05
    #: ... or trunk centre height above the local ground (m) below this (belly on the ground).
    fall_height: float = 0.07
    #: Trajectory log rate (Hz) for plots and path length (filters the trot's step-rate sway).
    log_hz: float = 10.0
    #: Video: simulated seconds per video second (a 2-minute mission → a 30 s clip).
    video_speedup: float = 4.0
    #: Video frame rate (frames per video second).
    video_fps: int = 30
    #: Most filaments drawn per frame (subsampled): keeps rendering fast.
    video_max_filaments: int = 400
    #: Trajectory points drawn per frame (the most recent ones, subsampled).
    video_trail_points: int = 200


def field_time(t_since_launch: float | np.ndarray, launch_offset_s: float, duration_s: float):
    """Field time (s) for a time since launch: ``launch_offset + t``, replayed periodically over
    ``[launch_offset, duration)`` once the field's series ends (the plume is statistically stationary
    after the launch offset). A field shorter than the offset is read at its last time."""
    t = launch_offset_s + np.asarray(t_since_launch, dtype=float)
    span = duration_s - launch_offset_s
    if span <= 0:
        return np.minimum(t, duration_s) if np.ndim(t) else float(min(float(t), duration_s))
    wrapped = launch_offset_s + np.mod(t - launch_offset_s, span)
    out = np.where(t < duration_s, t, wrapped)
    return out if np.ndim(out) else float(out)


def velocity_command(
    position_xy: np.ndarray, yaw: float, target_xy: np.ndarray, yaw_ref: float, cfg: MissionConfig
) -> np.ndarray:
    """Body-frame command ``(vx, vy, wz)`` (m/s, m/s, rad/s) from the trunk's world position
    ``(2,)`` and yaw to a world target ``(2,)``: a world velocity pointing at the target with speed
    ``clip(position_gain·distance, min_speed, speed)`` rotated into the body frame, plus a yaw-rate
    feedback toward ``yaw_ref``."""
    e = np.asarray(target_xy, dtype=float) - np.asarray(position_xy, dtype=float)
    d = float(np.hypot(e[0], e[1]))
    if d < 1e-9:
        vw = np.zeros(2)
    else:
        vw = e / d * float(np.clip(cfg.position_gain * d, cfg.min_speed, cfg.speed))
    c, s = math.cos(yaw), math.sin(yaw)
    vx = c * vw[0] + s * vw[1]
    vy = -s * vw[0] + c * vw[1]
    yaw_err = math.atan2(math.sin(yaw_ref - yaw), math.cos(yaw_ref - yaw))
    wz = float(np.clip(cfg.yaw_gain * yaw_err, -cfg.max_yaw_rate, cfg.max_yaw_rate))
    return np.array([vx, vy, wz])


def cell_centre(cell_iy_ix: tuple[int, int], cell: float) -> np.ndarray:
    """World ``(x, y)`` of the centre of grid cell ``(iy, ix)``."""
    iy, ix = cell_iy_ix
    return np.array([(ix + 0.5) * cell, (iy + 0.5) * cell])


def cell_of(xy: np.ndarray, cell: float) -> tuple[int, int]:
    """Grid cell ``(iy, ix)`` holding world point ``(x, y)``."""
    return int(math.floor(xy[1] / cell)), int(math.floor(xy[0] / cell))


def is_success_cell(c: tuple[int, int], source_cell: tuple[int, int]) -> bool:
    """The grid environment's success: the source cell or one of its 8 neighbours."""
    return abs(c[0] - source_cell[0]) <= 1 and abs(c[1] - source_cell[1]) <= 1


@dataclass
class MissionResult:
    """The outcome and logs of one mission.

    Metrics: ``success``, ``fell``, ``collision`` (a move into an obstacle/off the map was chosen),
    ``reason`` (success|collision|fell|stuck|max_steps|time_limit), ``steps`` (decisions executed),
    ``sim_seconds`` (since launch), ``wall_seconds``, ``path_length_m`` (walked trunk path, xy, logged
    at ``log_hz``), ``grid_path_length_m`` (cell-to-cell moves, as the grid environment counts),
    ``shortest_m`` (A* from the start cell to the goal), ``overhead_rate`` (= path_length_m /
    shortest_m, the paper's real-robot definition), ``overhead_rate_grid`` (= grid_path_length_m /
    shortest_m, comparable with the grid environment), ``final_distance_m`` (trunk to source, xy).

    Logs: ``log_t (N,)`` s since launch, ``log_xyz (N, 3)`` trunk world position, ``log_rpy (N, 3)``;
    ``sample_t (S,)``, ``sample_gas (S,)`` e-nose samples (sensor unit), ``sample_xyz (S, 3)`` the
    enose site position of each sample; ``cells (K+1, 2)`` visited decision cells ``(iy, ix)``,
    ``cell_t (K+1,)`` arrival times, ``cell_gas (K+1,)`` recorded readings, ``cell_wind (K+1, 2)``
    recorded world-frame wind, ``actions (K,)`` chosen headings.
    """

    scenario: str
    policy: str
    start: tuple[float, float]
    seed: int
    success: bool = False
    fell: bool = False
    collision: bool = False
    reason: str = ""
    steps: int = 0
    sim_seconds: float = 0.0
    wall_seconds: float = 0.0
    physics_steps: int = 0
    path_length_m: float = 0.0
    grid_path_length_m: float = 0.0
    shortest_m: float = float("nan")
    overhead_rate: float = float("nan")
    overhead_rate_grid: float = float("nan")
    final_distance_m: float = float("nan")
    gas_unit: str = "ppm"
    source_xyz: np.ndarray = field(default_factory=lambda: np.zeros(3))
    log_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    log_xyz: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    log_rpy: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    sample_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sample_gas: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sample_xyz: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    cells: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=int))
    cell_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cell_gas: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cell_wind: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    actions: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    ARRAYS = (
        "source_xyz", "log_t", "log_xyz", "log_rpy", "sample_t", "sample_gas", "sample_xyz",
        "cells", "cell_t", "cell_gas", "cell_wind", "actions",
    )

    def metrics(self) -> dict[str, Any]:
        """The scalar metrics (JSON-ready)."""
        d = {k: v for k, v in asdict(self).items() if k not in self.ARRAYS}
        d["start"] = [float(self.start[0]), float(self.start[1])]
        for k, v in d.items():
            if isinstance(v, float) and not math.isfinite(v):
                d[k] = None
        return d

    def save_npz(self, path: str | Path) -> Path:
        """Write the logs and metrics to ``path`` (npz, no pickles)."""
        import json

        from quadgsl.io import atomic_path

        arrays = {k: np.asarray(getattr(self, k)) for k in self.ARRAYS}
        arrays["metrics_json"] = np.array(json.dumps(self.metrics()))
        with atomic_path(path) as tmp:
            np.savez_compressed(tmp, **arrays)
        return Path(path)
