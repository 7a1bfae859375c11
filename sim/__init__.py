"""symgrasp.sim: composes the MuJoCo world, steps it and renders it.

Importing this package sets ``MUJOCO_GL`` to `GL_BACKEND` (unless already set) before
mujoco loads: the one place the GL backend is chosen (`symgrasp.sim.render` only reports it).
"""

import os

GL_BACKEND = "egl"  # off-screen rendering without a display

os.environ.setdefault("MUJOCO_GL", GL_BACKEND)
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
