"""Objects: every built-in compiles and settles in a minimal world of our own, masses match
analytic volumes, outlines match symgrasp.planner.shapes, concavities are real, mesh files load or
fail with a one-line error naming the file, and CoACD results come from the disk cache."""

from dataclasses import dataclass

import mujoco
import numpy as np
import pytest
import trimesh
from dm_control import mjcf

from symgrasp.planner import shapes
from symgrasp.sim import object_geometry, objects, poses, robot
from symgrasp.sim.errors import SimError
from symgrasp.sim.objects import load_object
from symgrasp.sim.poses import sample_pose

ASSETS = objects.__file__.rsplit("/sim/", 1)[0] + "/assets/objects/"


@dataclass(frozen=True)
class Region:
    """A workspace rectangle on a table top at z = 0 (the interface `sample_pose` reads)."""

    x_range: tuple[float, float] = (-0.05, 0.05)
    y_range: tuple[float, float] = (-0.04, 0.04)
    table_height: float = 0.0


REGION = Region()


def _world(obj, pos=None, quat=None, extra=None):
    """A table (box, top at z = 0) and the object: free, or fixed at (pos, quat)."""
    root = mjcf.RootElement(model="test")
    for key, value in robot.physics_options().items():  # step like the ADEPT-1 scene
        setattr(root.option, key, value)
    root.worldbody.add(
        "geom", name="table", type="box", size=[0.3, 0.3, 0.025], pos=[0, 0, -0.025],
        friction=[0.5, 0.005, 0.0001],
    )  # fmt: skip
    frame = root.worldbody.attach(obj.mjcf_model)
    if pos is None:
        frame.add("freejoint")
    else:
        frame.pos, frame.quat = pos, quat
    if extra is not None:
        extra(root)
    model = mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{obj.mjcf_model.model}/object")
    assert body >= 0
    return model, mujoco.MjData(model), body


def _rotation(quat):
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat, dtype=float))
    return R.reshape(3, 3)


REQUIRED = (
    "egg", "ellipse", "circle", "smile", "gaussian_bell", "cookie_cutter_bell", "l_shape",
    "t_shape", "cross", "star", "crescent", "kidney", "heart", "gear", "u_shape", "ring",
    "sphere", "capsule", "box", "cylinder_standing", "cylinder_lying", "ellipsoid",
    "egg_solid", "apple", "pear", "banana",
)  # fmt: skip


def test_builtin_list():
    names = objects.list_objects()
    assert len(names) >= 24 and len(set(names)) == len(names)
    assert set(REQUIRED) <= set(names)


@pytest.mark.parametrize("name", objects.list_objects())
def test_builtin_compiles_settles_and_stays_in_its_rest_pose(name):
    obj = load_object(name)
    assert obj.kind == ("extrusion" if name in shapes.OUTLINE_NAMES else "solid")
    # the model: one body, no joint of its own, collision geoms convex and massless
    assert [b.name for b in obj.mjcf_model.worldbody.body] == ["object"]
    assert not obj.mjcf_model.find_all("joint")
    model, data, body = _world(obj)
    assert model.njnt == 1  # the free joint the world added
    # graspable: some horizontal width fits the 0.10 m jaws with room to spare
    assert min(obj.extent[:2].min(), obj.extent[2]) > 0.015 and obj.extent.max() <= 0.095

    pos, quat = sample_pose(obj, 7, REGION)
    data.qpos[:3], data.qpos[3:7] = pos, quat
    mujoco.mj_forward(model, data)
    assert np.allclose(data.xipos[body], pos, atol=1e-6)  # body origin = centre of mass
    mujoco.mj_step(model, data, nstep=300)  # 0.6 s

    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert np.linalg.norm(data.qvel[:3]) < 5e-3 and np.linalg.norm(data.qvel[3:6]) < 5e-2
    R = data.xmat[body].reshape(3, 3)
    lowest = float(np.min(obj.vertices @ R.T[:, 2] + data.xpos[body][2]))
    assert -1e-3 < lowest < 5e-4  # resting on the table top
    tilt = np.degrees(np.arccos(np.clip(_rotation(quat)[2] @ R[2], -1.0, 1.0)))
    assert tilt < 3.0  # the drawn rest pose is stable
    assert np.linalg.norm(data.qpos[:2] - pos[:2]) < 3e-3


@pytest.mark.parametrize("name", objects.list_objects())
def test_compiled_mass_is_density_times_volume(name):
    obj = load_object(name, density=800.0)
    model, _, body = _world(obj)
    assert obj.mass == pytest.approx(800.0 * obj.volume, rel=1e-12)
    assert model.body_mass[body] == pytest.approx(obj.mass, rel=1e-6)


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
    model, _, body = _world(obj)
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
    model, _, body = _world(obj)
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


def _down_axes(obj):
    """For each rest pose, the object-frame axis that points down (unit vector)."""
    return [_rotation(q).T @ np.array([0.0, 0.0, -1.0]) for q in obj.rest_quats]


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
    model, data, body = _world(obj)
    z = -np.min(obj.vertices @ _rotation(quat).T[:, 2]) + poses.DROP_CLEARANCE
    data.qpos[:3], data.qpos[3:7] = [0.01, -0.02, z], quat
    mujoco.mj_step(model, data, nstep=400)
    R = data.xmat[body].reshape(3, 3)
    tilt = np.degrees(np.arccos(np.clip(_rotation(quat)[2] @ R[2], -1.0, 1.0)))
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
        R = _rotation(q)
        lowest = np.min(obj.vertices @ R.T[:, 2]) + p[2]
        assert lowest == pytest.approx(REGION.table_height + poses.DROP_CLEARANCE, abs=1e-12)
        rests.add(int(np.argmax(np.abs(R.T[:, 2]))))  # which object axis is vertical
    assert rests == {0, 1, 2}  # every rest pose gets drawn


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

    model, data, _ = _world(obj, pos=[0, 0, lift], quat=stand, extra=add_ball)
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


@pytest.mark.parametrize(
    ("file", "volume", "concave"),
    [
        ("l_bracket.stl", 1.15 * 0.04**2 * 0.02, True),
        ("octahedron.obj", 4 / 3 * 0.025**3, False),
        ("wedge.glb", 0.5 * 0.06 * 0.03 * 0.04, False),
        ("pill.ply", None, False),
    ],
)
def test_mesh_files_load_scale_and_simulate(file, volume, concave):
    obj = load_object(ASSETS + file, density=1000.0)
    assert obj.kind == "mesh" and obj.name == file.rsplit(".", 1)[0]
    assert obj.concave == concave and (obj.n_collision >= 2) == concave
    if volume is not None:
        assert obj.volume == pytest.approx(volume, rel=1e-5)
    model, data, body = _world(obj)
    assert model.body_mass[body] == pytest.approx(1000.0 * obj.volume, rel=1e-5)
    data.qpos[:3], data.qpos[3:7] = sample_pose(obj, 1, REGION)
    mujoco.mj_step(model, data, nstep=200)
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert np.linalg.norm(data.qvel[:3]) < 5e-3

    big = load_object(ASSETS + file, size=0.08)
    assert np.ptp(big.vertices, axis=0).max() == pytest.approx(0.08)
    doubled = load_object(ASSETS + file, scale=2.0)
    assert doubled.extent == pytest.approx(2 * obj.extent)
    assert doubled.volume == pytest.approx(8 * obj.volume, rel=1e-6)


def test_inside_out_mesh_file_is_repaired(tmp_path):
    bracket = trimesh.load(ASSETS + "l_bracket.stl")
    bracket.invert()
    assert bracket.volume < 0
    bracket.export(tmp_path / "inside_out.obj")
    obj = load_object(tmp_path / "inside_out.obj")
    # its own volume (not its hull's, 1.6 times larger) and its concavity
    assert obj.volume == pytest.approx(1.15 * 0.04**2 * 0.02, rel=1e-6) and obj.concave


def _write(path, content):
    (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    return path


@pytest.mark.parametrize(
    ("file", "content", "match"),
    [
        ("missing.obj", None, "no such mesh file"),
        ("garbage.stl", bytes(range(256)) * 3, None),
        ("garbage.obj", "this is not\x00 a mesh {{{", None),
        ("empty.obj", "# nothing here\n", "holds no triangles"),
        ("points.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
         "property float y\nproperty float z\nend_header\n0 0 0\n", None),
        ("flat.obj", "v 0 0 0\nv 0.05 0 0\nv 0.05 0.05 0\nv 0 0.05 0\nf 1 2 3\nf 1 3 4\n",
         "has no volume"),
    ],
)  # fmt: skip
def test_bad_mesh_files_raise_one_line_naming_the_file(tmp_path, file, content, match):
    path = tmp_path / file
    if content is not None:
        _write(path, content)
    with pytest.raises(SimError, match=match) as err:
        load_object(path)
    message = str(err.value)
    assert str(path) in message and "\n" not in message


@pytest.mark.parametrize(
    ("name", "kwargs", "match"),
    [
        ("teapot", {}, "unknown object 'teapot'; built-ins: ellipse, circle"),
        ("box", {"size": 0.05, "scale": 2.0}, "either size or scale"),
        ("box", {"size": -1.0}, "size must be a positive number"),
        ("box", {"scale": float("nan")}, "scale must be a positive number"),
        ("box", {"density": 0.0}, "density must be a positive number"),
    ],
)
def test_bad_arguments_raise(name, kwargs, match):
    with pytest.raises(SimError, match=match):
        load_object(name, **kwargs)


def test_mesh_decomposition_is_cached_on_disk(tmp_path, monkeypatch):
    import time

    import coacd

    monkeypatch.setenv("SYMGRASP_CACHE", str(tmp_path))
    calls = []
    run = coacd.run_coacd
    monkeypatch.setattr(coacd, "run_coacd", lambda *a, **k: calls.append(1) or run(*a, **k))
    times = []
    for _ in range(2):
        t0 = time.perf_counter()
        obj = load_object(ASSETS + "l_bracket.stl")
        times.append(time.perf_counter() - t0)
    print(f"\nl_bracket.stl load: cold {times[0] * 1e3:.0f} ms, cached {times[1] * 1e3:.0f} ms")
    assert len(calls) == 1 and obj.n_collision >= 2
    assert len(list(tmp_path.glob("coacd-*.npz"))) == 1
    assert objects.clear_cache() == 1
    load_object(ASSETS + "l_bracket.stl")
    assert len(calls) == 2


@pytest.mark.slow
def test_fruit_decomposition_cold_then_cached(tmp_path, monkeypatch):
    """Cold CoACD runs of the non-convex fruit in an empty cache, then cached loads."""
    import time

    import coacd

    monkeypatch.setenv("SYMGRASP_CACHE", str(tmp_path))
    calls = []
    run = coacd.run_coacd
    monkeypatch.setattr(coacd, "run_coacd", lambda *a, **k: calls.append(1) or run(*a, **k))
    objects.clear_cache()
    for name in ("pear", "banana"):
        seconds = []
        for _ in range(2):
            objects.clear_cache(disk=False)
            t0 = time.perf_counter()
            load_object(name)
            seconds.append(time.perf_counter() - t0)
        print(f"\n{name}: cold {seconds[0]:.2f} s, from the disk cache {seconds[1]:.2f} s")
    assert len(calls) == 2  # one CoACD run per fruit


def _box_file(tmp_path, extents, name="box.stl"):
    import trimesh

    path = tmp_path / name
    trimesh.creation.box(extents).export(path)
    return path


@pytest.mark.parametrize("name", ["box", "smile", "egg_solid", "novel:1000"])
def test_a_size_below_5_mm_is_refused_naming_the_smallest(name):
    from symgrasp.sim.objects import MIN_SIZE

    assert MIN_SIZE == 0.005
    with pytest.raises(SimError, match=r"would be 0\.001 m across: below the smallest object, 5"):
        load_object(name, size=0.001)
    with pytest.raises(SimError, match=r"below the smallest object, 5 mm"):
        load_object(name, scale=0.01)  # a few millimetres by scale
    extent = load_object(name, size=0.006).extent  # an extrusion's size is its outline's
    assert 0.006 in (pytest.approx(extent.max(), rel=0.05), pytest.approx(extent[:2].max()))


def test_mesh_sizes_units_and_thin_plates(tmp_path):
    mm = _box_file(tmp_path, (50.0, 30.0, 20.0), "mm.stl")  # a 5 cm box drawn in millimetres
    with pytest.raises(SimError, match=r"is 50 units across.*--scale 0\.001"):
        load_object(mm)
    assert load_object(mm, scale=0.001).extent == pytest.approx([0.05, 0.03, 0.02])
    assert load_object(mm, size=0.05).extent.max() == pytest.approx(0.05)
    with pytest.raises(SimError, match=r"mesh .*mm\.stl would be 0\.001 m across: below .* 5 mm"):
        load_object(mm, size=0.001)
    plate = _box_file(tmp_path, (0.05, 0.05, 1e-7), "plate.stl")
    with pytest.raises(SimError, match=r"is 1e-07 m thin: below the thinnest object, 0\.5 mm"):
        load_object(plate)
    with pytest.raises(SimError, match=r"above the largest object, 1 m"):
        load_object(_box_file(tmp_path, (0.05, 0.03, 0.02)), size=3.0)
