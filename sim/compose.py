"""The simulated world: the ADEPT-1 scene plus objects, composed with dm_control.mjcf.

`build_scene` parses ``assets/adept1/scene.xml`` (robot, table, floor, lights, scene
camera), attaches every object's MJCF model with a free joint, sets the pad friction to the
episode's mu and compiles. The pads have ``priority="1"`` and the objects the default 0,
so MuJoCo takes every pad-object contact's friction from the pad alone: the sliding
friction between pad and object is exactly mu. The result is a `Scene` holding the raw
``mujoco.MjModel`` / ``mujoco.MjData`` (what mink and the renderers use) and the ids of
everything the rest of the product looks up, resolved once.

The objects are placed in the `WORKSPACE` rectangle (`symgrasp.sim.workspace`).
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from dm_control import mjcf

from symgrasp.sim import robot
from symgrasp.sim.drop_bin import DropBin
from symgrasp.sim.errors import SimError
from symgrasp.sim.names import name_to_id
from symgrasp.sim.objects import SimObject
from symgrasp.sim.poses import sample_pose
from symgrasp.sim.scene import Scene
from symgrasp.sim.scene_ids import SceneIds
from symgrasp.sim.visual import VisualSpec
from symgrasp.sim.workspace import TABLE_HEIGHT, WORKSPACE

# Torsional friction of the pads per unit mu [m]: a contact patch radius of about 5 mm, so
# that with mu = 0 the pads hold nothing at all.
PAD_TORSION_PER_MU = 0.005
PAD_ROLLING = 1e-4
# MuJoCo arena (constraints and contacts) of a scene: a base plus so much per object [MB].
ARENA_MB_BASE = 16
ARENA_MB_PER_OBJECT = 8
# Attempts at drawing non-overlapping poses for several objects before giving up.
PLACEMENT_ATTEMPTS = 200


def _horizontal_radius(model: mujoco.MjModel, body: int, geoms: np.ndarray) -> float:
    """Radius [m] of a vertical cylinder about `body`'s origin holding all its geoms."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    offsets = data.geom_xpos[geoms] - data.xpos[body]
    return float(np.max(np.linalg.norm(offsets[:, :2], axis=1) + model.geom_rbound[geoms]))


def _unique_names(objects: Sequence[SimObject]) -> tuple[str, ...]:
    names, seen = [], {}
    for obj in objects:
        count = seen.get(obj.name, 0)
        seen[obj.name] = count + 1
        names.append(obj.name if count == 0 else f"{obj.name}_{count}")
    return tuple(names)


@dataclass(frozen=True)
class CompiledScene:
    """A composed and compiled scene before the per-episode settings: what
    `compile_scene` makes once and `scene_on` copies and configures for every episode.

    Attributes:
        model: the compiled model, never written to (`scene_on` works on a copy).
        names: the objects' names in scene order (their MuJoCo name prefixes).
        ids: ids resolved once after compiling.
        radii: each object's bounding-cylinder radius about its body origin [m], shape (K,).
        torsion: the jaws' torsional friction per unit mu [m].
        drop_bin: the bin beside the workspace, or None.
    """

    model: mujoco.MjModel
    names: tuple[str, ...]
    ids: SceneIds
    radii: tuple[float, ...]
    torsion: float
    drop_bin: DropBin | None


_PARSED: list[mjcf.RootElement] = []  # this process's scene.xml, parsed once


def _parsed_scene() -> mjcf.RootElement:
    """``assets/adept1/scene.xml`` as parsed, for the scenes that change nothing of it but
    the objects attached for one compile (and detached after) and the arena size, which
    every compile sets: parsing it took 45 of a compile's 70 ms before the MuJoCo compiler
    (load 4; docs/RESULTS.md, "Episode speed", session 5), and the MJCF it then writes is
    a fresh parse's, character for character (tests/test_scene_cache.py)."""
    if not _PARSED:
        _PARSED.append(mjcf.from_path(str(robot.SCENE_PATH)))
    return _PARSED[0]


def compile_scene(
    objects: Sequence[SimObject],
    visual: VisualSpec | None = None,
    drop_bin: DropBin | None = None,
    gripper: str = "jaws",
    finger_radius: float = robot.FINGER_RADIUS,
) -> CompiledScene:
    """Compose the ADEPT-1 scene with `objects` (each with a free joint) and compile it.

    Everything here is geometry or looks, so it needs the MJCF compiler: the objects'
    meshes, sizes and densities (the compiler integrates mass and inertia over the
    geoms), the gripper's pads or fingers, the bin, the lights, textures and colours
    (`VisualSpec.apply`: textures are assets). What does not (mu, the grip force, a
    mass scale, the poses) `scene_on` sets on the compiled model.

    Raises:
        SimError: an unknown gripper, or the model does not compile.
    """
    if gripper not in robot.GRIPPERS:
        raise SimError(f"gripper must be one of {', '.join(robot.GRIPPERS)}, got {gripper!r}")
    plain = visual is None and drop_bin is None and gripper == "jaws"
    root = _parsed_scene() if plain else mjcf.from_path(str(robot.SCENE_PATH))
    torsion = PAD_TORSION_PER_MU
    if gripper == "fingers":
        torsion = robot.fit_fingers(root, finger_radius)
    names = _unique_names(objects)
    children = []
    try:
        for obj, name in zip(objects, names, strict=True):
            child = copy.copy(obj.mjcf_model)
            child.model = name
            root.attach(child).add("freejoint")
            children.append(child)
        if visual is not None:
            visual.apply(root, children)
        if drop_bin is not None:
            drop_bin.add_to(root, TABLE_HEIGHT)
        # Several decomposed meshes resting against each other make thousands of contact
        # constraints: MuJoCo's default arena overflowed at six objects (mjWARN_CNSTRFULL).
        root.size.memory = f"{ARENA_MB_PER_OBJECT * max(1, len(objects)) + ARENA_MB_BASE}M"
        xml, assets = root.to_xml_string(), root.get_assets()
    finally:
        if plain:  # the parsed scene as it was, for the next compile
            for child in children:
                child.detach()
    try:
        model = mujoco.MjModel.from_xml_string(xml, assets)
    except ValueError as err:
        raise SimError(f"the scene does not compile: {err}") from None
    bodies = [name_to_id(model, "body", f"{name}/") for name in names]
    ids = SceneIds.resolve(model, bodies)
    radii = [_horizontal_radius(model, b, g) for b, g in zip(bodies, ids.object_geoms, strict=True)]
    return CompiledScene(model, names, ids, tuple(radii), torsion, drop_bin)


def scene_on(
    compiled: CompiledScene,
    objects: Sequence[SimObject],
    mu: float,
    seed: int,
    grip_force: float | None = None,
    mass_scale: float = 1.0,
) -> Scene:
    """A fresh `Scene` on a copy of a compiled model, set for one episode.

    The copy (about 1.5 ms; parsing and compiling take 0.2 s) is the compiled model
    itself, so nothing an earlier episode wrote into its own copy (a belt's surface
    velocity, `symgrasp.sim.motion`) reaches this one, and an episode gives the record a
    freshly compiled model gives (tests/test_scene_cache.py). Written into the copy: the
    pads' friction ``[mu, mu * torsion, PAD_ROLLING]``, the gripper's force range scaled
    to `grip_force`, the objects' masses and inertias times `mass_scale` (uniform density:
    both scale alike) with ``mj_setConst`` redoing what the compiler derives from them
    (subtree masses, the inverse weights the constraint solver scales its regularisation
    with, ``actuator_acc0``); the poses are drawn from `seed`.

    Raises:
        SimError: mu negative or not finite, grip_force or mass_scale not positive, or
            the objects cannot be placed without overlapping.
    """
    if grip_force is not None and not (np.isfinite(grip_force) and grip_force > 0):
        raise SimError(f"grip force must be a positive force [N], got {grip_force}")
    if not np.isfinite(mu) or mu < 0:
        raise SimError(f"friction coefficient mu must be finite and >= 0, got {mu}")
    if not (np.isfinite(mass_scale) and mass_scale > 0):
        raise SimError(f"mass scale must be positive, got {mass_scale}")
    model, ids = copy.copy(compiled.model), compiled.ids
    for pad in robot.JAW_CONTACT_GEOMS:
        geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, pad)
        if geom >= 0:
            model.geom_friction[geom] = [mu, mu * compiled.torsion, PAD_ROLLING]
    if grip_force is not None:
        act = ids.gripper_actuator
        model.actuator_forcerange[act] *= grip_force / robot.grip_force_limit(model)
    objects_bodies = np.isin(model.body_rootid, ids.object_bodies)
    model.body_mass[objects_bodies] *= mass_scale
    model.body_inertia[objects_bodies] *= mass_scale
    mujoco.mj_setConst(model, mujoco.MjData(model))
    poses = _place(objects, compiled.radii, np.random.default_rng(seed))
    scene = Scene(model, ids, compiled.names, float(mu), seed, poses)
    scene.drop_bin = compiled.drop_bin
    return scene


def build_scene(
    objects: Sequence[SimObject],
    mu: float,
    seed: int,
    grip_force: float | None = None,
    visual: VisualSpec | None = None,
    drop_bin: DropBin | None = None,
    gripper: str = "jaws",
    finger_radius: float = robot.FINGER_RADIUS,
) -> Scene:
    """Compose the ADEPT-1 scene with `objects` and compile it (`compile_scene`, then
    `scene_on`; `symgrasp.sim.scene_cache` keeps compiled scenes for the next episode).

    Each object gets a free joint and a rest pose in `WORKSPACE` drawn by
    `symgrasp.sim.poses.sample_pose` from one generator seeded with `seed`; several objects are
    redrawn until their bounding cylinders do not overlap. The pads' sliding friction is
    mu (torsional friction mu * PAD_TORSION_PER_MU); the objects keep their own friction,
    which decides their contact with the table.

    Args:
        objects: the objects to place (may be empty).
        mu: pad-object friction coefficient, >= 0.
        seed: seed of the pose draws.
        grip_force: squeeze force limit of each pad [N] (`robot.grip_force_limit`), or
            None for the model's own (30 N).
        visual: lights, table and object colours written into the MJCF before compiling
            (`symgrasp.sim.visual`), or None for the look of scene.xml.
        drop_bin: a bin beside the workspace (`symgrasp.sim.drop_bin`, clearing a table), or None.
        gripper: ``"jaws"`` (the model's flat pads) or ``"fingers"`` (thin cylinders of
            ``finger_radius`` [m] in their place, `robot.fit_fingers`, torsional friction
            mu x `robot.FINGER_TORSION_OF_RADIUS` x r).

    Returns:
        The compiled scene, reset (robot at home, objects at their drawn poses) but not
        settled: call `Scene.settle` before anything looks at it.

    Raises:
        SimError: mu is negative or not finite, the model does not compile, or the
            objects cannot be placed without overlapping, or grip_force is not positive.
    """
    compiled = compile_scene(objects, visual, drop_bin, gripper, finger_radius)
    return scene_on(compiled, objects, mu, seed, grip_force)


def _place(
    objects: Sequence[SimObject], radii: Sequence[float], rng: np.random.Generator
) -> np.ndarray:
    """Draw each object's pose in turn, redrawing one that overlaps an earlier one.

    Returns:
        Free-joint qpos (position, quaternion) of each object, shape (K, 7).
    """
    poses = np.zeros((len(objects), 7))
    for k, obj in enumerate(objects):
        for _ in range(PLACEMENT_ATTEMPTS):
            pos, quat = sample_pose(obj, rng, WORKSPACE)
            clear = all(
                np.linalg.norm(pos[:2] - poses[j, :2]) > radii[j] + radii[k] for j in range(k)
            )
            if clear:
                break
        else:
            raise SimError(
                f"cannot place {obj.name!r} without overlapping the other objects in "
                f"{PLACEMENT_ATTEMPTS} draws: the workspace is too small for {len(objects)}"
            )
        poses[k, :3] = pos
        poses[k, 3:] = np.asarray(quat) / np.linalg.norm(quat)
    return poses
