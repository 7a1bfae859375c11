"""symgrasp.planner: pure geometry and vision for two-finger and parallel-jaw grasps.

This package never imports mujoco: it plans from any camera image or closed curve.

Conventions (written down once, here):
    Image: pixel (u, v) = (column, row); row 0 is the top of the picture; images are
        NumPy arrays of shape (H, W) or (H, W, 3), RGB channel order, uint8. Pixel centres
        sit at integer (u, v); the pixel (0, 0) covers [-0.5, 0.5]^2 (see planner/camera.py).
    Image-space curves: points (x, y) = (u, v) in pixels. Because v grows downwards, a
        curve that looks counter-clockwise on screen is clockwise in (u, v); every planar
        routine works in the right-handed frame it is given and says so. The silhouette
        code converts boundaries to the planner's orientation (counter-clockwise in the
        coordinates handed to `Contour.fit`).
    Planar contours: closed curves r(s), arc length s, counter-clockwise, unit tangent t,
        inward normal n = (-t2, t1), signed curvature kappa > 0 where convex.
    Angles in radians. Lengths in the contour's own units (pixels or metres).
"""

from symgrasp.planner.errors import PlannerError, SymgraspError

__all__ = ["PlannerError", "SymgraspError"]
