"""A top-down inset map for the mission video: the room (walls, obstacles, inlet, outlet), every
filament of the plume at the frame's time, the walked path, the robot and the source.

Drawn with Pillow into the bottom-right corner of a ``(height, width, 3) uint8`` frame; north up,
east right (world x east, y north, origin at the map's south-west corner). The static part (room
and obstacles) is drawn once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class MinimapStyle:
    """Look of the inset map."""

    width: int = 180  # px: the inset's longest side
    margin: int = 8  # px from the frame's corner
    floor_rgb: tuple[int, int, int] = (235, 235, 230)
    obstacle_rgb: tuple[int, int, int] = (90, 90, 90)
    wall_rgb: tuple[int, int, int] = (40, 40, 40)
    inlet_rgb: tuple[int, int, int] = (40, 100, 255)
    outlet_rgb: tuple[int, int, int] = (255, 150, 20)
    plume_rgb: tuple[int, int, int] = (30, 170, 60)
    path_rgb: tuple[int, int, int] = (230, 40, 200)
    robot_rgb: tuple[int, int, int] = (0, 0, 0)
    source_rgb: tuple[int, int, int] = (220, 20, 20)
    opening_px: int = 4  # thickness of the inlet / outlet bands


class Minimap:
    """``Minimap(size, occupancy, cell, inlet, outlet, source_xy)``: ``size = (Lx, Ly)`` m,
    ``occupancy (ny, nx)`` bool of obstacles at ``cell`` m, openings with ``side, start, end``
    (or None); :meth:`draw` puts the inset on a frame."""

    def __init__(
        self,
        size: tuple[float, float],
        occupancy: np.ndarray,
        cell: float,
        inlet: Any,
        outlet: Any,
        source_xy: np.ndarray,
        style: MinimapStyle = MinimapStyle(),
    ) -> None:
        from PIL import Image, ImageDraw  # local: Pillow, only when a video is drawn

        self.style = style
        lx, ly = float(size[0]), float(size[1])
        self.scale = style.width / max(lx, ly)  # px per m
        self.w, self.h = max(2, round(lx * self.scale)), max(2, round(ly * self.scale))
        self.ly = ly
        img = Image.new("RGB", (self.w, self.h), style.floor_rgb)
        occ = np.asarray(occupancy, dtype=bool)
        if occ.size:
            rgb = np.zeros((*occ.shape, 3), np.uint8)
            rgb[:] = style.floor_rgb
            rgb[occ] = style.obstacle_rgb
            grid = Image.fromarray(rgb[::-1]).resize((self.w, self.h), Image.Resampling.NEAREST)
            img.paste(grid)
        draw = ImageDraw.Draw(img)
        draw.rectangle((0, 0, self.w - 1, self.h - 1), outline=style.wall_rgb, width=2)
        for op, colour in ((inlet, style.inlet_rgb), (outlet, style.outlet_rgb)):
            if op is not None:
                draw.line(self._opening(op, lx, ly), fill=colour, width=style.opening_px)
        self.background = img
        self.source = self.px(np.asarray(source_xy, dtype=float).reshape(1, 2))[0]

    def px(self, xy: np.ndarray) -> np.ndarray:
        """Inset pixel coordinates ``(N, 2)`` of world points ``xy (N, 2)`` m."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        return np.column_stack([xy[:, 0] * self.scale, (self.ly - xy[:, 1]) * self.scale])

    def _opening(self, op: Any, lx: float, ly: float) -> tuple[float, float, float, float]:
        a, b = float(op.start), float(op.end)
        edge = {"west": 0.0, "east": lx, "south": 0.0, "north": ly}[op.side]
        if op.side in ("west", "east"):
            p = self.px(np.array([[edge, a], [edge, b]]))
        else:
            p = self.px(np.array([[a, edge], [b, edge]]))
        return float(p[0, 0]), float(p[0, 1]), float(p[1, 0]), float(p[1, 1])

    def image(
        self,
        filaments_xy: np.ndarray,
        path_xy: np.ndarray | None = None,
        robot_xy: Any = None,
        dot_px: int = 1,
    ) -> Any:
        """The inset as a PIL image: the room with the plume's ``filaments_xy (M, 2)`` (squares
        ``2·dot_px + 1`` px), the path ``path_xy (N, 2)``, the source and the robot at
        ``robot_xy (2,)`` (all world m; path and robot optional)."""
        from PIL import ImageDraw  # local: Pillow, only when a video is drawn

        s = self.style
        img = self.background.copy()
        draw = ImageDraw.Draw(img)
        r = dot_px
        for x, y in self.px(filaments_xy):
            draw.rectangle((x - r, y - r, x + r, y + r), fill=s.plume_rgb)
        if path_xy is not None and len(path_xy) > 1:
            draw.line([tuple(p) for p in self.px(path_xy)], fill=s.path_rgb, width=2)
        sx, sy = self.source
        draw.ellipse((sx - 4, sy - 4, sx + 4, sy + 4), fill=s.source_rgb)
        if robot_xy is not None:
            rx, ry = self.px(np.asarray(robot_xy, dtype=float)[:2].reshape(1, 2))[0]
            draw.ellipse((rx - 4, ry - 4, rx + 4, ry + 4), fill=s.robot_rgb, outline=(255,) * 3)
        return img

    def draw(
        self, frame: np.ndarray, filaments_xy: np.ndarray, path_xy: np.ndarray, robot_xy: Any
    ) -> tuple[int, int, int, int]:
        """Put the inset (:meth:`image`) into the bottom-right corner of ``frame`` (in place);
        returns its box ``(x0, y0, x1, y1)`` px."""
        s = self.style
        img = np.asarray(self.image(filaments_xy, path_xy, robot_xy))
        fh, fw = frame.shape[:2]
        x1, y1 = fw - s.margin, fh - s.margin
        x0, y0 = max(0, x1 - self.w), max(0, y1 - self.h)
        frame[y0:y1, x0:x1] = img[: y1 - y0, : x1 - x0]
        return x0, y0, x1, y1
