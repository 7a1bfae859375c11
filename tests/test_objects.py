"""Objects: every built-in compiles and settles in a minimal world of our own, its mass is
the density times its volume, mesh files load or fail with a one-line error naming the
file, sizes and units are checked, and CoACD results come from the disk cache."""

import mujoco
import numpy as np
import pytest
import trimesh

from symgrasp.planner import shapes
from symgrasp.sim import objects
from symgrasp.sim.errors import SimError
from symgrasp.sim.objects import load_object
from symgrasp.sim.poses import sample_pose
from tests.object_support import REGION, rotation, world

ASSETS = objects.__file__.rsplit("/sim/", 1)[0] + "/assets/objects/"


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
    model, data, body = world(obj)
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
    tilt = np.degrees(np.arccos(np.clip(rotation(quat)[2] @ R[2], -1.0, 1.0)))
    assert tilt < 3.0  # the drawn rest pose is stable
    assert np.linalg.norm(data.qpos[:2] - pos[:2]) < 3e-3


@pytest.mark.parametrize("name", objects.list_objects())
def test_compiled_mass_is_density_times_volume(name):
    obj = load_object(name, density=800.0)
    model, _, body = world(obj)
    assert obj.mass == pytest.approx(800.0 * obj.volume, rel=1e-12)
    assert model.body_mass[body] == pytest.approx(obj.mass, rel=1e-6)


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
    model, data, body = world(obj)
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
    with pytest.raises(SimError, match=r"is 50 units across.*--size 0\.05 \(its largest"):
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
