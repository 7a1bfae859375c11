"""Command lines (`symgrasp.scripts.commands`) and experiments over the robot (`symgrasp`).

Importing this package imports `sim` first, which sets ``MUJOCO_GL=egl`` (its one home)
before anything here imports mujoco; `sim` itself never imports mujoco on import.
"""

import symgrasp.sim  # noqa: F401
