"""A compiled scene reused across episodes: the same records as freshly compiled ones,
the per-episode settings written from the compiled values, compiles counted."""

import json

import mujoco
import numpy as np
import pytest

from symgrasp.sim import compose
from symgrasp.sim.compose import PAD_ROLLING, PAD_TORSION_PER_MU, compile_scene, scene_on
from symgrasp.sim.objects import load_object
from symgrasp.sim.scene_cache import SCENES, SceneCache, episode_scene, scene_key
from symgrasp.sim.visual import random_visual
from symgrasp.tasks.episode import EpisodeConfig, run_episode


def _without_wall_times(record) -> dict:
    out = json.loads(json.dumps(record.to_dict()))
    out.pop("wall_time")
    out["phases"] = [{k: v for k, v in p.items() if k != "wall_s"} for p in out["phases"]]
    return out


def test_an_episode_on_a_reused_model_is_the_freshly_compiled_ones_bit_for_bit():
    """Two episodes of the box in sequence on one compiled model (another seed, mu, mass
    and grip force in the second) give the records of the second on a model compiled for
    it alone: every setting is written from the compiled values, and each episode gets a
    fresh MjData, so the physics runs on identical numbers."""
    first = EpisodeConfig(object="box", seed=0, mu=1.0)
    second = EpisodeConfig(object="box", seed=3, mu=0.6, mass=0.2, grip_force=20.0)
    SCENES.clear()
    before = SCENES.compiles
    run_episode(first)
    reused = run_episode(second)
    assert SCENES.compiles == before + 1  # the second episode compiled nothing
    SCENES.clear()
    fresh = run_episode(second)
    assert reused.success and reused.object_mass == pytest.approx(0.2, rel=1e-9)
    assert _without_wall_times(reused) == _without_wall_times(fresh)


def test_a_mass_scale_gives_the_constants_of_a_model_compiled_at_that_density():
    """Mass and inertia times k, then mj_setConst, against the compiler's own integration
    at k times the density: equal to round-off (1e-12 relative) in everything the
    compiler derives from them."""
    box, k = load_object("box"), 3.7
    heavy = load_object("box", density=box.density * k)
    model = scene_on(compile_scene([box]), [box], 1.0, 0, mass_scale=k).model
    truth = compile_scene([heavy]).model
    for name in ("body_mass", "body_inertia", "body_subtreemass", "dof_invweight0",
                 "body_invweight0", "actuator_acc0"):  # fmt: skip
        np.testing.assert_allclose(getattr(model, name), getattr(truth, name), rtol=1e-12,
                                   atol=1e-15, err_msg=name)  # fmt: skip
    # ... and a scale of 1 afterwards restores the compiled masses exactly.
    model = scene_on(compile_scene([box]), [box], 1.0, 0, mass_scale=1.0).model
    np.testing.assert_array_equal(model.body_mass, compile_scene([box]).model.body_mass)


def test_every_episode_starts_from_the_compiled_model_not_the_last_episodes():
    """Settings and anything else an episode wrote into its model (a belt's surface
    velocity, sim/motion.py) stay in that episode's copy."""
    box = load_object("box")
    compiled = compile_scene([box])
    first = scene_on(compiled, [box], 0.3, 0, grip_force=5.0, mass_scale=2.0).model
    first.geom_surfacevel[compiled.ids.table_geom, :2] = [0.04, 0.02]
    model = scene_on(compiled, [box], 0.8, 0).model
    for pad in compiled.ids.pad_geoms:
        assert list(model.geom_friction[pad]) == [0.8, 0.8 * PAD_TORSION_PER_MU, PAD_ROLLING]
    for name in ("actuator_forcerange", "body_mass", "body_inertia", "geom_surfacevel"):
        np.testing.assert_array_equal(getattr(model, name), getattr(compiled.model, name))


def test_the_cache_compiles_once_per_object_look_and_gripper():
    cache = SceneCache(capacity=2)
    box, egg = load_object("box"), load_object("egg")
    poses = [episode_scene(box, scene_key("box"), 1.0, seed, cache=cache).initial_poses
             for seed in range(3)]  # fmt: skip
    assert cache.compiles == 1 and not np.array_equal(poses[0], poses[1])
    cache.compiled(scene_key("box", visual=random_visual(1)), box)  # another look
    cache.compiled(scene_key("box", gripper="fingers"), box)  # another gripper
    assert cache.compiles == 3
    cache.compiled(scene_key("egg"), egg)  # evicts the least recently used
    cache.compiled(scene_key("box"), box)
    assert cache.compiles == 5
    # the object a cached scene was compiled with, for the next episode's use
    assert cache.sim_object(scene_key("box")) is box
    assert cache.sim_object(scene_key("box", gripper="fingers")) is None  # evicted


def _model_bytes(model) -> bytes:
    buffer = np.empty(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buffer)
    return buffer.tobytes()


def test_the_parsed_scene_compiles_what_a_fresh_parse_does(monkeypatch):
    """Compiles on the process's parsed scene.xml, one after another (objects attached,
    then detached), give the models of compiles on a fresh parse, byte for byte: one
    object after another and two together."""
    box, smile = load_object("box"), load_object("smile")
    reused = [_model_bytes(compile_scene(objs).model) for objs in ([box], [smile], [smile, box])]
    fresh = []
    for objs in ([box], [smile], [smile, box]):
        monkeypatch.setattr(compose, "_PARSED", [])
        fresh.append(_model_bytes(compile_scene(objs).model))
    assert reused == fresh
