"""quadgsl.terrain: heightfields, box / STL obstacles, occupancy grids (see TerrainSpec)."""

from quadgsl.terrain.mesh import MeshObstacle
from quadgsl.terrain.spec import KINDS, TerrainSpec

__all__ = ["KINDS", "MeshObstacle", "TerrainSpec"]
