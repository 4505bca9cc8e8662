"""Headless video of a world: offscreen ``mujoco.Renderer`` (EGL), a camera that follows the trunk,
extra geoms drawn by callbacks (plume filaments, trajectories), mp4 through mediapy, written
atomically.

Speed: shadows and reflections are off and ``model.vis.quality.offsamples = 0`` (no multisampling);
on this 2-core machine that renders 640 × 480 several times faster than the default visuals
(benchmarks/bench_render.py). Frames stream to ffmpeg while the rollout runs, so memory stays flat.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quadgsl import QuadgslError, ensure_gl_backend
from quadgsl.io import atomic_path

ensure_gl_backend()

import mujoco  # noqa: E402  (after choosing the GL backend)


def _headless_fallback() -> None:
    """If mujoco chose its GLFW (windowed) context because it was imported before MUJOCO_GL was
    set, and there is no display, switch the offscreen renderer to EGL (what ensure_gl_backend asks
    for)."""
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return
    if os.environ.get("MUJOCO_GL", "egl").lower() != "egl":
        return
    try:
        from mujoco.rendering.classic import gl_context  # local: only without a display
    except ImportError:  # pragma: no cover - another mujoco layout
        return
    cls = getattr(gl_context, "GLContext", None)
    if cls is not None and getattr(cls, "__module__", "").startswith("mujoco.glfw"):
        from mujoco.egl import GLContext as EGLContext  # local: only without a display

        gl_context.GLContext = EGLContext


_headless_fallback()

#: A callback ``fn(scene: mujoco.MjvScene, data: mujoco.MjData) -> None`` adding geoms to a frame.
GeomCallback = Callable[["mujoco.MjvScene", "mujoco.MjData"], None]
#: A callback ``fn(frame)`` drawing into a rendered ``(height, width, 3) uint8`` frame in place.
FrameCallback = Callable[[np.ndarray], None]


@dataclass(frozen=True)
class CameraParams:
    """The follow camera (a tracking ``MjvCamera`` on the trunk)."""

    #: Distance from the trunk (m): the 0.3 m robot fills about a third of a 640 px frame.
    distance: float = 1.3
    #: Azimuth (deg): looking from behind-left of a robot walking east.
    azimuth: float = 135.0
    #: Elevation (deg, negative looks down).
    elevation: float = -22.0
    #: Field-of-view margin: none (uses the model's default 45 deg fovy).


@dataclass(frozen=True)
class RenderParams:
    """Visual switches of the recorder (defaults chosen for speed)."""

    #: Shadows cost a depth pass per light: off.
    shadows: bool = False
    #: Reflections re-render the scene mirrored: off.
    reflections: bool = False
    #: Multisampling of the offscreen buffer: 0 (none) — the dominant cost on a software GL.
    offsamples: int = 0
    #: x264 preset: "veryfast" encodes ~3x faster than ffmpeg's default "medium" at a smaller file
    #: for these flat-shaded frames (191 vs 64 frames/s at 640 x 480).
    ffmpeg_preset: str = "veryfast"
    #: Extra geoms the scene can hold for callbacks (points of a plume, trajectory segments).
    max_geom: int = 12000


def ffmpeg_ready() -> str:
    """Point mediapy at an ffmpeg binary (the system one, else imageio-ffmpeg's); returns its
    path."""
    import mediapy  # local: optional video dependency

    exe = shutil.which("ffmpeg")
    if exe is None:
        try:
            import imageio_ffmpeg  # local: optional, used without a system ffmpeg
        except ImportError as exc:  # pragma: no cover - a declared dependency
            raise QuadgslError(
                "video needs ffmpeg: install imageio-ffmpeg or a system ffmpeg"
            ) from exc
        exe = imageio_ffmpeg.get_ffmpeg_exe()
        mediapy.set_ffmpeg(exe)
    return exe


def add_points(
    scene: mujoco.MjvScene,
    points: np.ndarray,
    radius: float | np.ndarray,
    rgba: tuple[float, float, float, float],
) -> int:
    """Append spheres at ``points (N, 3)`` (world, m) of ``radius`` (scalar or (N,)); returns how
    many fit in the scene (geoms beyond ``scene.maxgeom`` are dropped). Cost ≈ 2 µs per point (one
    ``mjv_initGeom`` each): subsample large clouds."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    start = scene.ngeom
    n = min(len(pts), scene.maxgeom - start)
    if n <= 0:
        return 0
    geoms = scene.geoms  # a fresh tuple of all maxgeom wrappers per access: fetch once
    eye = np.eye(3).ravel()
    color = np.asarray(rgba, dtype=np.float32)
    sphere = int(mujoco.mjtGeom.mjGEOM_SPHERE)
    radius = np.asarray(radius, dtype=float)
    if radius.ndim == 0:
        size = np.full(3, float(radius))
        for i in range(n):
            mujoco.mjv_initGeom(geoms[start + i], sphere, size, pts[i], eye, color)
    else:
        sizes = np.repeat(np.broadcast_to(radius, (len(pts),))[:n, None], 3, axis=1)
        for i in range(n):
            mujoco.mjv_initGeom(geoms[start + i], sphere, sizes[i], pts[i], eye, color)
    scene.ngeom = start + n
    return n


def add_polyline(
    scene: mujoco.MjvScene,
    points: np.ndarray,
    width: float,
    rgba: tuple[float, float, float, float],
) -> int:
    """Append capsule segments joining consecutive ``points (N, 3)`` (world, m); returns their
    count."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    start = scene.ngeom
    n = min(max(len(pts) - 1, 0), scene.maxgeom - start)
    if n <= 0:
        return 0
    geoms = scene.geoms
    color = np.asarray(rgba, dtype=np.float32)
    capsule = int(mujoco.mjtGeom.mjGEOM_CAPSULE)
    zeros, eye = np.zeros(3), np.eye(3).ravel()
    for i in range(n):
        g = geoms[start + i]
        mujoco.mjv_initGeom(g, capsule, zeros, zeros, eye, color)
        mujoco.mjv_connector(g, capsule, width, pts[i], pts[i + 1])
    scene.ngeom = start + n
    return n


def add_box(
    scene: mujoco.MjvScene,
    centre: np.ndarray,
    half_sizes: np.ndarray,
    rgba: tuple[float, float, float, float],
) -> int:
    """Append an axis-aligned box at ``centre (3,)`` with ``half_sizes (3,)`` (world, m); returns
    1, or 0 when the scene is full."""
    if scene.ngeom >= scene.maxgeom:
        return 0
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        g,
        int(mujoco.mjtGeom.mjGEOM_BOX),
        np.asarray(half_sizes, dtype=float),
        np.asarray(centre, dtype=float),
        np.eye(3).ravel(),
        np.asarray(rgba, dtype=np.float32),
    )
    scene.ngeom += 1
    return 1


class VideoRecorder:
    """Record frames of ``world`` (a :class:`quadgsl.robot.world.World`) into an mp4.

    ``maybe_capture(t)`` grabs a frame when simulation time ``t`` (s) reaches the next frame time
    (every ``1 / fps`` s); ``capture()`` grabs one now and returns it ``(height, width, 3) uint8``;
    ``extra_geoms(fn)`` registers a callback drawing into each frame; ``save(path)`` finishes the
    video and moves it atomically to ``path``. ``camera``: ``None`` = the follow camera (a tracking
    camera on the trunk), or the name / id of a model camera: ``"overview"`` (the arena's, looking
    over the map from the south) or ``"track"`` (the robot's own trackcom camera).
    """

    def __init__(
        self,
        world,
        width: int = 640,
        height: int = 480,
        fps: float = 30.0,
        camera: str | int | None = None,
        camera_params: CameraParams = CameraParams(),
        render_params: RenderParams = RenderParams(),
    ):
        if width <= 0 or height <= 0 or fps <= 0:
            raise QuadgslError(
                f"video size and fps must be positive, got {width}x{height} at {fps}"
            )
        model = world.model
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise QuadgslError(
                f"video {width}x{height} exceeds the offscreen buffer "
                f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}"
            )
        self.world = world
        self.render_params = render_params
        self.width, self.height, self.fps = int(width), int(height), float(fps)
        model.vis.quality.offsamples = render_params.offsamples
        try:
            self.renderer = mujoco.Renderer(
                model, height=self.height, width=self.width, max_geom=render_params.max_geom
            )
        except Exception as exc:  # mujoco.FatalError: no usable OpenGL context
            raise QuadgslError(
                f"cannot open an offscreen OpenGL context ({exc}); headless machines need "
                "MUJOCO_GL=egl set before mujoco is first imported (quadgsl.ensure_gl_backend())"
            ) from None
        # close the GL context before interpreter teardown even if the caller forgets close()
        # (mujoco's own __del__ then fails noisily at exit)
        self._finalizer = weakref.finalize(self, self.renderer.close)
        flags = self.renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = render_params.shadows
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = render_params.reflections
        self.option = mujoco.MjvOption()
        if camera is None:
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            cam.trackbodyid = world.trunk_body_id
            cam.distance = camera_params.distance
            cam.azimuth = camera_params.azimuth
            cam.elevation = camera_params.elevation
            self.camera: mujoco.MjvCamera | int | str = cam
        elif isinstance(camera, str):  # a model camera; robot cameras carry the attachment prefix
            self.camera = world._id(mujoco.mjtObj.mjOBJ_CAMERA, camera)
        else:
            self.camera = int(camera)
        self._callbacks: list[GeomCallback] = []
        self._overlays: list[FrameCallback] = []
        self._next_t = 0.0
        self.frames_written = 0
        self._tmpdir: str | None = None
        self._writer = None
        self._tmp_file: Path | None = None

    def refresh_terrain(self) -> None:
        """Re-upload the heightfield to the GPU context after ``World.replace_terrain``."""
        model = self.world.model
        ctx = getattr(self.renderer, "_mjr_context", None)
        gl = getattr(self.renderer, "_gl_context", None)
        if ctx is None:  # pragma: no cover - another mujoco Renderer layout
            raise QuadgslError(
                "this mujoco Renderer does not expose its context; make a new VideoRecorder"
            )
        if gl is not None:
            gl.make_current()
        for hf in range(model.nhfield):
            mujoco.mjr_uploadHField(model, ctx, hf)

    def extra_geoms(self, callback: GeomCallback) -> None:
        """Register ``callback(scene, data)``, called after the scene update of every frame."""
        self._callbacks.append(callback)

    def overlay(self, callback: FrameCallback) -> None:
        """Register ``callback(frame)``, drawing into every rendered frame (text, a compass)."""
        self._overlays.append(callback)

    def render(self) -> np.ndarray:
        """The current frame ``(height, width, 3) uint8`` (not written to the video)."""
        self.renderer.update_scene(self.world.data, self.camera, self.option)
        scene = self.renderer.scene
        n_model = scene.ngeom
        for fn in self._callbacks:
            fn(scene, self.world.data)
        if getattr(self.renderer, "_segmentation_rendering", False):
            geoms = scene.geoms
            for i in range(n_model, scene.ngeom):  # extra geoms are not model objects
                geoms[i].segid = -1
        frame: np.ndarray = self.renderer.render()
        if frame.dtype == np.uint8:  # not a segmentation or depth render
            for draw in self._overlays:
                draw(frame)
        return frame

    def gl_camera(self) -> mujoco.MjvGLCamera:
        """The camera of the last :meth:`render` (its pose and frustum, for projections)."""
        return self.renderer.scene.camera[0]

    def capture(self) -> np.ndarray:
        """Render the current state, append it to the video and return it ``(height, width, 3)``
        uint8."""
        frame = self.render()
        self._ensure_writer().add_image(frame)
        self.frames_written += 1
        return frame

    def maybe_capture(self, t: float) -> bool:
        """Capture when ``t`` (s) has reached the next frame time; returns whether it did."""
        if t + 1e-9 < self._next_t:
            return False
        self.capture()
        self._next_t += 1.0 / self.fps
        if self._next_t <= t:  # fell behind (e.g. t jumped): resume from now
            self._next_t = t + 1.0 / self.fps
        return True

    def save(self, path: str | Path) -> Path:
        """Finish the video and move it to ``path`` (.mp4) atomically; returns ``path``."""
        path = Path(path)
        if self.frames_written == 0:
            raise QuadgslError(f"no frames captured, nothing to write to {path}")
        if self._writer is not None:
            self._writer.__exit__(None, None, None)
        self._writer = None
        with atomic_path(path) as tmp:
            shutil.move(str(self._tmp_file), tmp)
        self._cleanup()
        return path

    def close(self) -> None:
        """Release the renderer and drop an unsaved video."""
        if self._writer is not None:
            self._writer.__exit__(None, None, None)
            self._writer = None
        self._cleanup()
        self._finalizer()

    def __enter__(self) -> VideoRecorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _ensure_writer(self):
        if self._writer is None:
            import mediapy  # local: optional video dependency

            ffmpeg_ready()
            self._tmpdir = tempfile.mkdtemp(prefix="quadgsl_video_")
            weakref.finalize(self, shutil.rmtree, self._tmpdir, True)  # an unsaved video is dropped
            self._tmp_file = Path(self._tmpdir) / "video.mp4"
            self._writer = mediapy.VideoWriter(
                self._tmp_file,
                shape=(self.height, self.width),
                fps=self.fps,
                ffmpeg_args=["-preset", self.render_params.ffmpeg_preset],
            )
            self._writer.__enter__()
        return self._writer

    def _cleanup(self) -> None:
        if self._tmpdir is not None:
            shutil.rmtree(self._tmpdir, ignore_errors=True)
            self._tmpdir = None
