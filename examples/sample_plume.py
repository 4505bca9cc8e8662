"""Read a shipped plume field: concentration and wind at points, and a navigation-grid map.
Run: python examples/sample_plume.py"""

import numpy as np

from quadgsl.plume.field import load_field

field = load_field("empty15")
sx, sy, sz = field.source
points = np.array([[sx + d, sy, 0.3] for d in (1.0, 3.0, 6.0)] + [[sx - 2.0, sy, 0.3]])
for t in (60.0, 120.0):
    c = field.concentration(points, t)
    print(f"t={t:5.0f} s  ppm at 1/3/6 m downwind and 2 m upwind: {np.round(c, 3)}")
print("mean wind (m/s):", field.mean_wind())
grid = field.concentration_map(120.0, cell=0.5)
print("navigation grid", grid.shape, "max ppm", grid.max().round(3))
