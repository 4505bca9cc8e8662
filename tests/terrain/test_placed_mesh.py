"""Scenario STL meshes as one obstacle model: the occupancy grid, the navigation grid and the
physics see the same top surface (concave shapes kept), and the grid maps include meshes."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from quadgsl.robot.world import build_world
from quadgsl.scenario import load_scenario
from quadgsl.search.maps import GridMaps
from quadgsl.sim.mission_setup import terrain_for_scenario
from quadgsl.terrain.grid import grid_shape
from quadgsl.terrain.mesh import top_height_map
from quadgsl.terrain.placed import PlacedMesh, height_map_boxes


def write_u_stl(path: Path) -> Path:
    """An ASCII STL of a U-shaped wall 0.4 m tall opening west: a 2 x 2 m room at (1..3, 1..3) m
    with 0.1 m walls on its south, east and north sides (concave: its hull holds the room)."""
    import trimesh  # local: test helper only

    parts = [
        trimesh.creation.box(bounds=np.array([[1.0, 1.0, 0.0], [3.0, 1.1, 0.4]])),
        trimesh.creation.box(bounds=np.array([[2.9, 1.0, 0.0], [3.0, 3.0, 0.4]])),
        trimesh.creation.box(bounds=np.array([[1.0, 2.9, 0.0], [3.0, 3.0, 0.4]])),
    ]
    trimesh.util.concatenate(parts).export(path, file_type="stl_ascii")
    return path


def test_height_map_boxes_cover_exactly_the_raised_cells():
    h = np.zeros((6, 8))
    h[1:3, 2:7] = 0.3
    h[4, 1:3] = 0.104
    boxes, heights = height_map_boxes(h, 0.5)
    assert len(boxes) == 2  # two merged rectangles
    area = {round(float(sx * sy), 6): float(z) for (_, _, sx, sy, _), z in zip(boxes, heights)}
    assert area == {2.5: pytest.approx(0.3), 0.5: pytest.approx(0.11)}  # rounded up to 1 cm


def test_a_concave_mesh_is_the_same_obstacle_for_occupancy_and_physics(tmp_path):
    stl = write_u_stl(tmp_path / "u.stl")
    mesh = PlacedMesh(str(stl), size=(4.0, 4.0))
    h = mesh.height_map()
    np.testing.assert_array_equal(h > 0, top_height_map((mesh,), h.shape, 0.05) > 0)
    assert h[40, 40] == 0.0 and h[21, 40] == pytest.approx(0.4)  # room free, south wall raised
    boxes, heights = mesh.boxes()
    assert (heights >= 0.4 - 1e-9).all()
    covered = np.zeros_like(h, dtype=bool)
    for cx, cy, sx, sy, _ in boxes:
        x0, y0 = int(round((cx - sx / 2) / 0.05)), int(round((cy - sy / 2) / 0.05))
        covered[y0 : y0 + int(round(sy / 0.05)), x0 : x0 + int(round(sx / 0.05))] = True
    np.testing.assert_array_equal(covered, h > 0)
    # a robot in the room stands on the floor (a convex hull would hold it on the roof)
    from quadgsl.terrain import TerrainSpec

    w = build_world(TerrainSpec(size=(4.0, 4.0), meshes=(mesh,)), start=(2.0, 2.0, 0.0))
    w.settle(0.5)
    assert w.trunk_position()[2] < 0.25 and w.foot_contacts().all()
    names = [mujoco.mj_id2name(w.model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(w.model.ngeom)]
    assert sum(str(n).startswith("mesh0_") for n in names) == len(boxes)


def test_scenario_meshes_reach_the_physics_and_the_grid_maps(tmp_path, tiny_scenario):
    write_u_stl(tmp_path / "u.stl")
    mesh_table = '[[meshes]]\npath = "u.stl"\n'
    text = Path(tiny_scenario).read_text().replace("[starts]", mesh_table + "[starts]")
    path = tmp_path / "tiny_u.toml"
    path.write_text(text)
    scen = load_scenario(path)
    terrain = terrain_for_scenario(scen)
    assert len(terrain.meshes) == 1 and isinstance(terrain.meshes[0], PlacedMesh)
    assert terrain.obstacle_height(2.0, 1.05) == pytest.approx(0.4)
    maps = GridMaps.from_field(_StillField(scen), 0.5)
    np.testing.assert_array_equal(maps.occupancy, scen.occupancy(0.5) & ~_source_cell(maps))
    assert maps.occupancy[2, 3]  # the south wall's cell (x 1.5..2, y 1..1.5)


class _StillField:
    """The sampling interface of a field without gas or wind (two frames)."""

    def __init__(self, scenario: object) -> None:
        self.scenario = scenario
        self.source = np.array([2.0, 1.0, 0.3])
        self.times = np.array([0.0, 1.0])

    def concentration_map(self, t: float, cell: float) -> np.ndarray:
        return np.zeros(grid_shape(self.scenario.size, cell))  # type: ignore[attr-defined]

    def wind_map(self, t: float, cell: float) -> np.ndarray:
        return np.zeros((*grid_shape(self.scenario.size, cell), 2))  # type: ignore[attr-defined]


def _source_cell(maps: GridMaps) -> np.ndarray:
    out = np.zeros(maps.shape, dtype=bool)
    out[maps.source_cell] = True
    return out
