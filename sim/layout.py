"""Cluttered layouts: N objects on the table, some pairs touching, none interpenetrating.

`layout_scene` builds the scene (`symgrasp.sim.compose.build_scene`, which draws non-overlapping
bounding-cylinder poses) and then places every object again with `Scene.place`, using the
objects' real collision geometry (MuJoCo's `mj_geomDistance` between the convex
collision geoms, so a star's arms or an L's notch are real):

- Object 0 is drawn by `symgrasp.sim.poses.sample_pose` (rest orientation, yaw, position) in the
  region, its whole footprint inside it.
- Each later object is, with probability ``touching``, placed against an earlier one (a
  neighbour chosen uniformly): it keeps its drawn orientation, starts on a random bearing
  well clear of the neighbour and slides towards the neighbour's centre until the geom
  distance between the two is `TOUCH_GAP` (bisection to `TOUCH_TOLERANCE`). Otherwise it
  is dropped at a random position at least `CLEARANCE` from every other object. Either
  way it must lie in the region and keep `CLEARANCE` from the objects it does not touch;
  a draw that fails is redrawn (`ATTEMPTS` per object; a touching draw that keeps failing
  falls back to a free one).

The gap is positive (no contact force at rest: MuJoCo's contacts have zero margin), so the
settled scene keeps the touching pairs touching: `touching_pairs` measures them again.
Every random choice comes from ``default_rng([seed, LAYOUT_STREAM])``: the same seed gives
the same poses.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from symgrasp.sim.compose import build_scene
from symgrasp.sim.drop_bin import DropBin
from symgrasp.sim.errors import SimError
from symgrasp.sim.frames import rotation_matrix
from symgrasp.sim.objects import SimObject
from symgrasp.sim.poses import sample_pose
from symgrasp.sim.scene import Scene
from symgrasp.sim.visual import VisualSpec
from symgrasp.sim.workspace import WORKSPACE, Workspace

LAYOUT_STREAM = 29  # second seed word of the layout draws (independent of build_scene's)
TOUCH_GAP = 0.0005  # geom distance of a touching pair as placed [m]
TOUCH_TOLERANCE = 0.0001  # bisection tolerance on that distance [m]
TOUCH_MEASURED = 0.001  # a pair closer than this counts as touching (`touching_pairs`) [m]
CLEARANCE = 0.006  # smallest distance between objects that do not touch [m]
ATTEMPTS = 300  # draws per object before giving up
SLIDE_STEP = 0.002  # coarse step of the slide towards the neighbour [m]


@dataclass(frozen=True)
class Layout:
    """A laid-out scene.

    Attributes:
        scene: the scene, reset to the laid-out poses (not settled).
        touching: pairs (j, k), j < k, placed touching (geom distance `TOUCH_GAP`).
        region: the rectangle every object's footprint lies in.
    """

    scene: Scene
    touching: tuple[tuple[int, int], ...]
    region: Workspace


class _Geometry:
    """Object poses and distances in a scratch copy of the scene's state."""

    def __init__(self, scene: Scene):
        self.model = scene.model
        self.data = mujoco.MjData(scene.model)
        self.data.qpos[:] = scene.data.qpos
        m = scene.model
        self.geoms = [
            np.array([g for g in gs if m.geom_contype[g] or m.geom_conaffinity[g]], dtype=int)
            for gs in scene.ids.object_geoms
        ]
        self.qpos = scene.ids.object_qpos

    def position(self, k: int) -> np.ndarray:
        adr = self.qpos[k]
        return self.data.qpos[adr : adr + 3].copy()

    def put(self, k: int, pos: np.ndarray, quat: np.ndarray) -> None:
        adr = self.qpos[k]
        self.data.qpos[adr : adr + 7] = [*pos, *quat]
        mujoco.mj_kinematics(self.model, self.data)

    def distance(self, j: int, k: int, distmax: float = 0.05) -> float:
        """Smallest signed distance between the collision geoms of objects j and k [m]
        (capped at ``distmax``; negative when they interpenetrate)."""
        best = distmax
        for a in self.geoms[j]:
            for b in self.geoms[k]:
                best = min(best, mujoco.mj_geomDistance(self.model, self.data, a, b, best, None))
        return best


def _footprint_inside(obj: SimObject, pos: np.ndarray, quat: np.ndarray, region) -> bool:
    xy = (obj.vertices @ rotation_matrix(quat).T)[:, :2] + pos[:2]
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    return bool(
        lo[0] >= region.x_min and hi[0] <= region.x_max and lo[1] >= region.y_min
        and hi[1] <= region.y_max
    )  # fmt: skip


def _clear_of(geo: _Geometry, k: int, others: Sequence[int]) -> bool:
    return all(geo.distance(j, k, CLEARANCE) >= CLEARANCE for j in others)


def _radius(obj: SimObject) -> float:
    return float(np.max(np.linalg.norm(obj.vertices[:, :2], axis=1)))


def _slide(geo: _Geometry, j: int, k: int, start: np.ndarray, far: float, quat: np.ndarray):
    """Position of object k (orientation ``quat``) at geom distance TOUCH_GAP from object
    j, slid from ``start`` (x, y, z) [m], ``far`` [m] out from j's centre, towards that
    centre; None when the bisection does not reach the gap."""
    centre = geo.position(j)[:2]
    direction = (start[:2] - centre) / far
    z = start[2]

    def gap(t: float) -> float:
        geo.put(k, np.array([*(centre + t * direction), z]), quat)
        return geo.distance(j, k)

    t_out, t = far, far
    while t > 0:
        t_in = max(t - SLIDE_STEP, 0.0)
        if gap(t_in) <= TOUCH_GAP:
            break
        t_out, t = t_in, t_in
    else:
        return None
    lo, hi = t_in, t_out  # gap(lo) <= TOUCH_GAP < gap(hi)
    while hi - lo > 0.25 * TOUCH_TOLERANCE:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(mid) <= TOUCH_GAP else (lo, mid)
    pos = np.array([*(centre + hi * direction), z])
    geo.put(k, pos, quat)
    if abs(geo.distance(j, k) - TOUCH_GAP) > TOUCH_TOLERANCE:
        return None
    return pos


def layout_scene(
    objects: Sequence[SimObject],
    seed: int,
    touching: float = 0.5,
    mu: float = 0.5,
    region: Workspace = WORKSPACE,
    visual: VisualSpec | None = None,
    drop_bin: DropBin | None = None,
) -> Layout:
    """Build a scene of ``objects`` and lay them out, some pairs touching.

    Args:
        objects: the objects (each loaded once, as for `build_scene`).
        seed: seed of every draw (the same seed, the same layout).
        touching: probability in [0, 1] that an object after the first is placed against
            an earlier one (0: all apart; 1: each touches at least one earlier object).
        mu: pad-object friction (`build_scene`).
        region: rectangle on the table holding every object's whole footprint [m].
        visual: the scene's look (`build_scene`).
        drop_bin: a bin beside the workspace (`build_scene`), or None.

    Returns:
        The layout: the scene reset to the new poses (call ``scene.settle()``), and the
        pairs placed touching.

    Raises:
        SimError: touching outside [0, 1], or an object cannot be placed in the region
            (too many or too large objects for it).
    """
    if not 0.0 <= touching <= 1.0:
        raise SimError(f"touching must be a probability in [0, 1], got {touching}")
    scene = build_scene(objects, mu=mu, seed=seed, visual=visual, drop_bin=drop_bin)
    rng = np.random.default_rng([int(seed), LAYOUT_STREAM])
    geo = _Geometry(scene)
    radii = [_radius(obj) for obj in objects]
    for k in range(len(objects)):  # park everything far away, off the table, apart
        geo.put(k, np.array([10.0 + 2.0 * k, 10.0, 1.0]), np.array([1.0, 0, 0, 0]))
    placed: list[int] = []
    pairs: list[tuple[int, int]] = []
    poses: list[tuple[np.ndarray, np.ndarray]] = []  # of the placed objects, in order
    for k, obj in enumerate(objects):
        want_touch = bool(placed) and rng.uniform() < touching
        for attempt in range(ATTEMPTS):
            pos, quat = sample_pose(obj, rng, region)
            neighbour = None
            if want_touch and attempt < ATTEMPTS // 2:
                neighbour = placed[int(rng.integers(len(placed)))]
                far = radii[neighbour] + radii[k] + 0.01
                bearing = rng.uniform(0, 2 * np.pi)
                xy = geo.position(neighbour)[:2] + far * np.array(
                    [np.cos(bearing), np.sin(bearing)]
                )
                pos = _slide(geo, neighbour, k, np.array([*xy, pos[2]]), far, quat)
                if pos is None:
                    continue
            geo.put(k, pos, quat)
            others = [j for j in placed if j != neighbour]
            if _footprint_inside(obj, pos, quat, region) and _clear_of(geo, k, others):
                break
        else:
            raise SimError(
                f"cannot lay out {obj.name!r} (object {k}) in the region "
                f"{region.x_range} x {region.y_range} m in {ATTEMPTS} draws: too many or too "
                f"large objects for it ({len(objects)})"
            )
        if neighbour is not None:
            pairs.append((neighbour, k))
        placed.append(k)
        poses.append((pos, quat))
    for k, (pos, quat) in enumerate(poses):
        scene.place(k, pos, quat)
    return Layout(scene=scene, touching=tuple(pairs), region=region)


def pair_distance(scene: Scene, j: int, k: int) -> float:
    """Geom distance between objects j and k at the scene's current state [m] (capped at
    0.05 m; negative when interpenetrating)."""
    geo = _Geometry(scene)
    mujoco.mj_kinematics(geo.model, geo.data)
    return geo.distance(j, k)


def touching_pairs(scene: Scene, within: float = TOUCH_MEASURED) -> tuple[tuple[int, int], ...]:
    """Pairs (j, k), j < k, of objects whose collision geoms are closer than ``within`` [m]
    at the scene's current state."""
    geo = _Geometry(scene)
    mujoco.mj_kinematics(geo.model, geo.data)
    n = len(scene.names)
    return tuple(
        (j, k) for j in range(n) for k in range(j + 1, n) if geo.distance(j, k, within) < within
    )
