"""``TerrainSpec``: everything that defines a map's ground — size, flat or rough (bumps from a
seed), box obstacles ("wooden cubic blocks") and STL mesh obstacles.

World frame (docs/design.md): x east, y north, z up, origin at the map's south-west corner; the
ground's lowest level is z = 0. Boxes are ``(K, 5)`` rows ``[cx, cy, sx, sy, yaw]`` (centre, full
side lengths, yaw) standing on z = 0 with heights ``(K,)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from quadgsl import QuadgslError
from quadgsl.terrain import heightfield as hf
from quadgsl.terrain.mesh import MeshObstacle, inside_convex
from quadgsl.terrain.occupancy import (
    DEFAULT_CELL,
    DEFAULT_FINE,
    ROBOT_FOOTPRINT_RADIUS,
    occupancy_grid,
)
from quadgsl.terrain.placed import PlacedMesh

KINDS = ("flat", "rough")


@dataclass(frozen=True)
class TerrainSpec:
    """A map's ground and obstacles (validated on construction; bad values raise QuadgslError)."""

    #: Map size (Lx, Ly) in metres.
    size: tuple[float, float] = (6.0, 6.0)
    #: "flat" (a plane) or "rough" (a bump heightfield).
    kind: str = "flat"
    #: Peak bump height (m) of a rough map: 3 cm is a rugged lawn for a 0.19 m tall robot.
    bump_height: float = 0.03
    #: Lattice spacing of the bumps (m): about one stride, so every step meets a new slope.
    bump_spacing: float = 0.25
    #: Heightfield sample spacing (m): 5 cm resolves a 0.25 m bump with ~5 samples per flank.
    resolution: float = 0.05
    #: Seed of the bump field.
    seed: int = 0
    #: Box obstacles ``(K, 5)`` rows ``[cx, cy, sx, sy, yaw]``.
    boxes: tuple[tuple[float, float, float, float, float], ...] = ()
    #: Box heights (K,) in metres.
    box_heights: tuple[float, ...] = ()
    #: STL obstacles: convex solids placed by origin and yaw (MeshObstacle) or scenario meshes
    #: placed by scale and offset, kept concave (PlacedMesh).
    meshes: tuple[MeshObstacle | PlacedMesh, ...] = ()
    #: Optional heightfield file (.npz from ``save_heightfield``) used instead of generated bumps.
    heightfield_file: str | None = None
    _cache: dict[str, np.ndarray] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        try:
            size = tuple(float(v) for v in self.size)
        except (TypeError, ValueError):
            raise QuadgslError(
                f"terrain size must be (Lx, Ly) numbers, got {self.size!r}"
            ) from None
        if len(size) != 2 or not all(np.isfinite(size)) or min(size) <= 0:
            raise QuadgslError(f"terrain size must be two positive lengths, got {self.size!r}")
        object.__setattr__(self, "size", size)
        if self.kind not in KINDS:
            raise QuadgslError(f"terrain kind must be one of {'|'.join(KINDS)}, got {self.kind!r}")
        if not (0 < self.resolution <= min(size) / 2):
            raise QuadgslError(
                f"terrain resolution must be in (0, {min(size) / 2}] m, got {self.resolution}"
            )
        if self.heightfield_file is not None and self.kind != "rough":
            raise QuadgslError(
                f"terrain heightfield_file {self.heightfield_file} needs kind 'rough', "
                f"got {self.kind!r}"
            )
        if self.kind == "rough" and self.heightfield_file is None:
            if not (0 < self.bump_height <= hf.MAX_BUMP_HEIGHT):
                raise QuadgslError(
                    f"terrain bump_height must be in (0, {hf.MAX_BUMP_HEIGHT}] m, "
                    f"got {self.bump_height}"
                )
            if self.bump_spacing < 2 * self.resolution:
                raise QuadgslError(
                    f"terrain bump_spacing {self.bump_spacing} m must be >= 2 x resolution "
                    f"{self.resolution} m"
                )
        boxes = (
            np.asarray(self.boxes, dtype=float).reshape(-1, 5)
            if len(self.boxes)
            else np.zeros((0, 5))
        )
        heights = np.asarray(self.box_heights, dtype=float).reshape(-1)
        if len(heights) != len(boxes):
            raise QuadgslError(f"terrain has {len(boxes)} boxes but {len(heights)} box_heights")
        if not np.isfinite(boxes).all() or (boxes[:, 2:4] <= 0).any() or (heights <= 0).any():
            raise QuadgslError(
                "terrain boxes need finite values, positive sides and positive heights"
            )
        object.__setattr__(self, "boxes", tuple(tuple(float(v) for v in b) for b in boxes))
        object.__setattr__(self, "box_heights", tuple(float(h) for h in heights))
        object.__setattr__(self, "meshes", tuple(self.meshes))
        for m in self.meshes:
            if not isinstance(m, (MeshObstacle, PlacedMesh)):
                raise QuadgslError(
                    f"terrain meshes must be MeshObstacle or PlacedMesh, got {type(m).__name__}"
                )

    # -- construction helpers ----------------------------------------------------------------------
    def with_values(self, **changes: Any) -> TerrainSpec:
        """A copy with some fields changed (validated)."""
        return replace(self, **changes)

    def with_random_boxes(
        self,
        count: int,
        rng: np.random.Generator,
        side: tuple[float, float] = (0.2, 0.5),
        keep_clear: tuple[float, float, float] | None = None,
    ) -> TerrainSpec:
        """A copy with ``count`` random cubic blocks added (side U(side), height = side, any yaw).

        ``keep_clear = (x, y, r)``: no block within ``r`` m of that point (e.g. the robot's start).
        """
        boxes, heights = list(self.boxes), list(self.box_heights)
        lx, ly = self.size
        tries = 0
        while len(boxes) < len(self.boxes) + count:
            tries += 1
            if tries > 1000 * max(count, 1):
                raise QuadgslError(f"cannot place {count} blocks on a {lx} x {ly} m map")
            s = float(rng.uniform(*side))
            cx, cy = rng.uniform(s, lx - s), rng.uniform(s, ly - s)
            if (
                keep_clear is not None
                and np.hypot(cx - keep_clear[0], cy - keep_clear[1]) < keep_clear[2] + s
            ):
                continue
            boxes.append((float(cx), float(cy), s, s, float(rng.uniform(0, np.pi / 2))))
            heights.append(s)
        return replace(self, boxes=tuple(boxes), box_heights=tuple(heights))

    # -- ground ------------------------------------------------------------------------------------
    def boxes_array(self) -> np.ndarray:
        """Boxes ``(K, 5)`` ``[cx, cy, sx, sy, yaw]``."""
        return np.asarray(self.boxes, dtype=float).reshape(-1, 5)

    @property
    def is_rough(self) -> bool:
        return self.kind == "rough"

    def heights(self) -> np.ndarray:
        """Ground heights ``(ny, nx)`` (m; zeros for a flat map) sampled at :attr:`resolution`, edge
        to edge: sample ``(iy, ix)`` lies at ``(ix * rx, iy * ry)`` (see :meth:`sample_spacing`)."""
        if "heights" not in self._cache:
            if not self.is_rough:
                h = np.zeros(hf.grid_samples(self.size, self.resolution), np.float32)
            elif self.heightfield_file is not None:
                h, res = hf.load_heightfield(self.heightfield_file)
                expect = hf.grid_samples(self.size, res)
                if h.shape != expect:
                    raise QuadgslError(
                        f"{self.heightfield_file}: heightfield {h.shape} at {res} m does not "
                        f"cover the {self.size[0]} x {self.size[1]} m map (needs {expect})"
                    )
            else:
                rng = np.random.default_rng(self.seed)
                h = hf.bump_heightfield(
                    self.size, self.bump_height, self.bump_spacing, self.resolution, rng
                )
            h.setflags(write=False)
            self._cache["heights"] = h
        return self._cache["heights"]

    def sample_spacing(self) -> tuple[float, float]:
        """``(rx, ry)``: the actual x and y spacing (m) of the :meth:`heights` samples."""
        ny, nx = self.heights().shape
        return self.size[0] / (nx - 1), self.size[1] / (ny - 1)

    @property
    def peak_height(self) -> float:
        """Highest ground (m) of the heightfield (0 for a flat map)."""
        return float(self.heights().max())

    def ground_height(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Height (m) of the ground surface at world ``x, y`` (heightfield, box tops, mesh tops)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        return np.maximum(self._heightfield_at(x, y), self.obstacle_height(x, y))

    def obstacle_height(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Top (m) of the boxes and meshes over world ``x, y`` (0 where none): the ground without
        the heightfield."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        h = np.zeros(np.broadcast(x, y).shape)
        for k in range(len(self.boxes) + len(self.meshes)):
            h = np.maximum(h, self.obstacle_top(k, x, y))
        return h

    def obstacle_top(self, k: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Top (m) of obstacle ``k`` over world ``x, y`` (0 off it): boxes first, then meshes."""
        if k < len(self.boxes):
            cx, cy, sx, sy, yaw = self.boxes[k]
            c, s = np.cos(yaw), np.sin(yaw)
            lx = c * (x - cx) + s * (y - cy)
            ly = -s * (x - cx) + c * (y - cy)
            inside = (np.abs(lx) <= sx / 2) & (np.abs(ly) <= sy / 2)
            return np.where(inside, self.box_heights[k], 0.0)
        m = self.meshes[k - len(self.boxes)]
        if isinstance(m, PlacedMesh):
            return m.top_at(x, y)
        return np.where(inside_convex(m.footprint(), x, y), m.top(), 0.0)

    def obstacle_name(self, k: int) -> str:
        """Obstacle ``k`` for a message: ``box K at (cx, cy)`` or ``mesh PATH``."""
        if k < len(self.boxes):
            cx, cy, sx, sy, _ = self.boxes[k]
            return f"box {k} ({sx:g} x {sy:g} m at ({cx:g}, {cy:g}) m)"
        return f"mesh {self.meshes[k - len(self.boxes)].path}"

    def _heightfield_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        if not self.is_rough:
            return np.zeros(np.broadcast(x, y).shape)
        h = self.heights()
        rx, ry = self.sample_spacing()
        # bilinear on the sample lattice (MuJoCo triangulates each cell; the two differ by < 1 mm
        # on 5 cm cells of smooth bumps)
        return hf.height_at(h, 1.0, x / rx, y / ry)

    # -- navigation --------------------------------------------------------------------------------
    def occupancy(
        self, cell: float = DEFAULT_CELL, dilate_radius: float = ROBOT_FOOTPRINT_RADIUS
    ) -> np.ndarray:
        """Occupancy ``(ny, nx)`` bool at ``cell`` m: boxes and mesh footprints, dilated by
        ``dilate_radius`` m (default: the default robot's footprint radius)."""
        return occupancy_grid(
            self.size, self.boxes_array(), cell, dilate_radius, DEFAULT_FINE, self.meshes
        )


def load_terrain_file(path: str | Path) -> np.ndarray:
    """Heights of a shipped or saved heightfield file (convenience for ``heightfield_file``)."""
    return hf.load_heightfield(path)[0]
