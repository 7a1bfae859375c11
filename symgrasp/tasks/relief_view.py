"""What the robot sees of the object in 3-D when it plans (`seen_3d`): the extremal
contour at its parallax heights, and the relief in the wrist camera's depth.

At the plan phase the camera is where the last parallax view left it. One depth frame
taken there (the simulated wrist camera's with its sensor noise, rendered from the true
pose, read with the pose the robot believes), masked by the extremal contour projected
into it, is the object's top surface (`symgrasp.planner.relief.Relief`): never the mesh.
"""

from __future__ import annotations

import numpy as np

from symgrasp.controllers.grasping import PAD_TOP_ABOVE_CONTOUR, TABLE_CLEARANCE
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.lifting3d import PadBand, Seen3D, looks_extruded
from symgrasp.planner.relief import Relief, relief_from_depth
from symgrasp.sim.render import wrist_camera


def seen_relief(
    depth: np.ndarray,
    camera: PinholeCamera,
    world_contour: np.ndarray,
    table_height: float,
) -> Relief | None:
    """The relief in one depth image from where the camera is now.

    Args:
        depth: the wrist camera's depth frame [m], shape (H, W).
        camera: the wrist camera as the robot believes it was.
        world_contour: the extremal contour in the world [m], shape (N, 3).
        table_height: world z of the table top [m].

    Returns:
        The relief, or None when the depth image shows too little of it.
    """
    try:
        boundary = camera.project(np.asarray(world_contour, float))
        return relief_from_depth(depth, camera, boundary, table_height)
    except PlannerError:
        return None


def episode_seen_3d(episode) -> Seen3D | None:
    """What a `symgrasp.tasks.episode.GraspEpisode`'s robot saw in 3-D as it plans: the
    world contour at its parallax heights, its relief in a depth frame from where the
    camera is (`seen_relief`) and the pad band of `symgrasp.controllers.grasping`; None
    when it looks extruded (`symgrasp.planner.lifting3d.looks_extruded`: the outline's
    ranking then holds as it is)."""
    camera = episode.believed(wrist_camera(episode.scene))
    points = np.asarray(episode.sequence.looking.world_contour(), float)
    setup = episode.sequence.setup
    relief = seen_relief(episode.depth_frame(), camera, points, setup.table_height)
    band = PadBand(setup.pad_height, PAD_TOP_ABOVE_CONTOUR, TABLE_CLEARANCE)
    seen = Seen3D(points, relief, band)
    return None if looks_extruded(seen) else seen
