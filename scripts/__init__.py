"""Command lines (`scripts.commands`) and experiments over the robot (`scripts.experiments`).

Importing this package imports `sim` first, which sets ``MUJOCO_GL=egl`` (its one home)
before anything here imports mujoco; `sim` itself never imports mujoco on import.
"""

import sim  # noqa: F401
