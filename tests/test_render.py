"""Off-screen rendering: the planner's camera model against rendered pixels, depth, masks."""

import cv2
import mujoco
import numpy as np
import pytest
from matplotlib.path import Path

from symgrasp.planner.silhouette import find_silhouettes
from symgrasp.sim import render
from symgrasp.sim.compose import build_scene
from symgrasp.sim.errors import SimError
from symgrasp.sim.objects import list_objects, load_object
from symgrasp.sim.workspace import TABLE_HEIGHT

ARM_Q = np.array([-0.4, 1.1, 0.0, 0.5])  # quill raised: the inspection height
MARKER_RADIUS = 0.004  # [m]
# Marker positions in the camera's own frame, as fractions of the half field of view.
MARKER_FRACTIONS = [(0.0, 0.0), (0.7, 0.0), (-0.6, 0.5), (0.3, -0.75), (-0.8, -0.8)]


def _pose_arm(scene, q):
    scene.data.qpos[scene.ids.arm_qpos] = q
    scene.data.ctrl[scene.ids.arm_actuators] = q
    mujoco.mj_forward(scene.model, scene.data)


def _table_point_in_view(scene, fx, fy):
    """World point on the table seen at fractions (fx, fy) of the half field of view.

    Computed from MuJoCo's camera pose and fovy alone (not from symgrasp.planner.camera).
    """
    m, d = scene.model, scene.data
    cam = scene.ids.wrist_cam
    R = d.cam_xmat[cam].reshape(3, 3)
    half_h = np.tan(np.deg2rad(m.cam_fovy[cam]) / 2)
    width, height = m.cam_resolution[cam]
    ray = R @ np.array([fx * half_h * width / height, fy * half_h, -1.0])
    s = (TABLE_HEIGHT + MARKER_RADIUS - d.cam_xpos[cam][2]) / ray[2]
    return d.cam_xpos[cam] + s * ray


@pytest.fixture(scope="module")
def marker_scene():
    """Small spheres resting on the table at known points across the wrist image."""
    markers = [load_object("sphere", size=2 * MARKER_RADIUS) for _ in MARKER_FRACTIONS]
    scene = build_scene(markers, mu=0.5, seed=0)
    _pose_arm(scene, ARM_Q)
    points = [_table_point_in_view(scene, fx, fy) for fx, fy in MARKER_FRACTIONS]
    for k, p in enumerate(points):
        scene.place(k, p, np.array([1.0, 0, 0, 0]))
    _pose_arm(scene, ARM_Q)  # place() resets the robot to home
    renderer = render.SceneRenderer(scene)
    yield scene, renderer, np.array(points)
    renderer.close()


def test_projected_world_points_land_on_the_rendered_markers(marker_scene):
    scene, renderer, points = marker_scene
    camera = render.wrist_camera(scene)
    assert (camera.width, camera.height) == (640, 480)
    uv = camera.project(points)
    seg = renderer.wrist_segmentation()
    for k in range(len(points)):
        rows, cols = np.nonzero(seg == k)
        assert len(rows) > 50, f"marker {k} not visible"
        centroid = np.array([cols.mean(), rows.mean()])
        assert np.linalg.norm(centroid - uv[k]) < 0.5, (k, centroid, uv[k])


def test_rgb_shows_the_markers_where_the_segmentation_does(marker_scene):
    _, renderer, _ = marker_scene
    rgb = renderer.wrist_rgb().astype(float)
    assert rgb.shape == (480, 640, 3)
    seg = renderer.wrist_segmentation()
    marker, table = seg >= 0, seg == -1
    colour_marker = rgb[marker].mean(axis=0)
    colour_table = rgb[table].mean(axis=0)
    assert np.linalg.norm(colour_marker - colour_table) > 40  # distinct colours
    # nearly every marker pixel is closer to the marker colour than to the table colour
    near_marker = np.linalg.norm(rgb - colour_marker, axis=2) < np.linalg.norm(
        rgb - colour_table, axis=2
    )
    assert (near_marker & marker).sum() > 0.9 * marker.sum()


def test_depth_is_the_distance_along_the_optical_axis(marker_scene):
    scene, renderer, points = marker_scene
    depth = renderer.wrist_depth()
    seg = renderer.wrist_segmentation()
    cam_z = scene.data.cam_xpos[scene.ids.wrist_cam][2]
    # the camera looks straight down: the table's depth is its height below the camera
    assert np.median(depth[seg == -1]) == pytest.approx(cam_z - TABLE_HEIGHT, abs=1e-3)
    # the top of the central marker
    v, u = np.round(render.wrist_camera(scene).project(points[:1])[0][::-1]).astype(int)
    top = TABLE_HEIGHT + 2 * MARKER_RADIUS
    assert depth[v, u] == pytest.approx(cam_z - top, abs=1e-3)
    assert 0.25 <= cam_z - TABLE_HEIGHT <= 0.35


def test_marker_area_matches_its_projected_disc(marker_scene):
    scene, renderer, points = marker_scene
    camera = render.wrist_camera(scene)
    seg = renderer.wrist_segmentation()
    f = camera.K[0, 0]
    distance = scene.data.cam_xpos[scene.ids.wrist_cam][2] - points[0][2]
    expected = np.pi * (f * MARKER_RADIUS / distance) ** 2
    assert (seg == 0).sum() == pytest.approx(expected, rel=0.05)


def test_scene_camera_frame():
    scene = build_scene([load_object("box")], mu=0.5, seed=0)
    renderer = render.SceneRenderer(scene)
    frame = renderer.scene_rgb()
    assert frame.shape == (720, 1280, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # not a blank frame
    small = renderer.scene_rgb((320, 240))
    assert small.shape == (240, 320, 3)
    with pytest.raises(SimError, match="cannot render 4000x3000"):
        renderer.scene_rgb((4000, 3000))
    renderer.close()


def test_missing_gl_is_a_clear_error(monkeypatch):
    scene = build_scene([], mu=0.5, seed=0)

    def no_gl(*args, **kwargs):
        raise RuntimeError("Cannot initialize a EGL device display")

    no_gl.__module__ = mujoco.GLContext.__module__  # the EGL backend, failing
    monkeypatch.setattr(render, "_CONTEXTS", render._Contexts())  # no GL context yet
    monkeypatch.setattr(mujoco, "GLContext", no_gl)
    with pytest.raises(SimError, match=r"install libegl1 libgl1-mesa-dri \(Debian\)"):
        render.SceneRenderer(scene).wrist_rgb()


def _object_in_view(name):
    """Scene with object `name` resting on the table near the wrist image centre."""
    obj = load_object(name)
    scene = build_scene([obj], mu=0.5, seed=0)
    _pose_arm(scene, ARM_Q)
    p = _table_point_in_view(scene, 0.1, -0.1)
    quat = obj.rest_quats[0]
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, quat)
    lowest = np.min(obj.vertices @ R.reshape(3, 3)[2])
    scene.place(0, np.array([p[0], p[1], TABLE_HEIGHT - lowest]), quat)
    _pose_arm(scene, ARM_Q)
    return scene


def _silhouette_iou(name):
    """IoU of the planner's silhouette (pixel centres inside its sub-pixel boundary) and
    the rendered segmentation mask with its holes filled (the silhouette is the outline)."""
    scene = _object_in_view(name)
    renderer = render.SceneRenderer(scene, samples=render.PLANNER_SAMPLES)  # as the planner's
    rgb = renderer.wrist_rgb()
    seg = (renderer.wrist_segmentation() == 0).astype(np.uint8)
    renderer.close()
    chains, _ = cv2.findContours(seg, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    truth = np.zeros_like(seg)
    cv2.drawContours(truth, chains, -1, 1, thickness=-1)
    silhouettes = find_silhouettes(rgb)
    assert len(silhouettes) == 1 and not silhouettes[0].touches_border
    v, u = np.mgrid[0 : seg.shape[0], 0 : seg.shape[1]]
    inside = Path(silhouettes[0].boundary).contains_points(np.c_[u.ravel(), v.ravel()])
    mask = inside.reshape(seg.shape)
    truth = truth.astype(bool)
    return (mask & truth).sum() / (mask | truth).sum()


@pytest.mark.parametrize("name", ["egg", "u_shape", "star", "box", "sphere"])
def test_silhouette_agrees_with_the_segmentation(name):
    assert _silhouette_iou(name) >= 0.98


@pytest.mark.slow
@pytest.mark.parametrize("name", list_objects())
def test_silhouette_agrees_with_the_segmentation_for_every_object(name):
    assert _silhouette_iou(name) >= 0.98


def test_camera_over_a_point_sees_it_at_the_image_centre():
    from symgrasp.scripts.commands.contact_sheet import camera_over

    scene = build_scene([load_object("box")], mu=0.5, seed=5)
    for p in ([0.45, -0.2, TABLE_HEIGHT], [0.6, 0.22, TABLE_HEIGHT], scene.object_position(0)):
        camera_over(scene, np.array(p))
        camera = render.wrist_camera(scene)
        centre = np.array([(camera.width - 1) / 2, (camera.height - 1) / 2])
        np.testing.assert_allclose(camera.project(np.array([p]))[0], centre, atol=1e-6)
        assert scene.data.qpos[scene.ids.arm_qpos[2]] == 0.0  # quill raised


def test_the_open_jaws_stay_out_of_the_wrist_image():
    """Over an empty table, with the jaws fully open, every pixel sees the table."""
    scene = build_scene([], mu=0.5, seed=0)
    _pose_arm(scene, ARM_Q)
    renderer = render.SceneRenderer(scene)
    depth = renderer.wrist_depth()
    renderer.close()
    cam = scene.ids.wrist_cam
    assert scene.data.ten_length[scene.ids.jaw_tendon] == pytest.approx(0.1)
    R = scene.data.cam_xmat[cam].reshape(3, 3)
    assert R[2, 2] == pytest.approx(1.0)  # looking straight down: the table is one depth
    expected = scene.data.cam_xpos[cam][2] - TABLE_HEIGHT
    assert np.abs(depth - expected).max() < 1e-3


def _fresh_images(scene):
    """Wrist RGB, depth and segmentation from a new ``mujoco.Renderer`` (its own GL
    context and MjrContext), the reference for the shared contexts."""
    width, height = render.wrist_resolution(scene.model)
    with mujoco.Renderer(scene.model, height, width) as r:
        r.update_scene(scene.data, camera=scene.ids.wrist_cam)
        rgb = r.render()
        r.enable_depth_rendering()
        depth = r.render()
        r.enable_segmentation_rendering()
        seg = r.render()
    return rgb, depth, seg


@pytest.mark.slow  # 12 renders through evicted and remade contexts (about 8 s)
def test_shared_contexts_render_what_a_fresh_renderer_does(monkeypatch):
    """Three scenes with different assets rendered in turn, twice, through the process's one
    GL context with room for two MjrContexts (so contexts are evicted and remade): every
    image equals a fresh mujoco.Renderer's pixel for pixel (the shared contexts have no
    shadow map: no light casts a shadow); a scene of the same object
    with another pose seed reuses its context (the same key, no new MjrContext)."""
    monkeypatch.setattr(render, "_CONTEXTS", render._Contexts())
    monkeypatch.setattr(render, "CACHED_CONTEXTS", 2)
    scenes = []
    for name in ("box", "smile", "apple"):
        scene = build_scene([load_object(name)], mu=0.5, seed=0)
        _pose_arm(scene, np.array([0.0, 1.2, 0.0, 0.0]))
        scenes.append(scene)
    keys = [render.render_assets_key(s.model) for s in scenes]
    assert len(set(keys)) == 3
    for scene in scenes + scenes:
        renderer = render.SceneRenderer(scene)
        rgb, depth, seg = _fresh_images(scene)
        assert rgb.std() > 5  # a picture, not a blank buffer
        np.testing.assert_array_equal(renderer.wrist_rgb(), rgb)
        np.testing.assert_array_equal(renderer.wrist_depth(), depth)
        np.testing.assert_array_equal(
            renderer._render(scene.ids.wrist_cam, rgb.shape[1::-1], "segmentation"), seg
        )
        renderer.close()
        assert len(render._CONTEXTS.mjr) <= render.CACHED_CONTEXTS
    cached = dict(render._CONTEXTS.mjr)
    assert [c.shadowSize for c in cached.values()] == [0, 0]  # no light casts a shadow
    again = build_scene([load_object("apple")], mu=0.5, seed=4)
    assert render.render_assets_key(again.model) == keys[2]
    render.SceneRenderer(again).wrist_rgb()
    own = bytes([int(again.model.vis.quality.offsamples)])  # the contexts' keys: + samples
    assert render._CONTEXTS.mjr == cached
    assert render._CONTEXTS.mjr[keys[2] + own] is cached[keys[2] + own]


def test_the_planners_images_are_rendered_without_msaa_and_films_with_it():
    """A renderer at 0 samples draws what a fresh mujoco.Renderer draws on the model set to
    0 samples, pixel for pixel; at 4 samples only pixels within a pixel of a geom's edge
    (the segmentation's boundaries) change by more than a grey level's rounding; the model
    keeps its own setting."""
    scene = _object_in_view("box")
    own = int(scene.model.vis.quality.offsamples)
    assert (render.PLANNER_SAMPLES, render.VIDEO_SAMPLES) == (0, 4) and own == 4
    plain = render.SceneRenderer(scene, samples=render.PLANNER_SAMPLES)
    smooth = render.SceneRenderer(scene, samples=render.VIDEO_SAMPLES)
    rgb0, rgb4 = plain.wrist_rgb(), smooth.wrist_rgb()
    geoms = plain._render(scene.ids.wrist_cam, rgb0.shape[1::-1], "segmentation")[:, :, 0]
    plain.close(), smooth.close()
    assert scene.model.vis.quality.offsamples == own
    scene.model.vis.quality.offsamples = 0
    fresh, _, _ = _fresh_images(scene)
    scene.model.vis.quality.offsamples = own
    np.testing.assert_array_equal(rgb0, fresh)
    changed = np.abs(rgb0.astype(int) - rgb4).max(axis=2) > 1
    step = (np.diff(geoms, axis=0, prepend=geoms[:1]) != 0) | (
        np.diff(geoms, axis=1, prepend=geoms[:, :1]) != 0
    )
    edges = cv2.dilate(step.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    assert changed.sum() > 100 and not np.any(changed & ~edges)


@pytest.mark.slow  # a compile and a fresh renderer (about 5 s at load 7); the fast
# suite's test_the_planners_images_... compares a wrist image with a fresh renderer's too
def test_the_wrist_camera_skips_only_what_it_cannot_see():
    """Under a random look (two shadow-casting lights), from the raised quill over a
    survey point, the wrist image drawn without the floor's reflection and the sky
    (`render.WRIST_UNSEEN`) equals a fresh mujoco.Renderer's with them, pixel for pixel
    (its context keeps the look's shadow map);
    the scene camera, which sees the floor, still draws its reflection. The floor is
    alone in `render.FLOOR_GROUP`, not drawn for the wrist camera."""
    from symgrasp.controllers.scara import ScaraKinematics
    from symgrasp.controllers.wrist import Wrist
    from symgrasp.sim.visual import random_visual
    from symgrasp.tasks.setup import SURVEY_XY

    scene = build_scene([load_object("box")], mu=0.5, seed=3, visual=random_visual(3))
    m = scene.model
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(m.ngeom)]
    assert [n for n, g in zip(names, m.geom_group, strict=True) if g == render.FLOOR_GROUP] == [
        "floor"
    ]
    kin = ScaraKinematics.from_model(scene.model)
    _pose_arm(
        scene,
        kin.inverse(
            Wrist.from_model(scene.model).camera_over(kin, SURVEY_XY[1], 0.0), 0.0, np.zeros(4)
        ),
    )
    renderer = render.SceneRenderer(scene, samples=render.PLANNER_SAMPLES)
    scene.model.vis.quality.offsamples = render.PLANNER_SAMPLES
    fresh, _, _ = _fresh_images(scene)
    np.testing.assert_array_equal(renderer.wrist_rgb(), fresh)
    context = renderer._renderers[fresh.shape[1::-1]]._mjr_context
    assert context.shadowSize == scene.model.vis.quality.shadowsize > 0
    with mujoco.Renderer(scene.model, 240, 320) as r:
        r.update_scene(scene.data, camera=scene.ids.scene_cam)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        unreflected = r.render()
    assert np.abs(renderer.scene_rgb((320, 240)).astype(int) - unreflected).max() > 3
    renderer.close()
