"""Where a reset puts the robot: the spawn height over the ground and the check that the start is
clear of obstacles.

Points are world ``(x, y)`` (m); the robot stands at ``(x, y)`` with heading ``yaw`` (rad about
+z), its feet at the stance pose of :class:`quadgsl.robot.params.RobotParams`.
"""

from __future__ import annotations

import numpy as np

from quadgsl import QuadgslError
from quadgsl.robot.params import LEGS, RobotParams
from quadgsl.terrain.spec import TerrainSpec

#: Spacing (m) of the samples of the robot's footprint in :func:`check_spawn_clear`.
FOOTPRINT_SAMPLE = 0.02
#: An obstacle may rise this far (m) above the level the feet stand on inside the footprint.
SPAWN_TOLERANCE = 0.01


def foot_points(params: RobotParams, x: float, y: float, yaw: float = 0.0) -> np.ndarray:
    """``(20, 2)`` world points: each stance foot's centre and four points on a ring of
    ``foot_radius + 1 cm`` around it (LEGS order)."""
    c, s = np.cos(yaw), np.sin(yaw)
    foot = params.stance_foot_in_leg()
    ring = params.foot_radius + 0.01
    xy: list[tuple[float, float]] = []
    for leg in LEGS:
        hip = params.hip_position(leg)
        sy = 1.0 if leg[1] == "L" else -1.0
        fx, fy = hip[0] + foot[0], hip[1] + sy * foot[1]
        for dx, dy in ((0, 0), (ring, 0), (-ring, 0), (0, ring), (0, -ring)):
            bx, by = fx + dx, fy + dy
            xy.append((x + c * bx - s * by, y + s * bx + c * by))
    return np.array(xy)


def spawn_height(
    terrain: TerrainSpec, params: RobotParams, x: float, y: float, yaw: float = 0.0
) -> float:
    """Trunk-centre height (m) that puts the stance feet ``spawn_clearance`` above the highest
    ground under any foot or the trunk centre (heightfield, boxes and meshes)."""
    pts = np.vstack([foot_points(params, x, y, yaw), [(x, y)]])
    ground = float(np.max(terrain.ground_height(pts[:, 0], pts[:, 1])))
    return ground + params.stance_height + params.spawn_clearance


def check_spawn_clear(
    terrain: TerrainSpec, params: RobotParams, x: float, y: float, yaw: float = 0.0
) -> None:
    """QuadgslError naming the obstacle and the start when a box or mesh rises inside the robot's
    footprint (the rectangle holding trunk and feet, sampled every ``FOOTPRINT_SAMPLE`` m) more
    than ``SPAWN_TOLERANCE`` above the highest ground under its feet: the robot would spawn inside
    it. An obstacle under the feet (a low block the robot stands on) raises that level."""
    if not (terrain.boxes or terrain.meshes):
        return
    p = params
    half_x = max(p.trunk_size[0] / 2, p.hip_x + abs(p.stance_foot_in_leg()[0]) + p.foot_radius)
    half_y = max(p.trunk_size[1] / 2, p.hip_y + p.abduction_offset + p.foot_radius)
    u, v = np.meshgrid(
        np.linspace(-half_x, half_x, int(np.ceil(2 * half_x / FOOTPRINT_SAMPLE)) + 1),
        np.linspace(-half_y, half_y, int(np.ceil(2 * half_y / FOOTPRINT_SAMPLE)) + 1),
    )
    c, s = np.cos(yaw), np.sin(yaw)
    px, py = x + c * u - s * v, y + s * u + c * v
    feet = foot_points(p, x, y, yaw)
    level = float(np.max(terrain.ground_height(feet[:, 0], feet[:, 1])))
    for k in range(len(terrain.boxes) + len(terrain.meshes)):
        top = float(np.max(terrain.obstacle_top(k, px, py)))
        if top > level + SPAWN_TOLERANCE:
            raise QuadgslError(
                f"start ({x:g}, {y:g}, yaw {yaw:g}) puts the robot inside "
                f"{terrain.obstacle_name(k)}: it rises to {top:.3f} m inside the robot's "
                f"footprint, above the {level:.3f} m its feet stand on; move the start clear of it"
            )
