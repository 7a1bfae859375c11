"""Compiled scenes kept for the next episode: an MJCF is parsed and compiled once per
object and asset set, not once per episode.

`episode_scene` is `symgrasp.sim.compose.build_scene` for one object, through a small
per-process cache of `CompiledScene`s (`CACHED_SCENES`, least recently used out) keyed
by what only the MJCF compiler can change (`SceneKey`):

- the object and its size (its meshes, collision pieces and their geoms),
- the look (`VisualSpec`: lights, the table's texture, the object's colour; textures are
  assets the renderer uploads),
- the gripper (jaws or fingers of a radius: different geoms),
- the drop bin (none here: the clearing task composes its own scenes).

Everything else is written by `symgrasp.sim.compose.scene_on` into a copy of the compiled
model for each episode (a copy costs 1.5 ms, so nothing an episode writes into its model
reaches the next): the pads' friction (mu), the grip force, the object's mass (a scale of
its mass and inertia, then ``mj_setConst`` for what the compiler derives from them), and
the poses drawn from the seed; each episode gets a fresh ``MjData``. An episode on a
reused compiled scene gives the record a freshly compiled one gives, bit for bit
(tests/test_scene_cache.py). Parsing and compiling took 18 % of a warm episode.

"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

from symgrasp.sim import robot
from symgrasp.sim.compose import CompiledScene, compile_scene, scene_on
from symgrasp.sim.objects import SimObject
from symgrasp.sim.render import render_assets_key
from symgrasp.sim.scene import Scene
from symgrasp.sim.visual import VisualSpec

CACHED_SCENES = 2  # compiled scenes a process keeps (as many as the renderer's contexts)


@dataclass(frozen=True)
class SceneKey:
    """What a compiled scene depends on (only these need the MJCF compiler).

    Attributes:
        object: the object's name or mesh path.
        size: its largest extent [m], or None for its default.
        visual: the look, or None for scene.xml's.
        gripper: ``"jaws"`` or ``"fingers"``.
        finger_radius: the fingers' radius [m] (a gripper of fingers only).
    """

    object: str
    size: float | None
    visual: VisualSpec | None
    gripper: str
    finger_radius: float


class SceneCache:
    """The last `CACHED_SCENES` compiled scenes, by `SceneKey`."""

    def __init__(self, capacity: int = CACHED_SCENES):
        self.capacity = capacity
        self._scenes: OrderedDict[SceneKey, CompiledScene] = OrderedDict()
        self._assets: dict[SceneKey, bytes] = {}  # render_assets_key of each
        self._objects: dict[SceneKey, SimObject] = {}  # the object each was compiled with
        self.compiles = 0  # scenes compiled so far (a miss each)

    def compiled(self, key: SceneKey, obj: SimObject) -> CompiledScene:
        """The compiled scene of `key` (`obj` is its object), compiled on a miss."""
        compiled = self._scenes.get(key)
        if compiled is None:
            finger_radius = key.finger_radius
            compiled = compile_scene([obj], key.visual, None, key.gripper, finger_radius)
            self.compiles += 1
            self._scenes[key] = compiled
            self._assets[key] = render_assets_key(compiled.model)
            self._objects[key] = obj
            while len(self._scenes) > self.capacity:
                evicted = self._scenes.popitem(last=False)[0]
                del self._assets[evicted], self._objects[evicted]
        self._scenes.move_to_end(key)
        return compiled

    def assets_key(self, key: SceneKey) -> bytes:
        """The `render_assets_key` of a cached scene's model (its settings change none
        of what it reads)."""
        return self._assets[key]

    def sim_object(self, key: SceneKey) -> SimObject | None:
        """The object a cached scene was compiled with, or None when `key` is not cached:
        `symgrasp.sim.objects.load_object` builds the object's MJCF anew at each call
        (10 to 20 ms), and a cached scene needs none."""
        return self._objects.get(key)

    def clear(self) -> None:
        """Forget every compiled scene."""
        self._scenes.clear()
        self._assets.clear()
        self._objects.clear()


SCENES = SceneCache()  # this process's


def episode_scene(
    obj: SimObject,
    key: SceneKey,
    mu: float,
    seed: int,
    grip_force: float | None = None,
    mass_scale: float = 1.0,
    cache: SceneCache = SCENES,
) -> Scene:
    """One object's scene for an episode, on a cached compiled model (`scene_on`).

    Args:
        obj: the object, loaded at its nominal density (``key`` names it).
        key: what the compiled scene depends on.
        mu, seed, grip_force: as for `symgrasp.sim.compose.build_scene`.
        mass_scale: the object's mass over ``obj.mass`` (> 0).
        cache: the cache (the process's by default).

    Raises:
        SimError: as `build_scene`.
    """
    scene = scene_on(cache.compiled(key, obj), [obj], mu, seed, grip_force, mass_scale)
    scene.assets_key = cache.assets_key(key)
    return scene


def scene_key(
    name: str,
    size: float | None = None,
    visual: VisualSpec | None = None,
    gripper: str = "jaws",
    finger_radius: float = robot.FINGER_RADIUS,
) -> SceneKey:
    """The `SceneKey` of an episode's scene (the finger radius kept only for fingers)."""
    radius = float(finger_radius) if gripper == "fingers" else robot.FINGER_RADIUS
    return SceneKey(str(name), size, visual, gripper, radius)
