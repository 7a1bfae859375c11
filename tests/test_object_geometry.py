"""What objects are made of (`symgrasp.sim.object_geometry`, `symgrasp.sim.solids`): masses
match analytic volumes, outlines match symgrasp.planner.shapes, the collision pieces follow
the concavities, and the concavities are real."""

import mujoco
import numpy as np
import pytest
import trimesh

from symgrasp.planner import shapes
from symgrasp.sim import object_geometry, objects
from symgrasp.sim.objects import load_object
from tests.object_support import world


def _primitive_volume(kind, size):
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return 4 / 3 * np.pi * size[0] ** 3
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return np.pi * size[0] ** 2 * 2 * size[1] + 4 / 3 * np.pi * size[0] ** 3
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return np.pi * size[0] ** 2 * 2 * size[1]
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return 8 * np.prod(size)
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return 4 / 3 * np.pi * np.prod(size)
    raise AssertionError(kind)


@pytest.mark.parametrize(
    "name", ["sphere", "capsule", "box", "cylinder_standing", "cylinder_lying", "ellipsoid"]
)
def test_primitive_mass_matches_analytic_volume(name):
    obj = load_object(name, density=650.0)
    model, _, body = world(obj)
    geoms = np.flatnonzero(model.geom_bodyid == body)
    assert len(geoms) == 2  # visual (mass) + collision (massless), same primitive
    g = geoms[0]
    assert np.array_equal(model.geom_size[geoms[0]], model.geom_size[geoms[1]])
    expected = 650.0 * _primitive_volume(model.geom_type[g], model.geom_size[g])
    assert model.body_mass[body] == pytest.approx(expected, rel=1e-6)
    if name == "box":  # and the inertia: m (b^2 + c^2) / 3 for half sizes (a, b, c)
        a, b, c = model.geom_size[g]
        m = model.body_mass[body]
        expected_inertia = m / 3 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
        assert np.allclose(np.sort(model.body_inertia[body]), np.sort(expected_inertia))


@pytest.mark.parametrize("name", shapes.OUTLINE_NAMES)
def test_extrusion_outline_mass_and_silhouette_match_the_shape(name):
    obj = load_object(name, size=0.06, density=700.0)
    ref = shapes.get_outline(name, object_geometry.OUTLINE_SAMPLES)
    k = 0.06 / np.ptp(ref.points, axis=0).max()
    # the exact outline, scaled to the size and translated, nothing else
    assert np.ptp(obj.outline, axis=0).max() == pytest.approx(0.06, rel=1e-12)
    assert np.allclose(obj.outline - obj.outline.mean(0), k * (ref.points - ref.points.mean(0)))
    shift = obj.outline[0] - k * ref.points[0]
    assert len(obj.holes) == len(ref.holes)
    for h, h_ref in zip(obj.holes, ref.holes, strict=True):
        assert np.allclose(h, k * h_ref + shift)
    # mass from the shoelace area of the reference outline x height x density
    area = sum(shapes.signed_area(p) for p in (ref.points, *ref.holes)) * k**2
    model, _, body = world(obj)
    assert obj.height == objects.extrusion_height(name)
    # (MuJoCo stores mesh vertices in single precision)
    assert model.body_mass[body] == pytest.approx(700.0 * area * obj.height, rel=1e-6)
    assert np.allclose(model.body_ipos[body], 0.0, atol=1e-7)  # frame at the centroid
    # the visual mesh's top face is the outline
    top = obj.vertices[obj.vertices[:, 2] > 0][:, :2]
    assert np.allclose(np.sort(top, axis=0), np.sort(np.vstack([obj.outline, *obj.holes]), 0))
    assert obj.concave == (name not in ("ellipse", "circle", "egg"))


def test_egg_solid_volume_matches_the_solid_of_revolution():
    """Hugelschaffer egg of length L = 65 mm, breadth 0.74 L, asymmetry 0.1 L."""
    from scipy.integrate import quad

    obj = load_object("egg_solid")
    L, B, w = 0.065, 0.74 * 0.065, 0.1 * 0.065
    r2 = lambda x: (B / 2) ** 2 * (L * L - 4 * x * x) / (L * L + 8 * w * x + 4 * w * w)  # noqa: E731
    volume = np.pi * quad(r2, -L / 2, L / 2)[0]
    assert obj.extent == pytest.approx([B, B, L], rel=2e-3)
    assert obj.volume == pytest.approx(volume, rel=1e-2)  # the mesh is inscribed, 48 sections
    assert obj.volume < volume


@pytest.mark.parametrize("name", ["pear", "banana"])
def test_fruit_pieces_follow_the_concavity(name):
    """CoACD's pieces fill far less outside the fruit than its convex hull does."""
    obj = load_object(name)
    meshes = {m.name: m for m in obj.mjcf_model.asset.mesh}
    pieces = [np.reshape(meshes[f"piece{i}"].vertex, (-1, 3)) for i in range(obj.n_collision)]
    filled = sum(trimesh.convex.convex_hull(p).volume for p in pieces)
    hull = trimesh.convex.convex_hull(obj.vertices).volume
    assert obj.concave and len(pieces) >= 2
    assert hull > 1.05 * obj.volume  # really not convex ...
    assert obj.volume * 0.98 < filled < 1.05 * obj.volume  # ... and the pieces follow it


def _ball_in_notch(obj, use_hull):
    """Stand the extrusion up (outline plane vertical, +y up) and drop a ball on x = 0."""
    outline = obj.outline
    top = float(outline[:, 1].max())
    # crossings of the outline with the vertical line x = 0: the notch floor is the highest
    a, b = outline, np.roll(outline, -1, axis=0)
    cross = (a[:, 0] - 0) * (b[:, 0] - 0) < 0
    t = a[cross, 0] / (a[cross, 0] - b[cross, 0])
    floor = float(np.max(a[cross, 1] + t * (b[cross, 1] - a[cross, 1])))
    radius = 0.006
    stand = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0])  # +90 deg about x
    lift = -float(outline[:, 1].min())  # the outline's lowest point on the table

    if use_hull:  # the same object collided as one convex hull: what MuJoCo does to a mesh
        for g in obj.mjcf_model.find_all("geom"):
            if g.group == 3:
                g.remove()
        obj.mjcf_model.asset.add("mesh", name="hull", vertex=obj.vertices.ravel())
        obj.mjcf_model.worldbody.body[0].add("geom", type="mesh", mesh="hull", mass=0)

    def add_ball(root):
        ball = root.worldbody.add("body", name="ball", pos=[0, 0, lift + top + 0.02])
        ball.add("freejoint")
        ball.add("geom", type="sphere", size=[radius], density=1000)

    model, data, _ = world(obj, pos=[0, 0, lift], quat=stand, extra=add_ball)
    mujoco.mj_step(model, data, nstep=500)
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    return data.qpos[:3].copy(), lift + floor, lift + top, radius


@pytest.mark.parametrize("name", ["u_shape", "smile"])
def test_concavities_are_real(name):
    ball, floor, top, r = _ball_in_notch(load_object(name), use_hull=False)
    assert ball[2] < top - r  # inside the notch, below the top of its arms
    assert ball[2] == pytest.approx(floor + r, abs=1e-3)  # resting on the notch floor
    assert abs(ball[0]) < 0.01
    # control: collided as its convex hull, the ball would rest on top of the arms
    ball_hull, _, top_hull, _ = _ball_in_notch(load_object(name), use_hull=True)
    assert ball_hull[2] > top_hull
