"""symgrasp.controllers: a grasp turned into motion (IK, gripper, the grasp sequence).

Importing this package imports `sim` first, which sets ``MUJOCO_GL=egl`` (its one home)
before the controllers import mujoco.
"""

import symgrasp.sim  # noqa: F401
