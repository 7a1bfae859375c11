"""plan_image end to end on synthetic images of known ellipses (pixels and metres)."""

import numpy as np
import pytest

from symgrasp.planner.camera import PinholeCamera, look_at
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.pipeline import plan_image
from symgrasp.sim import synthetic as syn

CENTRE = np.array([310.0, 235.0])
AXES = (130.0, 80.0)
ANGLE = 0.6


def _axis_ends(centre, axes, angle):
    """Endpoints of the minor and the major axis, each (2, 2)."""
    major = np.array([np.cos(angle), np.sin(angle)])
    minor = np.array([-np.sin(angle), np.cos(angle)])
    return (
        np.array([centre + axes[1] * minor, centre - axes[1] * minor]),
        np.array([centre + axes[0] * major, centre - axes[0] * major]),
    )


def _contact_error(contacts, ends):
    """Largest contact distance to the two axis endpoints, either finger order."""
    return min(
        np.linalg.norm(contacts - ends, axis=1).max(),
        np.linalg.norm(contacts[::-1] - ends, axis=1).max(),
    )


def _ellipse_image(seed=0):
    outline = syn.ellipse_outline(CENTRE, AXES, ANGLE)
    style = syn.SceneStyle(noise_sigma=6.0, blur_sigma=1.0, gradient=0.3)
    return syn.render([outline], [(40, 90, 210)], style, seed=seed)


@pytest.mark.parametrize("use_snake", [False, True], ids=["silhouette", "snake"])
def test_ellipse_gives_the_two_axis_grasps_within_1px(use_snake):
    result = plan_image(_ellipse_image(), use_snake=use_snake)
    assert result.method == ("snake" if use_snake else "silhouette")
    assert not result.metric and (result.width, result.height) == (640, 480)
    (obj,) = result.objects
    type1 = [k for k, g in enumerate(obj.grasps) if g.kind == "1"]
    assert len(type1) == 2
    minor, major = _axis_ends(CENTRE, AXES, ANGLE)
    best, other = obj.contacts_px[type1[0]], obj.contacts_px[type1[1]]
    # The minor axis is squeeze-stable and ranked first; the major axis is unstable.
    assert _contact_error(best, minor) < 1.0
    assert _contact_error(other, major) < 1.0
    assert obj.grasps[type1[0]].stability > 0 > obj.grasps[type1[1]].stability
    np.testing.assert_allclose(obj.contacts_px[:, 0], [g.p1 for g in obj.grasps])
    assert obj.contour_world is None and obj.contacts_world is None


def test_metric_plan_under_an_oblique_camera():
    """World ellipse at z = 0.04 m seen from an off-axis camera: contacts within 1 mm."""
    height = 0.04
    centre, axes, angle = np.array([0.02, -0.01]), (0.05, 0.032), 0.4
    camera = PinholeCamera.from_fovy(
        640, 480, 60.0, look_at((0.09, -0.07, 0.3), (0.02, -0.01, 0.0), up=(0.0, 1.0, 0.0))
    )
    world_xy = syn.ellipse_outline(centre, axes, angle, n=3000)
    world = np.column_stack([world_xy, np.full(len(world_xy), height)])
    image = syn.render([camera.project(world)], [(220, 200, 40)], syn.SceneStyle(noise_sigma=4))
    result = plan_image(image, camera=camera, plane_height=height)
    assert result.metric and result.plane_height == height
    (obj,) = result.objects
    type1 = [k for k, g in enumerate(obj.grasps) if g.kind == "1"]
    assert len(type1) == 2
    minor, major = _axis_ends(centre, axes, angle)
    assert _contact_error(obj.contacts_world[type1[0], :, :2], minor) < 1e-3
    assert _contact_error(obj.contacts_world[type1[1], :, :2], major) < 1e-3
    np.testing.assert_allclose(obj.contacts_world[..., 2], height)
    reprojected = camera.project(obj.contacts_world.reshape(-1, 3)).reshape(-1, 2, 2)
    np.testing.assert_allclose(obj.contacts_px, reprojected, atol=1e-9)
    perimeter = np.sum(np.linalg.norm(np.diff(world_xy, axis=0, append=world_xy[:1]), axis=1))
    assert obj.contour_world.length == pytest.approx(perimeter, rel=0.005)


def test_gripper_and_friction_filter():
    image = _ellipse_image()
    narrow = ParallelJawGripper(jaw_thickness=10, jaw_depth=30, max_opening=120, clearance=5)
    (obj,) = plan_image(image, gripper=narrow).objects
    assert obj.grasps and not any(g.accessible for g in obj.grasps)
    assert all("too wide" in g.reason for g in obj.grasps)
    wide = ParallelJawGripper(jaw_thickness=10, jaw_depth=30, max_opening=400, clearance=5)
    (obj,) = plan_image(image, gripper=wide).objects
    assert obj.grasps[0].accessible
    # mu = 0: not even the frictionless axis grasps are strictly inside the friction cone.
    (obj,) = plan_image(image, mu=0.0).objects
    assert obj.grasps == ()


def test_several_objects_and_the_border():
    outlines = [
        syn.ellipse_outline((170.0, 160.0), (60.0, 40.0), 0.2),
        syn.blob_outline((430.0, 300.0), 95.0, [(3, 0.06, 0.3)]),
        syn.ellipse_outline((630.0, 60.0), (45.0, 35.0), 0.0),  # cut by the border
    ]
    image = syn.render(outlines, [(200, 40, 40), (40, 160, 60), (20, 20, 90)], seed=3)
    single = plan_image(image)
    assert len(single.objects) == 1 and single.objects[0].index == 0
    assert np.linalg.norm(single.objects[0].silhouette.centroid - [430.0, 300.0]) < 3.0
    every = plan_image(image, all_objects=True)
    assert [o.index for o in every.objects] == [0, 1, 2]
    assert [o.partly_visible for o in every.objects] == [False, False, True]
    assert every.objects[2].grasps == () and every.objects[1].grasps
    snakes = plan_image(image, all_objects=True, use_snake=True)
    for plan, truth in zip(snakes.objects[:2], outlines[1::-1], strict=True):
        _, points = plan.contour.sample(300)
        assert syn.distance_to_outline(points, truth).mean() < 1.0


def test_errors():
    image = _ellipse_image()
    camera = PinholeCamera.from_fovy(640, 480, 60.0, look_at((0, 0, 0.3), (0, 0, 0)))
    with pytest.raises(PlannerError, match="both a camera and a plane_height"):
        plan_image(image, camera=camera)
    small = PinholeCamera.from_fovy(320, 240, 60.0, look_at((0, 0, 0.3), (0, 0, 0)))
    with pytest.raises(PlannerError, match="320x240"):
        plan_image(image, camera=small, plane_height=0.0)
    table = syn.render([], [], syn.SceneStyle(noise_sigma=5.0))
    with pytest.raises(PlannerError, match="no object found"):
        plan_image(table)
    with pytest.raises(PlannerError, match="no object found"):
        plan_image(table, use_snake=True)
    cut = syn.render([syn.ellipse_outline((20.0, 240.0), (80.0, 50.0), 0.0)], [(250, 250, 250)])
    with pytest.raises(PlannerError, match="touches the image border"):
        plan_image(cut)


@pytest.mark.slow
def test_rendered_wrist_image_of_an_extruded_ellipse():
    """MuJoCo wrist-camera image from the inspection pose -> metric plan on the top face."""
    from symgrasp.controllers.rig import Rig
    from symgrasp.controllers.sequence import GraspSequence, SequenceSetup
    from symgrasp.sim.compose import build_scene
    from symgrasp.sim.objects import load_object
    from symgrasp.sim.render import SceneRenderer, wrist_camera
    from symgrasp.sim.robot import gripper_from_model, gripper_geometry
    from symgrasp.sim.workspace import TABLE_HEIGHT
    from symgrasp.tasks.setup import SURVEY_XY

    obj = load_object("ellipse")
    scene = build_scene([obj], 0.5, 3)
    body = int(scene.ids.object_bodies[0])
    scene.settle(2.0)
    setup = SequenceSetup(
        survey_xy=SURVEY_XY,
        table_height=TABLE_HEIGHT,
        mu=0.5,
        gripper=gripper_from_model(scene.model),
        pad_height=gripper_geometry(scene.model).pad_height,
    )
    renderer = SceneRenderer(scene)
    capture = lambda: (renderer.wrist_rgb(), wrist_camera(scene))  # noqa: E731
    sequence = GraspSequence(Rig(scene.model, scene.data), setup, capture, None, body, lambda: 0)
    for phase in ("survey", "inspect"):
        assert sequence.run_phase(phase).ok
    image, camera = capture()
    renderer.close()
    R, p = scene.data.xmat[body].reshape(3, 3), scene.data.xpos[body]
    top = np.column_stack([obj.outline, np.full(len(obj.outline), obj.height / 2)]) @ R.T + p
    result = plan_image(image, camera=camera, plane_height=float(top[:, 2].mean()))
    (plan,) = result.objects
    _, points = plan.contour_world.sample(400)
    assert syn.distance_to_outline(points, top[:, :2]).mean() < 0.2e-3
    # The axis grasps of the outline (semi-axes from its extent along its principal axes).
    centred = top[:, :2] - top[:, :2].mean(axis=0)
    axes_dirs = np.linalg.svd(centred, full_matrices=False)[2]
    semi = np.abs(centred @ axes_dirs.T).max(axis=0)
    centre = top[:, :2].mean(axis=0)
    angle = np.arctan2(axes_dirs[0, 1], axes_dirs[0, 0])
    minor, major = _axis_ends(centre, semi, angle)
    type1 = [k for k, g in enumerate(plan.grasps) if g.kind == "1"]
    assert _contact_error(plan.contacts_world[type1[0], :, :2], minor) < 1e-3
    assert _contact_error(plan.contacts_world[type1[1], :, :2], major) < 1e-3


def _ring_image(centre=(320.0, 240.0), outer=150.0, hole=90.0):
    outlines = [syn.ellipse_outline(centre, (r, r), 0.0) for r in (outer, hole)]
    # the hole in the table colour: exact for the default style (no gradient, no texture)
    return syn.render(outlines, [(30, 30, 200), syn.SceneStyle().table_rgb])


def test_ring_hole_is_planned_with_expansive_grasps():
    gripper = ParallelJawGripper(jaw_thickness=8, jaw_depth=24, max_opening=640, clearance=3)
    (obj,) = plan_image(_ring_image(), gripper=gripper).objects
    # the outer plan is the compressive one, as without holes: diameters of the 300 px disc
    assert obj.grasps and all(g.compressive for g in obj.grasps)
    assert all(g.width == pytest.approx(300.0, abs=0.5) for g in obj.grasps if g.kind == "1")
    (hole,) = obj.holes
    assert hole.grasps and not any(g.compressive for g in hole.grasps)
    for g, contacts in zip(hole.grasps, hole.contacts_px, strict=True):
        assert g.kind == "1"
        assert g.width == pytest.approx(180.0, abs=0.3)  # measured 180.06 to 180.08
        np.testing.assert_allclose(g.midpoint, [320.0, 240.0], atol=0.3)
        np.testing.assert_allclose(contacts, [g.p1, g.p2])
        # 24 px flat pads in a 90 px hole: sagitta 0.8 px > 0.48 px tolerance, on the edges
        assert g.bridging and g.executable
    _, points = hole.contour.sample(400)
    np.testing.assert_allclose(np.linalg.norm(points - [320.0, 240.0], axis=1), 90.0, atol=0.2)
    assert hole.contour_world is None and hole.contacts_world is None


def test_no_holes_no_hole_plans():
    (obj,) = plan_image(_ellipse_image()).objects
    assert obj.holes == ()
    (obj,) = plan_image(_ring_image(), use_snake=True).objects
    assert obj.holes == ()


def test_metric_hole_plan():
    """A ring at z = 0.01 m (hole radius 25 mm) seen from an oblique camera."""
    height, centre = 0.01, np.array([0.01, 0.0])
    camera = PinholeCamera.from_fovy(
        640, 480, 60.0, look_at((0.05, -0.04, 0.25), (0.01, 0.0, 0.0), up=(0.0, 1.0, 0.0))
    )
    outlines = []
    for radius in (0.045, 0.025):
        xy = syn.ellipse_outline(centre, (radius, radius), 0.0, n=3000)
        outlines.append(camera.project(np.column_stack([xy, np.full(len(xy), height)])))
    image = syn.render(outlines, [(30, 30, 200), syn.SceneStyle().table_rgb])
    (obj,) = plan_image(image, camera=camera, plane_height=height).objects
    (hole,) = obj.holes
    assert hole.grasps
    for g, world in zip(hole.grasps, hole.contacts_world, strict=True):
        assert g.width == pytest.approx(0.05, abs=5e-4)
        np.testing.assert_allclose(np.linalg.norm(world[:, :2] - centre, axis=1), 0.025, atol=3e-4)
    reprojected = camera.project(hole.contacts_world.reshape(-1, 3)).reshape(-1, 2, 2)
    np.testing.assert_allclose(hole.contacts_px, reprojected, atol=1e-9)


def test_thin_bar_plans():
    """A 400 x 4 px bar (issue 12: it vanished with a message about 150 px^2)."""
    c, s = np.cos(0.3), np.sin(0.3)
    bar = np.array([[-200, -2], [200, -2], [200, 2], [-200, 2]]) @ [[c, s], [-s, c]] + [320, 240]
    (obj,) = plan_image(syn.render([bar], [(30, 30, 200)])).objects
    assert obj.grasps[0].width == pytest.approx(4.0, abs=0.5)  # 4.31 measured with noise 3
