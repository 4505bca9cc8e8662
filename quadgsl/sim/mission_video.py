"""The mission video: the robot walking the rugged map with the plume, the room and its state.

Drawn into each frame through :meth:`quadgsl.sim.render.VideoRecorder.extra_geoms`:

- the plume: the field's filaments at the frame's field time (``Field.filaments(t) -> (M, 4)``
  ``[x, y, z, sigma]``), every frame, evenly subsampled (every k-th filament of the whole set)
  to at most ``MissionConfig.video_max_filaments``, drawn as small spheres (a point cloud, as in
  the paper's GADEN figures);
- the room: the arena's walls as low grey strips along the map edge, the inlet (blue) and the
  outlet (orange) as taller bands over their openings;
- the source: a red sphere on a thin red pole (visible above the obstacles);
- the trajectory: the trunk's whole logged path so far as a line just above the ground
  (subsampled to at most ``MissionConfig.video_trail_points`` points).

And over each frame (:func:`quadgsl.sim.overlay.draw_panel`): the time since launch and the field
time, the latest gas sample, the wind recorded at the last cell and the last decision, with a
compass (north up) holding the wind arrow (cyan) and the decision's heading (magenta).

The follow camera sits close enough that the robot spans at least ``robot_px`` pixels of the
frame (:func:`quadgsl.sim.overlay.distance_for_size`). Time is compressed: one video second shows
``MissionConfig.video_speedup`` simulated seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl.robot.world import World
from quadgsl.search.maps import HEADING_STEPS
from quadgsl.sim.minimap import Minimap
from quadgsl.sim.mission_config import MissionConfig
from quadgsl.sim.mission_setup import MissionSetup
from quadgsl.sim.overlay import Arrow, distance_for_size, draw_panel

#: Compass names of the headings 0..7 (0 east, counter-clockwise).
HEADING_NAMES = ("E", "NE", "N", "NW", "W", "SW", "S", "SE")


@dataclass(frozen=True)
class MissionVideoStyle:
    """Look of the mission video."""

    width: int = 640  # px: the renderer's default size, fast on a software GL
    height: int = 480
    #: Smallest extent of the robot in the frame (px): its legs and gait stay readable.
    robot_px: float = 140.0
    #: The robot's length with its legs (m): what ``robot_px`` spans (the camera sees it side on).
    robot_length_m: float = 0.33
    #: Camera azimuth (deg): looking north, from the south of the robot.
    camera_azimuth: float = 90.0
    #: Camera elevation (deg, negative looks down): steep enough to see the trail and the plume.
    camera_elevation: float = -35.0
    fovy_deg: float = 45.0  # the model's default vertical field of view
    #: Filament sphere radius = sigma × this, clipped to ``filament_radius``: bigger where the
    #: filament has spread.
    filament_sigma_scale: float = 0.25
    filament_radius: tuple[float, float] = (0.015, 0.05)  # m
    #: The paper's green point cloud; opaque: translucent spheres cost ~70 % more render time.
    filament_rgba: tuple[float, float, float, float] = (0.3, 0.95, 0.35, 1.0)
    source_radius: float = 0.08  # m
    source_rgba: tuple[float, float, float, float] = (0.9, 0.1, 0.1, 1.0)
    pole_height: float = 1.0  # m: above the 0.6 m blocks
    trail_width: float = 0.012  # m
    trail_rgba: tuple[float, float, float, float] = (1.0, 0.2, 0.8, 1.0)  # magenta, as the starts
    trail_lift: float = 0.03  # m above the ground under the trunk
    wall_height: float = 0.15  # m: low, so the camera sees over the strip into the room
    wall_thickness: float = 0.04  # m
    wall_rgba: tuple[float, float, float, float] = (0.55, 0.55, 0.6, 1.0)
    opening_height: float = 0.3  # m: the inlet / outlet bands stand out over the wall
    inlet_rgba: tuple[float, float, float, float] = (0.2, 0.45, 1.0, 1.0)
    outlet_rgba: tuple[float, float, float, float] = (1.0, 0.6, 0.1, 1.0)
    #: Wind speed (m/s) of a full-radius compass arrow.
    wind_full_scale: float = 0.5

    @property
    def camera_distance(self) -> float:
        """Follow-camera distance (m) at which the robot spans ``robot_px``."""
        return distance_for_size(self.robot_length_m, self.robot_px, self.height, self.fovy_deg)


def room_boxes(
    scenario: Any, style: MissionVideoStyle = MissionVideoStyle()
) -> list[tuple[np.ndarray, np.ndarray, tuple[float, float, float, float]]]:
    """The walls, inlet and outlet of ``scenario`` as boxes ``(centre (3,), half sizes (3,),
    rgba)`` (world, m): four wall strips on the map edge, then a band over each opening."""
    lx, ly = (float(v) for v in scenario.size)
    t, h = style.wall_thickness, style.wall_height
    boxes = [
        (np.array([lx / 2, 0.0, h / 2]), np.array([lx / 2, t / 2, h / 2]), style.wall_rgba),
        (np.array([lx / 2, ly, h / 2]), np.array([lx / 2, t / 2, h / 2]), style.wall_rgba),
        (np.array([0.0, ly / 2, h / 2]), np.array([t / 2, ly / 2, h / 2]), style.wall_rgba),
        (np.array([lx, ly / 2, h / 2]), np.array([t / 2, ly / 2, h / 2]), style.wall_rgba),
    ]
    for name, rgba in (("inlet", style.inlet_rgba), ("outlet", style.outlet_rgba)):
        op = getattr(scenario, name, None)
        if op is None:
            continue
        a, b = float(op.start), float(op.end)
        hh = style.opening_height / 2
        tt = 1.5 * t / 2
        if op.side in ("west", "east"):
            x = 0.0 if op.side == "west" else lx
            boxes.append((np.array([x, (a + b) / 2, hh]), np.array([tt, (b - a) / 2, hh]), rgba))
        else:
            y = 0.0 if op.side == "south" else ly
            boxes.append((np.array([(a + b) / 2, y, hh]), np.array([(b - a) / 2, tt, hh]), rgba))
    return boxes


def scenario_minimap(setup: MissionSetup, cell: float = 0.1) -> Minimap:
    """The inset map of a mission: the scenario's obstacles at ``cell`` m (undilated; the
    navigation grid for a scenario without its own occupancy), walls, openings and source."""
    sc = setup.scenario
    occupancy = getattr(sc, "occupancy", None)
    if occupancy is not None:
        occ, c = occupancy(cell, 0.0), cell
    else:
        occ, c = setup.occupancy, setup.cfg.cell
    return Minimap(
        sc.size,
        occ,
        c,
        getattr(sc, "inlet", None),
        getattr(sc, "outlet", None),
        np.asarray(setup.field.source, dtype=float)[:2],
    )


def even_subsample(points: np.ndarray, most: int) -> np.ndarray:
    """At most ``most`` rows of ``points``, spread evenly over the whole array (never its first
    rows only)."""
    if len(points) <= most:
        return points
    return points[np.linspace(0, len(points) - 1, most).round().astype(int)]


class MissionVideo:
    """Records a mission (see the module docstring); ``maybe_capture`` each control period,
    ``close`` at the end writes the MP4 atomically. ``mission``: the
    :class:`~quadgsl.sim.mission_task.Mission` whose readings and decisions the overlay shows
    (None: time only)."""

    def __init__(
        self,
        world: World,
        path: str | Path,
        setup: MissionSetup,
        cfg: MissionConfig,
        style: MissionVideoStyle = MissionVideoStyle(),
        mission: Any = None,
    ) -> None:
        # local: mujoco rendering (an OpenGL context), only when a video is recorded
        from quadgsl.sim.render import (
            CameraParams,
            VideoRecorder,
            add_box,
            add_points,
            add_polyline,
        )

        self._add_points, self._add_polyline, self._add_box = add_points, add_polyline, add_box
        self.path = Path(path)
        self.style = style
        self.cfg = cfg
        self.world = world
        self.field = setup.field
        self.mission = mission
        self.terrain = world.terrain
        self.source = np.asarray(setup.field.source, dtype=float)
        self.room = room_boxes(setup.scenario, style)
        self.minimap = scenario_minimap(setup)
        self._fil = np.zeros((0, 4))
        cam = CameraParams(
            distance=style.camera_distance,
            azimuth=style.camera_azimuth,
            elevation=style.camera_elevation,
        )
        self.rec = VideoRecorder(
            world, style.width, style.height, fps=cfg.video_fps, camera_params=cam
        )
        self.rec.extra_geoms(self._draw)
        self.rec.overlay(self._annotate)
        self._tf = 0.0
        self._t = 0.0
        self._next = 0.0  # video time (s) of the next frame
        self._trail = np.zeros((0, 3))
        self._pole = np.array(
            [self.source[:2].tolist() + [0.0], self.source[:2].tolist() + [style.pole_height]]
        )
        #: filaments drawn in the last frame (of how many the field holds at its time)
        self.filaments_drawn = (0, 0)

    def _draw(self, scene: Any, data: Any) -> None:
        s = self.style
        draw = getattr(self.field, "filaments", None)  # a test field may have no filaments
        fil = np.asarray(draw(self._tf), dtype=float).reshape(-1, 4) if draw else np.zeros((0, 4))
        self._fil = fil
        shown = even_subsample(fil, self.cfg.video_max_filaments)
        for centre, half, rgba in self.room:
            self._add_box(scene, centre, half, rgba)
        self._add_points(scene, self.source[None, :], s.source_radius, s.source_rgba)
        self._add_polyline(scene, self._pole, s.trail_width, s.source_rgba)
        if len(self._trail) > 1:
            self._add_polyline(scene, self._trail, s.trail_width, s.trail_rgba)
        drawn = 0
        if len(shown):
            lo, hi = s.filament_radius
            radius = np.clip(shown[:, 3] * s.filament_sigma_scale, lo, hi)
            drawn = self._add_points(scene, shown[:, :3], radius, s.filament_rgba)
        self.filaments_drawn = (drawn, len(fil))

    def overlay_lines(self) -> tuple[list[str], list[Arrow]]:
        """The overlay's text lines and compass arrows for the current frame."""
        m = self.mission
        arrows: list[Arrow] = []
        if m is None:
            return [f"field time {self._tf:6.1f} s"], arrows
        lines = [f"t = {self._t:6.1f} s   field time {self._tf:6.1f} s"]
        sensors = getattr(m, "sensors", None)
        gas = sensors.sample_gas[-1] if sensors is not None and sensors.sample_gas else None
        unit = sensors.gas_unit if sensors is not None else ""
        lines.append("gas  n/a" if gas is None else f"gas  {gas:7.1f} {unit}")
        if m.cell_wind:
            w = np.asarray(m.cell_wind[-1], dtype=float)
            speed = float(math.hypot(w[0], w[1]))
            lines.append(f"wind {speed:4.2f} m/s (reading at the last cell)")
            arrows.append((w.tolist(), (80, 220, 255), "wind"))
        if m.actions:
            a = int(m.actions[-1])
            tx, ty = (float(v) for v in m.target_xy)
            name = HEADING_NAMES[a]
            lines.append(f"decision {len(m.actions)}: {name} to ({tx:.2f}, {ty:.2f}) m")
            step = HEADING_STEPS[a].astype(float)
            go = step / np.hypot(*step) * self.style.wind_full_scale
            arrows.append((go.tolist(), (255, 80, 220), "go"))
        else:
            lines.append("decision: none yet (start cell)")
        return lines, arrows

    def _annotate(self, frame: np.ndarray) -> None:
        lines, arrows = self.overlay_lines()
        draw_panel(frame, lines, arrows, arrow_scale=self.style.wind_full_scale)
        robot = self.world.data.xpos[self.world.trunk_body_id]
        self.minimap.draw(frame, self._fil[:, :2], self._trail[:, :2], robot)

    def set_scene(self, t_field: float, log_xyz: list[Any]) -> None:
        """The plume at field time ``t_field`` (s) and the trail through the logged trunk
        positions ``log_xyz`` (each ``(3,)`` m; the whole path so far, at most
        ``video_trail_points`` of it, drawn just above the ground)."""
        self._tf = float(t_field)
        n = self.cfg.video_trail_points
        step = max(1, -(-len(log_xyz) // n))
        pts = np.asarray(log_xyz[::step] + log_xyz[-1:], dtype=float).reshape(-1, 3)
        if len(pts):
            ground = self.terrain.ground_height(pts[:, 0], pts[:, 1])
            pts = np.column_stack([pts[:, :2], ground + self.style.trail_lift])
        self._trail = pts

    def maybe_capture(self, t: float, t_field: float, log_xyz: list[np.ndarray]) -> None:
        """Capture a frame if due at mission time ``t`` (s since launch; video time = t /
        speedup); ``t_field``: the field time (s) of the plume drawn; ``log_xyz``: the trunk
        positions ``(3,)`` logged so far (the trail)."""
        if t < 0:
            return
        video_t = t / self.cfg.video_speedup
        if video_t + 1e-9 < self._next:
            return
        self._next += 1.0 / self.cfg.video_fps
        if self._next <= video_t:  # fell behind: resume from now
            self._next = video_t + 1.0 / self.cfg.video_fps
        self._t = float(t)
        self.set_scene(t_field, log_xyz)
        self.rec.capture()

    def close(self, t: float) -> None:
        """Write the video (when at least one frame was captured) and release the renderer."""
        try:
            if self.rec.frames_written == 0:
                self.rec.capture()
            self.rec.save(self.path)
        finally:
            self.rec.close()
