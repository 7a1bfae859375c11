"""Benchmark section `segmentation`: touching objects separated in rendered clutter.

Scenes: from seed s, 2 to 8 objects (built-in extrusions and primitives, and novel objects
of the report range 1000-1999), each 4 to 5.5 cm across and of its own random colour (each
channel uniform, redrawn until its contrast with the table is at least
`symgrasp.sim.visual.MIN_CONTRAST`), laid out by `symgrasp.sim.layout.layout_scene` (each object
after the
first touching an earlier one with probability 0.6) in `VIEW_REGION`, settled, and seen
by the wrist camera straight down from above the workspace centre (quill raised, 0.30 m
above the table: its view covers x 0.401 .. 0.619 m, y -0.145 .. 0.145 m of the table,
the whole of `VIEW_REGION` with a margin for the objects' tops).

Scored against the renderer's segmentation (`SceneRenderer.wrist_segmentation`), per
object in view (not cut by the image border):
    recovered  some silhouette of `find_silhouettes(rgb)` (its pixels: the mask minus its
               holes) has IoU >= 0.9 with it;
    split      two or more silhouettes each hold >= 20 % of its pixels;
and per pair touching after settling (`symgrasp.sim.layout.touching_pairs`, geom distance < 1 mm):
    merged     one silhouette holds most of both objects' pixels.
Each rate with its 95 % Wilson interval; the same images also with the depth image given
(`find_silhouettes(rgb, depth=depth)`). Then every built-in object and novel objects
1000-1019 alone in the centre of the view in their default colour: how many come back as
more than one silhouette (over-splitting).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import mujoco
import numpy as np

import symgrasp.sim  # noqa: F401  (sets MUJOCO_GL before mujoco loads)
from symgrasp.controllers.looking import VISION_YAW
from symgrasp.controllers.scara import ScaraKinematics
from symgrasp.controllers.wrist import Wrist
from symgrasp.planner.silhouette import Silhouette, find_silhouettes
from symgrasp.reporting.statistics import wilson_interval
from symgrasp.sim.layout import layout_scene, touching_pairs
from symgrasp.sim.objects import list_objects, load_object
from symgrasp.sim.render import SceneRenderer
from symgrasp.sim.scene import Scene
from symgrasp.sim.visual import MIN_CONTRAST, contrast
from symgrasp.sim.workspace import Workspace

VIEW_CENTRE = np.array([0.51, 0.0])  # the workspace centre, under the camera [m]
VIEW_REGION = Workspace(x_min=0.425, x_max=0.595, y_min=-0.12, y_max=0.12)
TABLE_RGB = (0.45, 0.5, 0.6)  # the tabletop material of assets/adept1/scene.xml
SHAPES = [
    "ellipse",
    "circle",
    "egg",
    "smile",
    "gaussian_bell",
    "kidney",
    "heart",
    "crescent",
    "star",
    "gear",
    "ring",
    "l_shape",
    "t_shape",
    "cross",
    "u_shape",
    "sphere",
    "capsule",
    "box",
    "cylinder_standing",
    "cylinder_lying",
    "ellipsoid",
]
NOVEL_SHARE = 0.3  # probability that an object is a novel one
SIZE_RANGE = (0.04, 0.055)  # largest extent of an object [m]
TOUCHING = 0.6
RECOVERED_IOU = 0.9
SPLIT_SHARE = 0.2
MIN_PIXELS = 200  # objects seen over fewer pixels are not scored


def look_down(scene: Scene, centre: np.ndarray = VIEW_CENTRE) -> None:
    """Put the wrist camera straight above ``centre`` (quill raised, tcp yaw VISION_YAW)."""
    m = scene.model
    kinematics = ScaraKinematics.from_model(m)
    p_tcp = Wrist.from_model(m).camera_over(kinematics, centre, VISION_YAW)
    q = kinematics.inverse(p_tcp, VISION_YAW, scene.data.qpos[scene.ids.arm_qpos])
    scene.data.qpos[scene.ids.arm_qpos] = q
    scene.data.ctrl[scene.ids.arm_actuators] = q
    mujoco.mj_forward(m, scene.data)


def random_colour(rng: np.random.Generator) -> tuple[float, float, float, float]:
    """A random object colour with at least `MIN_CONTRAST` to the table (RGBA)."""
    while True:
        rgb = rng.uniform(0.0, 1.0, 3)
        if contrast(rgb, np.array(TABLE_RGB)) >= MIN_CONTRAST:
            return (*(float(c) for c in rgb), 1.0)


def clutter_objects(seed: int) -> list:
    """The objects of bench scene ``seed`` (2 to 8, random shapes, sizes and colours)."""
    rng = np.random.default_rng([seed, 41])
    objects = []
    for _ in range(int(rng.integers(2, 9))):
        if rng.uniform() < NOVEL_SHARE:
            name = f"novel:{int(rng.integers(1000, 2000))}"
        else:
            name = SHAPES[int(rng.integers(len(SHAPES)))]
        size = float(rng.uniform(*SIZE_RANGE))
        objects.append(load_object(name, size=size, rgba=random_colour(rng)))
    return objects


@dataclass(frozen=True)
class SceneScore:
    """Counts of one scene: objects scored, recovered, split; touching pairs, merged."""

    objects: int
    recovered: int
    split: int
    pairs: int
    merged: int


def score(silhouettes: list[Silhouette], truth: np.ndarray, pairs) -> SceneScore:
    """Score silhouettes against a segmentation (object index per pixel, -1 elsewhere)."""
    height, width = truth.shape
    masks = [s.material_mask for s in silhouettes]
    owner = {}  # object -> silhouette holding most of it
    objects = recovered = split = 0
    for k in np.unique(truth[truth >= 0]):
        obj = truth == k
        rows, cols = np.nonzero(obj)
        cut = rows.min() == 0 or cols.min() == 0 or rows.max() == height - 1
        if obj.sum() < MIN_PIXELS or cut or cols.max() == width - 1:
            continue
        objects += 1
        overlap = np.array([(m & obj).sum() for m in masks])
        union = np.array([(m | obj).sum() for m in masks])
        if len(masks) and (overlap / union).max() >= RECOVERED_IOU:
            recovered += 1
        if (overlap >= SPLIT_SHARE * obj.sum()).sum() >= 2:
            split += 1
        if len(masks) and overlap.max() > 0.5 * obj.sum():
            owner[int(k)] = int(overlap.argmax())
    merged = sum(1 for j, k in pairs if j in owner and owner.get(k) == owner[j])
    scored = [(j, k) for j, k in pairs if j in owner or k in owner]
    return SceneScore(objects, recovered, split, len(scored), merged)


def clutter_scene(seed: int):
    """(rgb, depth, segmentation, touching pairs after settling) of bench scene ``seed``."""
    layout = layout_scene(clutter_objects(seed), seed, touching=TOUCHING, region=VIEW_REGION)
    scene = layout.scene
    scene.settle()
    look_down(scene)
    renderer = SceneRenderer(scene)
    try:
        images = renderer.wrist_rgb(), renderer.wrist_depth(), renderer.wrist_segmentation()
    finally:
        renderer.close()
    return (*images, touching_pairs(scene))


def _line(label: str, count: int, n: int) -> str:
    low, high = wilson_interval(count, n)
    share = 100 * count / max(n, 1)
    return (
        f"  {label:34s} {count:4d} / {n:4d} = {share:5.1f} %  [{100 * low:.1f}, {100 * high:.1f}]"
    )


def _clutter(n_scenes: int) -> None:
    totals = {"rgb": np.zeros(5, int), "rgb + depth": np.zeros(5, int)}
    t0 = time.perf_counter()
    for seed in range(n_scenes):
        rgb, depth, truth, pairs = clutter_scene(seed)
        for name, depth_given in (("rgb", None), ("rgb + depth", depth)):
            try:
                silhouettes = find_silhouettes(rgb, depth=depth_given)
            except Exception:  # no object found: every object lost
                silhouettes = []
            totals[name] += np.array(list(vars(score(silhouettes, truth, pairs)).values()))
    wall = time.perf_counter() - t0
    print(f"{n_scenes} rendered scenes of 2 to 8 objects ({wall:.0f} s), 95 % Wilson intervals")
    for name, (objects, recovered, split, pairs, merged) in totals.items():
        print(f" {name}:")
        print(_line(f"objects recovered (IoU >= {RECOVERED_IOU})", recovered, objects))
        print(_line("touching pairs merged", merged, pairs))
        print(_line("objects split", split, objects))


def _alone(novel: int) -> None:
    names = [*list_objects(), *(f"novel:{k}" for k in range(1000, 1000 + novel))]
    over = []
    for k, name in enumerate(names):
        layout = layout_scene([load_object(name, size=0.05)], seed=k, region=VIEW_REGION)
        scene = layout.scene
        scene.place(
            0, np.array([*VIEW_CENTRE, scene.initial_poses[0, 2]]), scene.initial_poses[0, 3:]
        )
        scene.settle()
        look_down(scene)
        renderer = SceneRenderer(scene)
        try:
            rgb = renderer.wrist_rgb()
        finally:
            renderer.close()
        found = [s for s in find_silhouettes(rgb) if s.area > MIN_PIXELS]
        if len(found) > 1:
            over.append(f"{name} ({len(found)})")
    print(f"single objects alone (built-ins, novel 1000-{999 + novel}), default colours:")
    print(_line("split into more than one", len(over), len(names)))
    if over:
        print("    " + ", ".join(over))


def run(quick: bool) -> None:
    _clutter(20 if quick else 200)
    _alone(5 if quick else 20)
