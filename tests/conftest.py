"""Offscreen rendering in the tests needs an OpenGL backend without a display."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
