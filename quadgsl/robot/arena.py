"""The arena of a world, composed with dm_control's PyMJCF: a floor plane or bump heightfield, box
and STL obstacles, lights and cameras (:func:`build_arena`), and its simulation options
(:class:`ArenaParams`). :mod:`quadgsl.robot.world` attaches the robot and compiles it.

World frame: x east, y north, z up, origin at the map's south-west corner; the lowest ground is
z = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from quadgsl import QuadgslError, ensure_gl_backend
from quadgsl.terrain.placed import PlacedMesh
from quadgsl.terrain.spec import TerrainSpec


@dataclass(frozen=True)
class ArenaParams:
    """Simulation and look of the arena."""

    #: Physics step (s): 2 ms keeps the kp-25 servos with their ~0.01 armature stable and accurate.
    timestep: float = 0.002
    #: Euler with MuJoCo's implicit joint damping (eulerdamp on): the servos' only velocity term is
    #: the joint damping (the position actuators have no kv), so this is the same integration as
    #: implicitfast — bit for bit, tested — and skips implicitfast's velocity-derivative pass.
    integrator: str = "Euler"
    #: MuJoCo's constraint-island discovery: one robot is one island, so finding islands is pure
    #: overhead (~2.5 µs of a ~36 µs step on a rough map; bit-identical off, tested).
    islands: bool = False
    #: Depth (m) of the heightfield's base box below z = 0: MuJoCo's hfield base_z (any > 0).
    hfield_base: float = 0.05
    #: The plane under a rough map sits this far below z = 0 (m), so valleys touch the hfield only.
    plane_below_hfield: float = 0.01
    #: Offscreen framebuffer (px): the largest video frame size the renderer can use.
    offscreen_size: tuple[int, int] = (1920, 1080)
    #: Rendering grid of the floor plane (m): MuJoCo draws a plane as quads of this size, so a fine
    #: value multiplies the triangles the (software) renderer fills; 1 m costs nothing visible.
    plane_grid: float = 1.0
    #: Checker texture on the rough ground (a motion cue in videos). Off: texture sampling on the
    #: software renderer costs ~8 of 18 ms per 640 x 480 frame on the benchmark map.
    ground_texture: bool = False
    #: Tessellation of round geoms in renders (slices, stacks).
    render_slices: int = 16
    render_stacks: int = 8
    #: Ground checker tile (m).
    checker_tile: float = 0.5


#: The default arena.
DEFAULT_ARENA = ArenaParams()

#: Largest physics step accepted (s): beyond it the position servos are not simulated reliably.
MAX_TIMESTEP = 0.01


def check_timestep(timestep) -> float:
    """The physics step as a float in (0, MAX_TIMESTEP] s; QuadgslError naming the value if not."""
    try:
        ts = float(timestep)
    except (TypeError, ValueError):
        raise QuadgslError(f"timestep must be a number of seconds, got {timestep!r}") from None
    if not (math.isfinite(ts) and 0.0 < ts <= MAX_TIMESTEP):
        raise QuadgslError(f"timestep={timestep!r} s is outside (0, {MAX_TIMESTEP}] s")
    return ts


#: Geoms of the world collide with the robot's (robot: contype 0 / conaffinity 1; world: 1 / 0), so
#: neither robot-robot nor world-world pairs are ever tested.
_WORLD_CONTACT = dict(contype=1, conaffinity=0)


def build_arena(terrain: TerrainSpec, arena: ArenaParams = ArenaParams()) -> Any:
    """The arena as a ``dm_control.mjcf`` RootElement (without the robot)."""
    ensure_gl_backend()
    from dm_control import mjcf  # local: heavy (~0.3 s), needed only to compose a world

    root = mjcf.RootElement(model="quadgsl_world")
    _set_options(root, terrain, arena)
    _add_materials(root, terrain, arena)
    _add_ground(root, terrain, arena)
    _add_obstacles(root, terrain)
    lx, ly = terrain.size
    root.worldbody.add(
        "camera",
        name="overview",
        pos=(lx / 2, -0.25 * ly, 0.9 * max(lx, ly)),
        xyaxes=(1, 0, 0, 0, 0.8, 0.6),
        fovy=50,
    )
    return root


def _set_options(root: Any, terrain: TerrainSpec, arena: ArenaParams) -> None:
    """Compiler, physics and visual options of the arena's MJCF ``root``."""
    root.compiler.angle = "radian"
    root.option.timestep = arena.timestep
    root.option.integrator = arena.integrator
    if not arena.islands:
        root.option.flag.island = "disable"
    vis_global = getattr(root.visual, "global")
    vis_global.offwidth, vis_global.offheight = arena.offscreen_size
    vis_global.azimuth, vis_global.elevation = -130.0, -25.0
    root.visual.quality.offsamples = 0
    root.visual.quality.shadowsize = 0
    # coarser tessellation of spheres/capsules/cylinders (MuJoCo's default 28 x 16): ~15 % less
    # software-GL time per frame, invisible at the robot's size in a 640 x 480 frame
    root.visual.quality.numslices = arena.render_slices
    root.visual.quality.numstacks = arena.render_stacks
    root.visual.headlight.ambient = (0.35, 0.35, 0.35)
    root.visual.headlight.diffuse = (0.6, 0.6, 0.6)
    root.visual.headlight.specular = (0.0, 0.0, 0.0)
    lx, ly = terrain.size
    root.statistic.center = (lx / 2, ly / 2, 0.2)
    root.statistic.extent = float(max(lx, ly))


def _add_materials(root: Any, terrain: TerrainSpec, arena: ArenaParams) -> None:
    """The skybox, the floor checker and the ground, block and mesh materials."""
    lx, ly = terrain.size
    root.asset.add(
        "texture",
        type="skybox",
        builtin="gradient",
        rgb1=(0.4, 0.6, 0.8),
        rgb2=(0, 0, 0),
        width=256,
        height=1536,
    )
    root.asset.add(
        "texture",
        name="grid",
        type="2d",
        builtin="checker",
        rgb1=(0.2, 0.3, 0.4),
        rgb2=(0.1, 0.2, 0.3),
        mark="edge",
        markrgb=(0.8, 0.8, 0.8),
        width=300,
        height=300,
    )
    reps = (max(1.0, lx / arena.checker_tile), max(1.0, ly / arena.checker_tile))
    root.asset.add("material", name="grid", texture="grid", texrepeat=reps, reflectance=0.0)
    if arena.ground_texture:
        root.asset.add(
            "texture",
            name="ground",
            type="2d",
            builtin="checker",
            rgb1=(0.45, 0.53, 0.36),
            rgb2=(0.38, 0.46, 0.3),
            width=64,
            height=64,
        )
        root.asset.add(
            "material",
            name="ground",
            texture="ground",
            texrepeat=reps,
            specular=0.1,
            reflectance=0.0,
        )
    else:  # the bumps show by their shading
        root.asset.add(
            "material", name="ground", rgba=(0.42, 0.5, 0.33, 1.0), specular=0.1, reflectance=0.0
        )
    root.asset.add("material", name="wood", rgba=(0.72, 0.52, 0.3, 1.0), reflectance=0.0)
    root.asset.add("material", name="mesh_obstacle", rgba=(0.6, 0.6, 0.65, 1.0), reflectance=0.0)


def _add_ground(root: Any, terrain: TerrainSpec, arena: ArenaParams) -> None:
    """The sun light and the ground: a plane, or a heightfield over a hidden catch plane."""
    lx, ly = terrain.size
    wb = root.worldbody
    wb.add(
        "light",
        name="sun",
        pos=(lx / 2, ly / 2, 5.0),
        dir=(0.3, 0.2, -1.0),
        directional=True,
        castshadow=False,
        diffuse=(0.7, 0.7, 0.7),
    )
    centre = (lx / 2, ly / 2, 0.0)
    if terrain.is_rough:
        heights = terrain.heights()
        ny, nx = heights.shape
        peak = max(float(heights.max()), 1e-4)
        root.asset.add(
            "hfield",
            name="terrain",
            nrow=ny,
            ncol=nx,
            size=(lx / 2, ly / 2, peak, arena.hfield_base),
        )
        wb.add(
            "geom",
            name="terrain",
            type="hfield",
            hfield="terrain",
            pos=centre,
            material="ground",
            **_WORLD_CONTACT,
        )
        # catches a robot that walks off the map; hidden (group 3) as the heightfield covers the map
        wb.add(
            "geom",
            name="floor",
            type="plane",
            size=(lx / 2 + 5, ly / 2 + 5, arena.plane_grid),
            pos=(lx / 2, ly / 2, -arena.plane_below_hfield),
            material="grid",
            group=3,
            **_WORLD_CONTACT,
        )
    else:
        wb.add(
            "geom",
            name="floor",
            type="plane",
            size=(lx / 2 + 5, ly / 2 + 5, arena.plane_grid),
            pos=centre,
            material="grid",
            **_WORLD_CONTACT,
        )


def _add_obstacles(root: Any, terrain: TerrainSpec) -> None:
    """The terrain's box blocks and mesh obstacles."""
    wb = root.worldbody
    for k, ((cx, cy, sx, sy, yaw), h) in enumerate(zip(terrain.boxes, terrain.box_heights)):
        wb.add(
            "geom",
            name=f"box{k}",
            type="box",
            size=(sx / 2, sy / 2, h / 2),
            pos=(cx, cy, h / 2),
            euler=(0, 0, yaw),
            material="wood",
            **_WORLD_CONTACT,
        )
    for k, m in enumerate(terrain.meshes):
        if isinstance(m, PlacedMesh):  # concave scenario mesh: its top surface as boxes
            boxes, heights = m.boxes()
            for j, ((cx, cy, sx, sy, _), h) in enumerate(zip(boxes, heights)):
                wb.add(
                    "geom",
                    name=f"mesh{k}_{j}",
                    type="box",
                    size=(sx / 2, sy / 2, h / 2),
                    pos=(cx, cy, h / 2),
                    material="mesh_obstacle",
                    **_WORLD_CONTACT,
                )
            continue
        verts, faces = m.local_geometry()
        root.asset.add("mesh", name=f"mesh{k}", vertex=verts.ravel(), face=faces.ravel())
        wb.add(
            "geom",
            name=f"mesh{k}",
            type="mesh",
            mesh=f"mesh{k}",
            pos=(m.x, m.y, m.z),
            euler=(0, 0, m.yaw),
            material="mesh_obstacle",
            **_WORLD_CONTACT,
        )
