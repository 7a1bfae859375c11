"""Visual randomisation: the drawn look, its constraints, the MJCF it writes, the wrist
sensor's noise and blur, and the silhouette under random looks."""

import dataclasses

import cv2
import mujoco
import numpy as np
import pytest
from matplotlib.path import Path

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.silhouette import SilhouetteConfig, find_silhouettes
from symgrasp.sim import render, visual
from symgrasp.sim.compose import build_scene
from symgrasp.sim.objects import load_object
from symgrasp.sim.workspace import TABLE_HEIGHT

ARM_Q = np.array([-0.4, 1.1, 0.0, 0.5])  # quill raised: the inspection height


def test_the_draw_is_deterministic_and_every_seed_differs():
    assert visual.random_visual(5) == visual.random_visual(5)
    specs = [visual.random_visual(seed) for seed in range(50)]
    assert len({s.object_rgb for s in specs}) == 50
    assert len({s.key.direction for s in specs}) == 50
    assert {s.texture for s in specs} == set(visual.TEXTURES)


def test_every_draw_keeps_its_constraints():
    low, high = SilhouetteConfig().shadow_ratio
    for seed in range(300):
        s = visual.random_visual(seed)
        for light in (s.key, s.fill):
            d = np.asarray(light.direction)
            assert np.linalg.norm(d) == pytest.approx(1.0, abs=1e-5)
            assert np.arccos(-d[2]) <= visual.MAX_TILT + 1e-5
            np.testing.assert_allclose(
                light.position + visual.LIGHT_DISTANCE * d, visual.LIGHT_TARGET, atol=1e-9
            )
        total = s.ambient + s.headlight + s.key.diffuse + s.fill.diffuse
        assert visual.EXPOSURE[0] - 1e-3 <= total <= visual.EXPOSURE[1] + 1e-3
        # the deepest shadow stays inside what the silhouette counts as table, with margin
        assert low + 0.1 <= s.shadow_ratio <= 0.8 + 1e-3
        for table in (s.table_rgb1, s.table_rgb2):
            assert visual.contrast(s.object_rgb, table) >= visual.MIN_CONTRAST
        # the table's second colour is the first one shaded, within the hue jitter
        rgb1, rgb2 = np.asarray(s.table_rgb1), np.asarray(s.table_rgb2)
        assert visual.contrast(rgb2, rgb1) <= np.sqrt(3) * visual.TABLE_HUE_JITTER + 1e-3
        assert high > (rgb2 @ rgb1) / (rgb1 @ rgb1) > low


def test_contrast_is_the_silhouettes_shadow_tolerant_distance():
    t = np.array([0.4, 0.5, 0.6])
    assert visual.contrast(0.7 * t, t) == pytest.approx(0.0, abs=1e-12)  # a shadow
    assert visual.contrast(0.2 * t, t) == pytest.approx(0.25 * np.linalg.norm(t))  # k = 0.45
    c = np.array([0.6, 0.5, 0.4])
    k = c @ t / (t @ t)
    assert visual.contrast(c, t) == pytest.approx(np.linalg.norm(c - k * t))


def test_the_spec_reaches_the_compiled_model_and_leaves_the_catalogue_alone():
    spec = visual.random_visual(3)
    obj = load_object("egg")
    before = [g.rgba.copy() for g in obj.mjcf_model.find_all("geom")]
    scene = build_scene([obj], mu=0.5, seed=0, visual=spec)
    m = scene.model
    for name, light in (("key", spec.key), ("fill", spec.fill)):
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_LIGHT, name)
        np.testing.assert_allclose(m.light_dir[i], light.direction, atol=1e-6)
        np.testing.assert_allclose(m.light_pos[i], light.position, atol=1e-6)
        np.testing.assert_allclose(m.light_diffuse[i], [light.diffuse] * 3, atol=1e-6)
        assert m.light_castshadow[i]
    np.testing.assert_allclose(m.vis.headlight.ambient, [spec.ambient] * 3, atol=1e-6)
    for g in scene.ids.object_geoms[0]:
        np.testing.assert_allclose(m.geom_rgba[g], [*spec.object_rgb, 1.0], atol=1e-6)
    mat = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_MATERIAL, "tabletop")
    assert m.mat_texid[mat].max() >= 0 and m.mat_specular[mat] == 0.0
    for g, rgba in zip(obj.mjcf_model.find_all("geom"), before, strict=True):
        np.testing.assert_array_equal(g.rgba, rgba)
    # no spec: scene.xml's look (its lights cast no shadows)
    plain = build_scene([load_object("egg")], mu=0.5, seed=0).model
    key = mujoco.mj_name2id(plain, mujoco.mjtObj.mjOBJ_LIGHT, "key")
    assert not plain.light_castshadow[key]


def test_a_seed_always_gives_the_same_look_and_image():
    """The same spec on the same pose renders the same image and the same noise; another
    seed renders another."""
    a, a_again, b = (
        _wrist_rgb(_scene_in_view("egg", spec), spec)
        for spec in (visual.random_visual(4), visual.random_visual(4), visual.random_visual(9))
    )
    np.testing.assert_array_equal(a, a_again)
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 20


def test_sensor_noise_is_gaussian_with_its_sigma_on_a_flat_table_region():
    """Where the rendered image is flat (the same colour over 7 x 7 pixels, so the blur
    leaves it alone) and unclipped, the sensor adds round(N(0, 3^2)): std
    sqrt(9 + 1/12) = 3.014, mean 0. With ~10^5 samples the std of the std is ~0.01."""
    spec = dataclasses.replace(visual.random_visual(2), texture="flat")
    scene = _scene_in_view("box", spec)
    clean = _wrist_rgb(scene, None)
    noisy, noisy2 = _wrist_rgb(scene, spec, images=2)
    flat = np.ones(clean.shape[:2], bool)
    for c in range(3):
        channel = clean[:, :, c]
        flat &= cv2.dilate(channel, np.ones((7, 7))) == cv2.erode(channel, np.ones((7, 7)))
        flat &= (channel > 15) & (channel < 240)
    assert flat.sum() > 50_000
    diff = noisy[flat].astype(float) - clean[flat].astype(float)
    assert diff.std() == pytest.approx(np.sqrt(9 + 1 / 12), abs=0.05)
    assert abs(diff.mean()) < 0.05
    # the next image of the same renderer draws new noise
    diff2 = noisy2[flat].astype(float) - clean[flat].astype(float)
    assert np.corrcoef(diff.ravel(), diff2.ravel())[0, 1] < 0.02
    assert diff2.std() == pytest.approx(diff.std(), abs=0.05)


def test_defocus_blur_is_a_gaussian_of_its_sigma():
    """An impulse comes out as the blur kernel: unit sum, variance sigma^2 per axis."""
    image = np.zeros((31, 31, 3), np.uint8)
    image[15, 15] = 255
    out = render.sensor_image(image, render.Sensor(0.0, 0.7), np.random.default_rng(0))
    k = out[:, :, 0].astype(float)
    assert k.sum() == pytest.approx(255, rel=0.02)  # rounding of ~25 nonzero pixels
    x = np.arange(31) - 15
    var_x = (k.sum(axis=0) * x**2).sum() / k.sum()
    var_y = (k.sum(axis=1) * x**2).sum() / k.sum()
    assert var_x == pytest.approx(0.49, rel=0.05) and var_y == pytest.approx(0.49, rel=0.05)
    with pytest.raises(Exception, match="blur"):
        render.Sensor(3.0, -1.0)


def test_the_contrast_constraint_keeps_the_object_visible(monkeypatch):
    """Seed 22's first colour draw is within 0.04 of the table under the silhouette's
    measure: unconstrained, the egg vanishes; the constraint redraws it and it is seen."""
    monkeypatch.setattr(visual, "MIN_CONTRAST", 0.0)
    loose = visual.random_visual(22)
    assert visual.contrast(loose.object_rgb, loose.table_rgb1) < 0.05
    with pytest.raises(PlannerError, match="no object"):
        find_silhouettes(_wrist_rgb(_scene_in_view("egg", loose), loose))
    monkeypatch.undo()
    kept = visual.random_visual(22)
    assert kept.object_rgb != loose.object_rgb
    assert _largest_iou("egg", kept) >= 0.98


@pytest.mark.slow
@pytest.mark.parametrize("name", ["egg", "box", "star", "u_shape", "banana", "novel:1000"])
def test_silhouette_survives_30_random_looks(name):
    """Measured on 10 objects x 30 seeds (README, "Benchmark suites"): the object is
    always found and is always the largest silhouette; IoU against the segmentation has a
    median of 0.985 to 0.999 per object; 4 views of 300 are under 0.96, all concave
    objects with their own shadow in a concavity (u_shape seeds 6 and 14: 0.927, 0.950;
    banana seeds 12 and 14: 0.955, 0.958); seeds 18, 21 and 27 (and 24 on the U) add small
    spurious regions at the arm's strong shadow edges."""
    ious, extra = [], 0
    for seed in range(30):
        iou, count = _largest_iou(name, visual.random_visual(seed), count=True)
        ious.append(iou)
        extra += count > 1
    assert min(ious) >= 0.92 and np.mean(np.array(ious) >= 0.96) >= 0.9
    assert extra <= 5


@pytest.mark.slow
def test_a_speck_lost_in_the_shadow_leaves_the_u_whole():
    """Seed 24 on the U: a speck of the checker table in the arm's shadow, which the
    half-resolution opening removes, sends the silhouette to full resolution; redone
    there, the U was cut in two where the shadow's edge crosses its bar (IoU 0.503). The
    full resolution now redoes only the speck: the U stays as found (0.995 measured)."""
    iou, count = _largest_iou("u_shape", visual.random_visual(24), count=True)
    assert iou >= 0.98 and count == 2  # the U, and the speck at the image border


# ---------------------------------------------------------------------------- helpers


def _pose_arm(scene, q):
    scene.data.qpos[scene.ids.arm_qpos] = q
    scene.data.ctrl[scene.ids.arm_actuators] = q
    mujoco.mj_forward(scene.model, scene.data)


def _scene_in_view(name, spec):
    """Object `name` resting on the table near the wrist image centre, under `spec`."""
    obj = load_object(name)
    scene = build_scene([obj], mu=0.5, seed=0, visual=spec)
    _pose_arm(scene, ARM_Q)
    cam = scene.ids.wrist_cam
    R = scene.data.cam_xmat[cam].reshape(3, 3)
    ray = R @ np.array([0.05, -0.05, -1.0])
    p = scene.data.cam_xpos[cam] + (TABLE_HEIGHT - scene.data.cam_xpos[cam][2]) / ray[2] * ray
    quat = obj.rest_quats[0]
    Rq = np.zeros(9)
    mujoco.mju_quat2Mat(Rq, quat)
    lowest = np.min(obj.vertices @ Rq.reshape(3, 3)[2])
    scene.place(0, np.array([p[0], p[1], TABLE_HEIGHT - lowest]), quat)
    _pose_arm(scene, ARM_Q)
    return scene


def _wrist_rgb(scene, spec, images=1, segmentation=False):
    """The wrist image(s) of a new renderer, through the sensor of `spec` (None: the
    rendered image), one or a list of ``images``, and the object's mask if asked."""
    sensor = None if spec is None else render.Sensor(spec.noise_sigma, spec.blur_sigma, spec.seed)
    renderer = render.SceneRenderer(scene, sensor)
    rgb = [renderer.wrist_rgb() for _ in range(images)]
    seg = renderer.wrist_segmentation() == 0 if segmentation else None
    renderer.close()
    rgb = rgb[0] if images == 1 else rgb
    return (rgb, seg) if segmentation else rgb


def _largest_iou(name, spec, count=False):
    """IoU of the largest silhouette with the filled segmentation (and how many there are)."""
    rgb, seg = _wrist_rgb(_scene_in_view(name, spec), spec, segmentation=True)
    chains, _ = cv2.findContours(seg.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    truth = np.zeros(seg.shape, np.uint8)
    cv2.drawContours(truth, chains, -1, 1, thickness=-1)
    truth = truth.astype(bool)
    silhouettes = find_silhouettes(rgb)
    v, u = np.mgrid[0 : seg.shape[0], 0 : seg.shape[1]]
    inside = Path(silhouettes[0].boundary).contains_points(np.c_[u.ravel(), v.ravel()])
    mask = inside.reshape(seg.shape)
    iou = (mask & truth).sum() / (mask | truth).sum()
    return (iou, len(silhouettes)) if count else iou
