"""Rest poses from the convex hull: the vectorised facet margins and big meshes."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import trimesh

from symgrasp.sim import rest_poses


def _down(quats: np.ndarray) -> np.ndarray:
    """The object-frame direction each rest pose turns onto -z (its support normal)."""
    out = []
    for q in quats:
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, q)
        out.append(R.reshape(3, 3).T @ [0.0, 0.0, -1.0])
    return np.array(out)


def test_triangle_margins_equal_the_planar_hull_margin():
    rng = np.random.default_rng(3)
    triangles = rng.normal(0.0, 0.02, (300, 3, 3)) + np.array([0.0, 0.0, 0.03])
    triangles[:5, 2] = triangles[:5, 0] + 0.5 * (triangles[:5, 1] - triangles[:5, 0])  # slivers
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True) + 1e-300
    normals[:5] = [0.0, 0.0, 1.0]
    fast = rest_poses._triangle_margins(triangles, normals)
    pairs = zip(triangles, normals, strict=True)
    slow = np.array([rest_poses._facet_margin(t, n) for t, n in pairs])
    np.testing.assert_allclose(fast, slow, rtol=0, atol=1e-12)
    assert (fast[:5] == -1.0).all()
    assert (fast[5:] > 0).sum() > 20 and (fast[5:] < 0).sum() > 20  # both cases occur


def test_a_box_rests_on_its_faces_the_largest_most_often():
    box = trimesh.creation.box((0.05, 0.03, 0.02))
    down = _down(rest_poses.stable_quats(box.vertices))
    np.testing.assert_allclose(np.abs(down[0]), [0.0, 0.0, 1.0], atol=1e-9)  # 5 x 3 cm face
    assert {tuple(np.round(np.abs(d), 9)) for d in down} == {(0, 0, 1), (0, 1, 0), (1, 0, 0)}


def _noisy_sphere(subdivisions: int) -> np.ndarray:
    sphere = trimesh.creation.icosphere(subdivisions, 0.03)
    rng = np.random.default_rng(0)
    return sphere.vertices * (1 + 0.002 * rng.standard_normal(len(sphere.vertices)))[:, None]


def test_an_82k_face_sphere_rests_once():
    vertices = _noisy_sphere(6)  # 81920 faces: 45 s before the facet margins were vectorised
    quats = rest_poses.stable_quats(vertices - vertices.mean(axis=0))
    assert quats.shape == (1, 4)  # a sphere's facets are one pose at one height


@pytest.mark.slow
def test_a_327k_face_mesh_loads_in_seconds(tmp_path, monkeypatch):
    from symgrasp.sim.objects import load_object

    monkeypatch.setenv("SYMGRASP_CACHE", str(tmp_path / "cache"))
    mesh = trimesh.creation.icosphere(7, 0.03)
    path = tmp_path / "sphere.stl"
    trimesh.Trimesh(_noisy_sphere(7), mesh.faces).export(path)
    # how long it takes is measured, not asserted here (a whole cold episode on this mesh:
    # 9.2 s wall, the session note); the test says it loads, simplified, at all
    obj = load_object(path)
    assert obj.n_collision == 1 and len(obj.rest_quats) == 1
