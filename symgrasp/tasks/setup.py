"""What the robot's sequence knows of the simulated world before an episode starts, and
the simulated sensors' and monitors' settings shared by the grasp and clearing tasks."""

from __future__ import annotations

import numpy as np

from symgrasp.controllers.state import SequenceSetup
from symgrasp.sim.render import SceneRenderer
from symgrasp.sim.robot import gripper_from_model, gripper_geometry
from symgrasp.sim.scene import Scene
from symgrasp.sim.workspace import TABLE_HEIGHT, WORKSPACE

SETTLE_MAX_TIME = 2.0  # [s]
# MuJoCo's instability warnings: after any of them MuJoCo has reset the state.
BLOW_UP_WARNINGS = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")
# Survey views: the camera over two points splitting the workspace along y (each view
# covers about 0.22 m x 0.29 m of the table from the raised quill).
SURVEY_XY = np.array(
    [
        [0.5 * (WORKSPACE.x_min + WORKSPACE.x_max), (1 - f) * WORKSPACE.y_min + f * WORKSPACE.y_max]
        for f in (0.25, 0.75)
    ]
)

# The simulated depth camera's noise [m] (a structured-light sensor's at 0.3 m is 1-2 mm)
# and the stream of the episode's seed it is drawn from.
DEPTH_NOISE_M = 0.001
DEPTH_NOISE_STREAM = 7


def sequence_setup(
    scene: Scene, mu: float, grasp_mode: str = "external", vision: str = "silhouette"
) -> SequenceSetup:
    """What the robot's sequence knows of this world before it starts: the survey views,
    the table, mu, the gripper measured in the compiled model and how it measures heights."""
    return SequenceSetup(
        survey_xy=SURVEY_XY,
        table_height=TABLE_HEIGHT,
        mu=mu,
        gripper=gripper_from_model(scene.model),
        pad_height=gripper_geometry(scene.model).pad_height,
        grasp_mode=grasp_mode,
        vision=vision,
    )


def noisy_depth(renderer: SceneRenderer, seed: int) -> np.ndarray:
    """The wrist camera's depth along its optical axis [m] (H, W), with a depth sensor's
    noise: Gaussian, `DEPTH_NOISE_M`, drawn from ``seed`` (an episode's adversity seed)."""
    depth = renderer.wrist_depth().astype(float)
    rng = np.random.default_rng([seed, DEPTH_NOISE_STREAM])
    return depth + rng.normal(0.0, DEPTH_NOISE_M, depth.shape)
