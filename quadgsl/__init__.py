"""quadgsl: a MuJoCo full-body quadruped simulator with olfaction for gas-source localization."""

from __future__ import annotations

import os
from pathlib import Path

__version__ = "0.1.0"

#: Repository / install root holding assets/, fields/ and scenarios/.
ROOT = Path(__file__).resolve().parent.parent
ASSETS = ROOT / "assets"
FIELDS = ROOT / "fields"
SCENARIOS = ROOT / "scenarios"


class QuadgslError(Exception):
    """A user-facing error: the CLI prints its message on one line and exits non-zero."""


def ensure_gl_backend() -> str:
    """Pick a headless OpenGL backend (EGL) when MUJOCO_GL is unset. Call before importing mujoco
    rendering. Returns the backend in force."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
    return os.environ["MUJOCO_GL"]
