import os

# Headless rendering for every test that renders.
os.environ.setdefault("MUJOCO_GL", "egl")
