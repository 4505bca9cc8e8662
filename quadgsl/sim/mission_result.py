"""The outcome and logs of one end-to-end mission (:class:`MissionResult`)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from quadgsl.io import atomic_path


@dataclass
class MissionResult:
    """The outcome and logs of one mission.

    Metrics: ``success``, ``fell``, ``collision`` (a move into an obstacle/off the map was chosen),
    ``reason`` (success|collision|fell|stuck|max_steps|time_limit), ``steps`` (decisions executed),
    ``sim_seconds`` (since launch), ``wall_seconds``, ``physics_steps``, ``path_length_m`` (walked
    trunk path in xy, logged at ``log_hz`` and averaged over the trot's sway period,
    :func:`~quadgsl.sim.mission_cells.path_length`), ``grid_path_length_m`` (cell-to-cell moves, as
    the grid environment counts),
    ``shortest_m`` (A* from the start cell to the goal), ``overhead_rate`` (= path_length_m /
    shortest_m, the paper's real-robot definition), ``overhead_rate_grid`` (= grid_path_length_m /
    shortest_m, comparable with the grid environment), ``final_distance_m`` (trunk to source, xy).

    Logs: ``log_t (N,)`` s since launch, ``log_xyz (N, 3)`` trunk world position,
    ``log_rpy (N, 3)`` trunk roll, pitch, yaw (rad);
    ``sample_t (S,)``, ``sample_gas (S,)`` e-nose samples (sensor unit), ``sample_xyz (S, 3)`` the
    enose site position of each sample; ``cells (K+1, 2)`` visited decision cells ``(iy, ix)``,
    ``cell_t (K+1,)`` arrival times, ``cell_gas (K+1,)`` recorded readings, ``cell_wind (K+1, 2)``
    recorded world-frame wind, ``actions (K,)`` chosen headings; ``replay``: the run's replay
    recording (``replay_*`` arrays of :class:`quadgsl.sim.replay.RunRecorder`: every control
    period's servo targets, qpos/qvel/forces/touch at ``log_hz``, the initial state, the meta).
    """

    scenario: str
    policy: str
    start: tuple[float, float]
    seed: int
    start_name: str = ""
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
    #: the replay recording (:mod:`quadgsl.sim.replay`: ``replay_*`` arrays), saved beside the logs
    replay: dict[str, np.ndarray] = field(default_factory=dict)

    ARRAYS: ClassVar[tuple[str, ...]] = (
        "source_xyz",
        "log_t",
        "log_xyz",
        "log_rpy",
        "sample_t",
        "sample_gas",
        "sample_xyz",
        "cells",
        "cell_t",
        "cell_gas",
        "cell_wind",
        "actions",
    )

    def metrics(self) -> dict[str, Any]:
        """The scalar metrics (JSON-ready)."""
        d = {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if f.name not in self.ARRAYS and f.name != "replay"
        }
        d["start"] = [float(self.start[0]), float(self.start[1])]
        for k, v in d.items():
            if isinstance(v, float) and not math.isfinite(v):
                d[k] = None
        return d

    def save_npz(self, path: str | Path) -> Path:
        """Write the logs and metrics to ``path`` (npz, no pickles)."""
        arrays: dict[str, Any] = {k: np.asarray(getattr(self, k)) for k in self.ARRAYS}
        arrays["metrics_json"] = np.array(json.dumps(self.metrics()))
        arrays.update(self.replay)
        with atomic_path(path) as tmp:
            np.savez_compressed(tmp, **arrays)
        return Path(path)
