"""Rest poses (`symgrasp.sim.poses`): the rest orientations of meshes and solids, each one
stable in MuJoCo, and `sample_pose` deterministic and in its region."""

import mujoco
import numpy as np
import pytest
import trimesh

from symgrasp.planner import shapes
from symgrasp.sim import objects, poses
from symgrasp.sim.objects import load_object
from symgrasp.sim.poses import sample_pose
from tests.object_support import REGION, rotation, world


def _down_axes(obj):
    """For each rest pose, the object-frame axis that points down (unit vector)."""
    return [rotation(q).T @ np.array([0.0, 0.0, -1.0]) for q in obj.rest_quats]


def test_rest_orientations_of_a_box_mesh_are_its_three_face_pairs(tmp_path):
    extents = np.array([0.06, 0.045, 0.035])
    path = tmp_path / "box.obj"
    trimesh.creation.box(extents).export(path)
    downs = _down_axes(load_object(path))
    axes = sorted(int(np.argmax(np.abs(d))) for d in downs)
    assert axes == [0, 1, 2]  # each face pair once (opposite faces are the same pose)
    assert all(np.abs(d).max() == pytest.approx(1.0) for d in downs)
    assert int(np.argmax(np.abs(downs[0]))) == 2  # the largest face is the likeliest
    # and the analytic built-in box offers the same three
    assert sorted(int(np.argmax(np.abs(d))) for d in _down_axes(load_object("box"))) == [0, 1, 2]


def test_rest_orientations_of_solids():
    (down,) = _down_axes(load_object("ellipsoid"))
    assert abs(down[2]) == pytest.approx(1.0)  # on its shortest axis
    for d in _down_axes(load_object("egg_solid")):
        assert abs(d[2]) < 0.35  # an egg lies on its side, big end a little lower
    assert any(abs(d[2]) > 0.999 for d in _down_axes(load_object("apple")))  # can stand
    banana = _down_axes(load_object("banana"))
    assert abs(banana[0][2]) > 0.95  # most likely lying flat: its curve in a horizontal plane


SOLID_RESTS = [
    (name, k)
    for name in objects.list_objects()
    if name not in shapes.OUTLINE_NAMES
    for k in range(len(load_object(name).rest_quats))
]


@pytest.mark.parametrize(("name", "k"), SOLID_RESTS, ids=[f"{n}-{k}" for n, k in SOLID_RESTS])
def test_every_rest_orientation_is_stable(name, k):
    """Placed in rest pose k just above the table, the solid stays in it (the loader checks
    mesh solids for 0.4 s at yaw 0; here at another yaw and for longer)."""
    obj = load_object(name)
    quat = np.zeros(4)
    yaw = np.array([np.cos(0.6), 0.0, 0.0, np.sin(0.6)])  # 1.2 rad about z
    mujoco.mju_mulQuat(quat, yaw, obj.rest_quats[k])
    model, data, body = world(obj)
    z = -np.min(obj.vertices @ rotation(quat).T[:, 2]) + poses.DROP_CLEARANCE
    data.qpos[:3], data.qpos[3:7] = [0.01, -0.02, z], quat
    mujoco.mj_step(model, data, nstep=400)
    R = data.xmat[body].reshape(3, 3)
    tilt = np.degrees(np.arccos(np.clip(rotation(quat)[2] @ R[2], -1.0, 1.0)))
    assert tilt < 3.0 and np.linalg.norm(data.qvel[3:6]) < 5e-2


def test_sample_pose_is_deterministic_and_in_the_region():
    obj = load_object("box")
    a = sample_pose(obj, 3, REGION)
    b = sample_pose(obj, np.random.default_rng(3), REGION)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    draws = [sample_pose(obj, s, REGION) for s in range(40)]
    pos = np.array([p for p, _ in draws])
    assert np.all((pos[:, 0] >= -0.05) & (pos[:, 0] <= 0.05))
    assert np.all((pos[:, 1] >= -0.04) & (pos[:, 1] <= 0.04))
    assert len({tuple(np.round(p, 9)) for p in pos}) == 40
    rests = set()
    for p, q in draws:
        R = rotation(q)
        lowest = np.min(obj.vertices @ R.T[:, 2]) + p[2]
        assert lowest == pytest.approx(REGION.table_height + poses.DROP_CLEARANCE, abs=1e-12)
        rests.add(int(np.argmax(np.abs(R.T[:, 2]))))  # which object axis is vertical
    assert rests == {0, 1, 2}  # every rest pose gets drawn
