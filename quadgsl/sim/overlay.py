"""What a video frame explains beside the scene: a text panel, a compass with arrows, and the
projection of world points into the frame (to size the camera on the robot).

Frames are ``(height, width, 3) uint8`` arrays, drawn in place. The panel and the compass are
drawn with Pillow (matplotlib's own dependency) on a crop of the frame only, ≈ 0.2 ms per frame.
Compass convention: north (world +y) up, east (world +x) right, as a map.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

#: An arrow of the compass: ``(world vector (2,) (any unit), RGB, label)``; its length is scaled
#: by ``|vector| / scale`` (clipped to the compass radius), a zero vector draws a dot.
Arrow = tuple[Sequence[float], tuple[int, int, int], str]


@dataclass(frozen=True)
class OverlayStyle:
    """Look of the text panel and compass."""

    font_px: int = 14  # readable at 640 × 480 without hiding the scene
    margin: int = 8  # px from the frame's corner and inside the panel
    line_px: int = 18  # line spacing (px)
    panel_rgba: tuple[int, int, int, int] = (0, 0, 0, 150)  # translucent black
    text_rgb: tuple[int, int, int] = (255, 255, 255)
    panel_width: int = 250  # px: the longest line ("gas 1234.5 ppm above background")
    compass_radius: int = 34  # px
    arrow_width: int = 3  # px


@lru_cache(maxsize=4)
def _font(size: int) -> Any:
    from PIL import ImageFont  # local: Pillow, only when a frame is annotated

    return ImageFont.load_default(size=size)


def draw_panel(
    frame: np.ndarray,
    lines: Sequence[str],
    arrows: Sequence[Arrow] = (),
    arrow_scale: float = 1.0,
    style: OverlayStyle = OverlayStyle(),
) -> tuple[int, int, int, int]:
    """Draw a translucent panel in the top-left corner of ``frame`` (in place) with ``lines`` of
    text and, when ``arrows`` are given, a compass (N up) at the panel's right with each arrow;
    returns the panel's box ``(x0, y0, x1, y1)`` px."""
    from PIL import Image, ImageDraw  # local: Pillow, only when a frame is annotated

    s = style
    h, w = frame.shape[:2]
    compass = 2 * s.compass_radius + 2 * s.margin if arrows else 0
    text_h = s.margin * 2 + s.line_px * max(len(lines), 1)
    box_h = max(text_h, compass + s.line_px if arrows else 0)
    x0, y0 = s.margin, s.margin
    x1, y1 = min(w, x0 + s.panel_width + compass), min(h, y0 + box_h)
    crop = Image.fromarray(frame[y0:y1, x0:x1])
    draw = ImageDraw.Draw(crop, "RGBA")
    draw.rectangle((0, 0, x1 - x0, y1 - y0), fill=s.panel_rgba)
    font = _font(s.font_px)
    for i, text in enumerate(lines):
        draw.text((s.margin, s.margin + i * s.line_px), text, font=font, fill=s.text_rgb)
    if arrows:
        cx = x1 - x0 - s.margin - s.compass_radius
        cy = s.margin + s.compass_radius
        r = s.compass_radius
        draw.ellipse((cx - r, cy - r, cx + r, cy + r), outline=(200, 200, 200), width=1)
        draw.text((cx - 4, cy - r - 2), "N", font=_font(10), fill=(200, 200, 200))
        for k, (vec, rgb, label) in enumerate(arrows):
            _arrow(draw, (cx, cy), vec, arrow_scale, r, rgb, s.arrow_width)
            draw.text((cx - r + k * (r + 4), cy + r + 2), label, font=_font(11), fill=(*rgb, 255))
    frame[y0:y1, x0:x1] = np.asarray(crop.convert("RGB"))
    return x0, y0, x1, y1


def _arrow(
    draw: Any,
    centre: tuple[float, float],
    vec: Sequence[float],
    scale: float,
    radius: float,
    rgb: tuple[int, int, int],
    width: int,
) -> None:
    """An arrow from the compass centre along world ``vec`` (x east → right, y north → up)."""
    cx, cy = centre
    vx, vy = float(vec[0]), float(vec[1])
    norm = math.hypot(vx, vy)
    if not (norm > 1e-9 and math.isfinite(norm)):
        draw.ellipse((cx - 3, cy - 3, cx + 3, cy + 3), fill=(*rgb, 255))
        return
    length = min(radius, radius * norm / max(scale, 1e-9))
    length = max(length, 6.0)
    ux, uy = vx / norm, -vy / norm  # image y points down
    tip = (cx + ux * length, cy + uy * length)
    draw.line((cx, cy, *tip), fill=(*rgb, 255), width=width)
    head = 7.0
    left = (tip[0] - head * (ux - 0.5 * uy), tip[1] - head * (uy + 0.5 * ux))
    right = (tip[0] - head * (ux + 0.5 * uy), tip[1] - head * (uy - 0.5 * ux))
    draw.polygon((tip, left, right), fill=(*rgb, 255))


def project_points(camera: Any, points: np.ndarray, width: int, height: int) -> np.ndarray:
    """Pixel coordinates ``(N, 2)`` (x right, y down; NaN behind the camera) of world ``points
    (N, 3)`` seen by a rendered perspective ``mujoco.MjvGLCamera`` in a ``width × height``
    frame."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    fwd = np.asarray(camera.forward, dtype=float)
    up = np.asarray(camera.up, dtype=float)
    right = np.cross(fwd, up)
    v = pts - np.asarray(camera.pos, dtype=float)
    z = v @ fwd
    near = float(camera.frustum_near)
    bottom, top = float(camera.frustum_bottom), float(camera.frustum_top)
    half_h = 0.5 * (top - bottom)
    half_w = half_h * width / height
    with np.errstate(divide="ignore", invalid="ignore"):
        sx = (v @ right) * near / z - float(camera.frustum_center)
        sy = (v @ up) * near / z - 0.5 * (top + bottom)
    px = np.column_stack([0.5 * width * (1 + sx / half_w), 0.5 * height * (1 - sy / half_h)])
    px[z <= 0] = np.nan
    return px


def robot_box_points(world: Any) -> np.ndarray:
    """World points ``(8·G, 3)``: the corners of each robot geom's bounding cube (centre ±
    bounding-sphere radius along the world axes) — a conservative outline of the robot."""
    m, d = world.model, world.data
    body = np.asarray(m.geom_bodyid)
    robot = np.flatnonzero(_is_robot_body(m, body, world.trunk_body_id))
    centres = d.geom_xpos[robot]
    radius = np.asarray(m.geom_rbound)[robot]
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    return (centres[:, None, :] + radius[:, None, None] * signs[None]).reshape(-1, 3)


def _is_robot_body(model: Any, bodies: np.ndarray, trunk: int) -> np.ndarray:
    """Whether each body id of ``bodies`` is the trunk or below it."""
    parent = np.asarray(model.body_parentid)
    inside = np.zeros(model.nbody, dtype=bool)
    for b in range(model.nbody):  # parents come before children in MuJoCo's body order
        inside[b] = b == trunk or (b > 0 and inside[parent[b]])
    return inside[bodies]


def bbox_px(px: np.ndarray) -> tuple[float, float]:
    """Width and height (px) of the bounding box of finite pixel points ``(N, 2)``."""
    ok = np.all(np.isfinite(px), axis=1)
    if not ok.any():
        return 0.0, 0.0
    p = px[ok]
    return float(np.ptp(p[:, 0])), float(np.ptp(p[:, 1]))


def distance_for_size(size_m: float, target_px: float, height_px: int, fovy_deg: float) -> float:
    """The camera distance (m) at which an object ``size_m`` across, seen face-on, spans
    ``target_px`` of a frame ``height_px`` tall with a vertical field of view ``fovy_deg``."""
    return size_m * height_px / (2.0 * target_px * math.tan(math.radians(fovy_deg) / 2.0))
