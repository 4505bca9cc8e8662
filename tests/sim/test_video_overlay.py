"""Videos that explain themselves, checked on frames: the overlay panel and compass, the inset
map with walls, openings and plume, the plume from every stored filament (evenly subsampled),
the robot at least 120 px across, the plume-only video and the concentration plot's y-label."""

from __future__ import annotations

import mediapy
import numpy as np
import pytest

from quadgsl.sim import mission as M
from quadgsl.sim import plots
from quadgsl.sim.mission_task import Mission
from quadgsl.sim.mission_video import MissionVideoStyle, even_subsample, room_boxes
from quadgsl.sim.overlay import (
    bbox_px,
    distance_for_size,
    draw_panel,
    project_points,
    robot_box_points,
)
from quadgsl.sim.plume_video import PlumeVideoParams, write_plume_video
from quadgsl.sim.render import ffmpeg_ready


def _colour(frame: np.ndarray, rgb: tuple[int, int, int], tol: int = 30) -> np.ndarray:
    return np.all(np.abs(frame.astype(int) - np.array(rgb)) <= tol, axis=-1)


def test_panel_draws_text_and_arrows_in_the_corner():
    frame = np.full((480, 640, 3), 128, np.uint8)
    x0, y0, x1, y1 = draw_panel(
        frame, ["t = 1.0 s", "gas 3 ppm"], [((1.0, 0.0), (255, 80, 220), "go")]
    )
    assert (x0, y0) == (8, 8) and x1 > 250 and y1 > 60
    panel = frame[y0:y1, x0:x1]
    assert (panel.min(axis=-1) > 240).sum() > 30  # white text
    assert _colour(panel, (255, 80, 220)).sum() > 20  # the arrow
    assert np.all(frame[y1 + 1 :, :] == 128) and np.all(frame[:, x1 + 1 :] == 128)
    # an east arrow lies right of the compass centre
    compass = panel[: 8 + 2 * 34]  # above the labels
    cols = np.flatnonzero(_colour(compass, (255, 80, 220), 5).any(axis=0))
    cx = x1 - x0 - 8 - 34
    assert cols.min() >= cx - 8 and cols.max() > cx + 20


def test_even_subsample_spans_the_whole_set():
    pts = np.arange(1000.0)[:, None]
    sub = even_subsample(pts, 300)
    assert len(sub) == 300 and sub[0, 0] == 0 and sub[-1, 0] == 999
    assert np.all(np.diff(sub[:, 0]) >= 3)
    assert even_subsample(pts[:10], 300) is not None and len(even_subsample(pts[:10], 300)) == 10


def test_room_boxes_cover_walls_and_openings(lab_scenario):
    boxes = room_boxes(lab_scenario)
    assert len(boxes) == 6  # four walls, inlet, outlet
    inlet = boxes[4]
    assert inlet[2] == MissionVideoStyle().inlet_rgba


def test_camera_distance_gives_the_robot_its_pixels():
    s = MissionVideoStyle()
    assert s.camera_distance == pytest.approx(
        distance_for_size(s.robot_length_m, s.robot_px, s.height, s.fovy_deg)
    )
    assert s.robot_px >= 120


@pytest.fixture(scope="module")
def lab_mission_video(tmp_path_factory):
    out = tmp_path_factory.mktemp("video") / "m.mp4"
    setup = M.prepare_mission("lab", "random", "exp1", M.MissionConfig(max_steps=1))
    mission = Mission(setup, policy=setup.policy, video=out)
    mission.reset(0)
    mission.step(mission.policy_heading())
    video = mission._recorder
    assert video is not None
    frame = video.rec.render()
    raw = video.rec.renderer.render()  # the same scene without the overlays
    yield mission, video, frame, raw
    mission.close()


def test_mission_frame_has_overlay_and_map(lab_mission_video):
    _, video, frame, raw = lab_mission_video
    lines, arrows = video.overlay_lines()
    assert lines[0].startswith("t = ") and "gas" in lines[1] and "wind" in lines[2]
    assert lines[3].startswith("decision 1:") and {a[2] for a in arrows} == {"wind", "go"}
    diff = np.any(frame != raw, axis=-1)
    assert diff[:100, :300].mean() > 0.5  # the panel
    x0, y0, x1, y1 = video.minimap.draw(frame.copy(), np.zeros((0, 2)), np.zeros((0, 2)), (1, 1))
    inset = frame[y0:y1, x0:x1]
    assert _colour(inset, (235, 235, 230), 3).mean() > 0.3  # the floor of the map
    assert _colour(inset, (40, 100, 255), 3).sum() > 10  # the inlet
    assert _colour(inset, (255, 150, 20), 3).sum() > 10  # the outlet
    assert _colour(inset, (30, 170, 60), 3).sum() > 10  # plume filaments


def test_mission_frame_draws_every_stored_filament_up_to_the_limit(lab_mission_video):
    mission, video, _, _ = lab_mission_video
    drawn, total = video.filaments_drawn
    assert total > 0 and drawn == min(total, mission.cfg.video_max_filaments)


def test_mission_camera_keeps_the_robot_over_120_px(lab_mission_video):
    mission, video, _, _ = lab_mission_video
    rec, world = video.rec, mission.world
    rec.renderer.enable_segmentation_rendering()
    try:
        seg = rec.render()
    finally:
        rec.renderer.disable_segmentation_rendering()
    m = world.model
    ids, types = seg[..., 0], seg[..., 1]
    robot_geoms = np.flatnonzero(m.body_rootid[m.geom_bodyid] == m.body_rootid[world.trunk_body_id])
    mask = (types == 5) & np.isin(ids, robot_geoms)  # mjOBJ_GEOM
    xs = np.nonzero(mask)[1]
    assert np.ptp(xs) >= 120  # the robot's pixels, side on
    w, h = bbox_px(project_points(rec.gl_camera(), robot_box_points(world), 640, 480))
    assert max(w, h) >= 120  # the projected outline agrees
    assert w >= np.ptp(xs) - 2


def test_plume_video_frames(tiny_field, tmp_path):
    from quadgsl.plume.field import load_field

    field = load_field(tiny_field)
    out = tmp_path / "plume.mp4"
    res = write_plume_video(field, out, 0.0, 6.0, PlumeVideoParams(width=320, fps=10, speed=2))
    assert res["frames"] == 31 and res["max_filaments_in_a_frame"] > 0
    ffmpeg_ready()
    frames = mediapy.read_video(str(out))
    assert len(frames) == 31 and frames.shape[2] == 320
    last = frames[-1]
    assert _colour(last, (30, 170, 60), 40).sum() > 20  # filaments
    assert _colour(last, (220, 20, 20), 40).sum() > 10  # the source


def test_concentration_ylabel_fits_the_figure(tmp_path, monkeypatch):
    seen = {}
    save = plots._save

    def spy(plt, fig, path):
        fig.tight_layout()
        fig.canvas.draw()
        ax = fig.axes[0]
        seen["label"] = ax.yaxis.label.get_window_extent(fig.canvas.get_renderer())
        seen["fig"] = fig.bbox
        return save(plt, fig, path)

    monkeypatch.setattr(plots, "_save", spy)
    t = np.linspace(0, 60, 200)
    gas = np.sin(t) * 50 + 60
    plots.plot_concentration(tmp_path / "c.png", t, gas, unit="ppm above background")
    lab, fig = seen["label"], seen["fig"]
    assert lab.y0 >= fig.y0 and lab.y1 <= fig.y1 and lab.x0 >= fig.x0
