"""The parameters of a walk (:class:`WalkParams`) and its set-up: the terrain of a walk and its
start pose."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadgsl import QuadgslError
from quadgsl.terrain.spec import TerrainSpec


@dataclass(frozen=True)
class WalkParams:
    """Fall detection, metrics and map sizing of a walk."""

    #: Trunk centre height above the ground below it under which the robot has fallen (m); the
    #: standing height is 0.19 m and the belly (trunk bottom) would touch at ~0.035 m.
    fall_height: float = 0.08
    #: Trunk tilt (angle between trunk z and world z) beyond which the robot has fallen (deg).
    fall_tilt_deg: float = 60.0
    #: Metrics ignore this initial start-up (s): command ramp and gait transient.
    startup_s: float = 2.0
    #: Checks (fall, divergence, MuJoCo warnings) every this many control periods (0.1 s at 100 Hz).
    check_every: int = 10
    #: Smallest map side (m) for run_walk's generated terrains.
    min_map_size: float = 6.0
    #: Margin (m) kept between the expected path and the map edge.
    map_margin: float = 2.0
    #: Largest generated map side (m): bounds the heightfield size.
    max_map_size: float = 30.0
    #: Uniform noise (±) on the start yaw (rad) and on the start position (m), drawn from the seed,
    #: so that seeds differ on flat ground too.
    start_yaw_noise: float = 0.1
    start_xy_noise: float = 0.1
    #: Distance below which cost of transport is not reported (m): turning on the spot.
    min_cot_distance: float = 0.2
    #: Log the mechanical power and foot slip every control period (False: those columns are NaN,
    #: saving ~10 µs per period for long missions that only need the pose).
    log_power_slip: bool = True
    #: Energetics from every physics step of a control period (exact, ~+10 µs per period) instead
    #: of one step per period at an evenly cycling phase (the same means over a walk).
    energy_every_step: bool = False
    #: Longest walk run_walk accepts (s): bounds the preallocated log (12 floats per 10 ms).
    max_seconds: float = 3600.0
    #: Video frame rate (fps) and size (px).
    video_fps: float = 30.0
    video_size: tuple[int, int] = (640, 480)


def check_seconds(value: Any, name: str = "seconds", max_seconds: float | None = None) -> float:
    """``value`` as a positive finite number of seconds (at most ``max_seconds``), or a
    QuadgslError naming ``name``."""
    try:
        seconds = float(value)
    except (TypeError, ValueError):
        raise QuadgslError(f"{name} must be a number, got {value!r}") from None
    if not (seconds > 0 and math.isfinite(seconds)):
        raise QuadgslError(f"{name} must be positive, got {value}")
    if max_seconds is not None and seconds > max_seconds:
        raise QuadgslError(f"{name}={seconds} exceeds the longest walk, {max_seconds} s")
    return seconds


def make_terrain(
    terrain: str | TerrainSpec,
    command: Sequence[float],
    seconds: float,
    seed: int,
    params: WalkParams = WalkParams(),
) -> TerrainSpec:
    """A ``TerrainSpec`` for ``terrain``: a TerrainSpec is returned unchanged; ``"flat"`` or
    ``"rough"`` gives a square map (side from the expected path length, within
    ``[min_map_size, max_map_size]``) with the rough bumps drawn from ``seed``."""
    if isinstance(terrain, TerrainSpec):
        return terrain
    if terrain not in ("flat", "rough"):
        raise QuadgslError(f"unknown terrain {terrain!r}; choose flat or rough")
    vx, vy, _ = command
    path = math.hypot(vx, vy) * seconds
    side = min(max(params.min_map_size, path + 2 * params.map_margin), params.max_map_size)
    side = float(math.ceil(side))
    return TerrainSpec(size=(side, side), kind=terrain, seed=int(seed))


def start_pose(
    spec: TerrainSpec,
    command: Sequence[float],
    seconds: float,
    rng: np.random.Generator,
    params: WalkParams,
) -> tuple[float, float, float]:
    """Start so that the expected straight path is centred on the map; seed-dependent jitter."""
    lx, ly = spec.size
    vx, vy, _ = command
    yaw = float(rng.uniform(-params.start_yaw_noise, params.start_yaw_noise))
    dx, dy = vx * seconds, vy * seconds
    wx, wy = math.cos(yaw) * dx - math.sin(yaw) * dy, math.sin(yaw) * dx + math.cos(yaw) * dy
    jx, jy = rng.uniform(-params.start_xy_noise, params.start_xy_noise, 2)
    x = float(np.clip(lx / 2 - wx / 2 + jx, 0.5, lx - 0.5))
    y = float(np.clip(ly / 2 - wy / 2 + jy, 0.5, ly - 0.5))
    return x, y, yaw
