"""The looking phases of the grasp sequence: survey, inspect, parallax, the world contour.

1. survey: the camera high over the workspace (quill raised), view after view until one
   shows a region wholly inside it; its centroid on the table is the first estimate, the
   other regions seen are the next candidates.
2. inspect: the camera straight over the estimate; the object's whole silhouette (a second
   look, re-centred, when the first one cuts it); when nothing is there (the survey's
   first region was a shadow edge or a glint), the survey's next region.
3. parallax: two small transverse camera motions (x, then y: the second direction covers
   the first one's aperture problem); the height of each point of the extremal contour.
   With ``SequenceSetup.vision == "rgbd"`` the same phase takes one colour and depth frame
   at the inspection pose instead and measures the outline in metres through the RGB-D
   planner's path (`symgrasp.planner.rgbd.depth_outline`: the support plane, the object
   on it, each outline point at its own height): heights from depth, not parallax.

Images are taken only here, through the `Capture` callable the caller supplies, never in
the control loop. `world_contour` back-projects the inspection view's silhouette to the
heights parallax measured along it (the extremal contour) for the planner.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import FailureKind
from symgrasp.controllers.rig import Rig
from symgrasp.controllers.state import SequenceSetup, SequenceState
from symgrasp.controllers.wrist import Wrist
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.intrinsics import Intrinsics
from symgrasp.planner.parallax import height_from_parallax, measured_contour
from symgrasp.planner.rgbd import depth_outline
from symgrasp.planner.silhouette import Silhouette, SilhouetteConfig, find_silhouettes

HEIGHT_FILTER = 9  # median window of the parallax heights along the contour [points]
PARALLAX_STEP = 0.02  # transverse camera motion of each parallax view [m]
MAX_CANDIDATES = 4  # survey regions inspect tries before giving up
_OPTICAL_TO_CAM = np.array([1.0, -1.0, -1.0])  # `symgrasp.planner.camera`'s convention
VISION_YAW = 0.0  # tcp yaw while looking: image columns run along world y [rad]

# A camera: () -> (RGB image (H, W, 3) uint8, the camera model at the pose it was taken).
Capture = Callable[[], tuple[np.ndarray, PinholeCamera]]
# An RGB-D camera: () -> (RGB image (H, W, 3) uint8, depth along the optical axis (H, W)
# [m], the camera model at the pose it was taken).
CaptureDepth = Callable[[], tuple[np.ndarray, np.ndarray, PinholeCamera]]


class Looking:
    """The looking phases on a rig; each fills in the shared `SequenceState`.

    Args:
        rig: the robot on the scene.
        setup: workspace, table, friction and gripper.
        state: the sequence's state, written in place.
        wrist: the camera and pads in the tcp frame.
        capture: takes a wrist-camera image and returns it with its camera model.
        capture_depth: takes a colour and depth frame (``setup.vision == "rgbd"``).
    """

    def __init__(
        self,
        rig: Rig,
        setup: SequenceSetup,
        state: SequenceState,
        wrist: Wrist,
        capture: Capture,
        capture_depth: CaptureDepth | None = None,
    ):
        self.rig = rig
        self.setup = setup
        self.state = state
        self.wrist = wrist
        self.capture = capture
        self.capture_depth = capture_depth
        self.image: np.ndarray | None = None
        self.view_silhouettes: list[Silhouette] = []
        self.silhouette_config = (
            SilhouetteConfig() if setup.separate_touching else SilhouetteConfig(segmentation=None)
        )
        # table point [m] -> whether the caller put it off (clearing: a failed pick's
        # object); a view showing only such regions does not end the survey
        self.deferred: Callable[[np.ndarray], bool] = lambda xy: False

    def look_from(self, cam_xy: np.ndarray) -> tuple[list[Silhouette], PinholeCamera]:
        """Move the camera over `cam_xy` [m] (quill raised, `VISION_YAW`), take an image."""
        p_tcp = self.wrist.camera_over(self.rig.ik.kinematics, cam_xy, VISION_YAW)
        self.rig.move_to(p_tcp, VISION_YAW)
        image, camera = self.capture()
        self.image = image  # the last image taken
        try:
            return find_silhouettes(image, self.silhouette_config), camera
        except PlannerError:
            return [], camera

    def table_xy(self, camera: PinholeCamera, uv: np.ndarray) -> np.ndarray:
        """Where the ray through pixel `uv` meets the table top [m], shape (2,)."""
        return camera.intersect_plane(uv[None], self.setup.table_height)[0, :2]

    def nearest(self, silhouettes: list[Silhouette], camera: PinholeCamera) -> Silhouette:
        """The silhouette whose centroid is nearest the object estimate."""
        target = camera.project(np.array([[*self.state.object_xy, self.setup.table_height]]))
        return min(silhouettes, key=lambda sil: float(np.linalg.norm(sil.centroid - target[0])))

    def survey(self) -> None:
        """View after view until one shows a region wholly inside it (and not `deferred`);
        the candidates for inspect are every region seen, those wholly inside a view first
        (a region cut by the border is more often the arm's shadow than an object)."""
        inside: list[np.ndarray] = []
        cut: list[np.ndarray] = []
        for cam_xy in self.setup.survey_xy:
            silhouettes, camera = self.look_from(np.asarray(cam_xy, dtype=float))
            for sil in silhouettes:
                (cut if sil.touches_border else inside).append(self.table_xy(camera, sil.centroid))
            if any(not self.deferred(xy) for xy in inside):
                break
        if inside or cut:
            self.state.candidates = inside + cut
            self.state.object_xy = self.state.candidates[0]
            return
        raise ControlError(
            f"{len(self.setup.survey_xy)} survey views show nothing (an empty table, or an "
            "object larger than the wrist camera's view)",
            FailureKind.NO_OBJECT_IN_VIEW,
            views=len(self.setup.survey_xy),
        )

    def inspect(self) -> None:
        """Look straight down at each survey candidate in turn until one shows a whole
        silhouette; the last candidate's failure when none does."""
        st = self.state
        candidates = st.candidates or [st.object_xy]
        failure = None
        for xy in candidates[:MAX_CANDIDATES]:
            st.object_xy = np.asarray(xy, dtype=float)
            try:
                self._inspect_candidate()
                return
            except ControlError as err:
                failure = err
        raise failure

    def _inspect_candidate(self) -> None:
        st = self.state
        for _ in range(2):  # a second look if the first one cut the object
            silhouettes, camera = self.look_from(st.object_xy)
            if not silhouettes:
                raise ControlError("nothing in view over its estimate", FailureKind.LOST_OBJECT)
            sil = self.nearest(silhouettes, camera)
            st.object_xy = self.table_xy(camera, sil.centroid)
            if not sil.touches_border:
                st.view = (sil, camera)
                st.view_image = self.image
                self.view_silhouettes = silhouettes  # every object of the inspection view
                return
        raise ControlError("from the inspection pose", FailureKind.OUT_OF_VIEW)

    def parallax(self) -> None:
        """The extremal contour's heights: two transverse views, or the depth frame."""
        if self.setup.vision == "rgbd":
            self._depth()
            return
        st = self.state
        sil0, cam0 = st.view
        centre = cam0.position[:2]
        curves, cameras = [sil0.boundary], [cam0]
        for step in ((PARALLAX_STEP, 0.0), (0.0, PARALLAX_STEP)):
            silhouettes, camera = self.look_from(centre + np.array(step))
            if not silhouettes:
                raise ControlError("in a parallax view", FailureKind.LOST_OBJECT)
            curves.append(self.nearest(silhouettes, camera).boundary)
            cameras.append(camera)
        st.parallax = height_from_parallax(curves, cameras)

    def _depth(self) -> None:
        """One colour and depth frame from the inspection pose (`depth_heights`)."""
        if self.capture_depth is None:
            raise ControlError("vision 'rgbd' needs a depth camera", FailureKind.VISION)
        color, depth, camera = self.capture_depth()
        self.depth_heights(color, depth, camera, self.state.view[0].centroid)

    def depth_heights(
        self, color: np.ndarray, depth: np.ndarray, camera: PinholeCamera, near_px: np.ndarray
    ) -> None:
        """The contour from a colour and depth frame taken together: the outline of the
        object nearest ``near_px`` (u, v) [px], in metres, each point at its own height,
        through the RGB-D planner's path (`symgrasp.planner.rgbd.depth_outline`); sets the
        view, its image and the measured contour (``state.parallax``).

        Args:
            color: RGB (H, W, 3) uint8; depth: along the optical axis (H, W) [m];
            camera: the frame's camera model.
        """
        st = self.state
        K = camera.K
        intrinsics = Intrinsics(fx=K[0, 0], fy=K[1, 1], cx=K[0, 2], cy=K[1, 2])
        outline = depth_outline(color, depth, intrinsics, near_px=near_px)
        p_cam = outline.points_opt * _OPTICAL_TO_CAM  # optical (y down, z ahead) -> MuJoCo's
        p_world = p_cam @ camera.R_world_cam.T + camera.position
        st.view, st.view_image = (outline.silhouette, camera), color  # the contour's view
        self.image = color
        st.parallax = measured_contour(p_world)

    def world_contour(self) -> np.ndarray:
        """The inspected contour in the world, each point at its own parallax height.

        Each view-0 point goes back along its pixel ray to its triangulated height (median
        filtered along the contour over `HEIGHT_FILTER` points, clipped to the table and
        the contour's top); a point no view measured takes the fitted plane's height.
        Where a concave wall faces the camera the silhouette is that wall's bottom edge,
        not its top: per-point heights put those points where they are, a single plane
        through the rest would not.

        Returns:
            World points [m], shape (N, 3).
        """
        plane = self.state.parallax
        on_plane = plane.points_world
        h = np.where(np.isfinite(plane.heights), plane.heights, on_plane[:, 2])
        pad = HEIGHT_FILTER // 2
        wrapped = np.concatenate([h[-pad:], h, h[:pad]])
        windows = np.lib.stride_tricks.sliding_window_view(wrapped, HEIGHT_FILTER)
        h = np.clip(np.median(windows, axis=1), self.setup.table_height, None)
        h = np.minimum(h, h.max())
        origin = self.state.view[1].position
        rays = on_plane - origin
        return origin + ((h - origin[2]) / rays[:, 2])[:, None] * rays
