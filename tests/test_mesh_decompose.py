"""The CoACD decomposition of meshes and its disk cache."""

import numpy as np

from symgrasp.planner import shapes
from symgrasp.sim import mesh_decompose
from symgrasp.sim.triangulation import triangulate


def _l_prism():
    """A closed L-shaped prism mesh (12 vertices), built without sim/objects."""
    verts2, tris = triangulate(shapes.l_shape() * 0.05)
    n = len(verts2)
    vertices = np.vstack([np.column_stack([verts2, np.zeros(n)]),
                          np.column_stack([verts2, np.full(n, 0.02)])])  # fmt: skip
    i = np.arange(n)
    j = (i + 1) % n
    faces = np.vstack([tris[:, ::-1], tris + n, np.column_stack([i, j, j + n]),
                       np.column_stack([i, j + n, i + n])])  # fmt: skip
    return vertices, faces


def test_coacd_cache_roundtrip(tmp_path, monkeypatch):
    import coacd
    import trimesh

    calls = []
    run = coacd.run_coacd
    monkeypatch.setattr(coacd, "run_coacd", lambda *a, **k: calls.append(1) or run(*a, **k))
    vertices, faces = _l_prism()
    mesh = trimesh.Trimesh(vertices, faces)
    assert mesh.is_volume

    cold = mesh_decompose.decompose_mesh(vertices, faces, directory=tmp_path)
    warm = mesh_decompose.decompose_mesh(vertices, faces, directory=tmp_path)
    print(f"\nCoACD on a 12-vertex L prism: cold {cold.seconds * 1e3:.0f} ms, "
          f"cached {warm.seconds * 1e3:.1f} ms, {len(cold.pieces)} pieces")  # fmt: skip
    assert (cold.cache_hit, warm.cache_hit, len(calls)) == (False, True, 1)
    assert len(warm.pieces) == len(cold.pieces) >= 2  # the L is not convex
    for a, b in zip(cold.pieces, warm.pieces, strict=True):
        assert np.array_equal(a, b)
    # the pieces' hulls cover the L without much excess
    hull_volume = sum(trimesh.convex.convex_hull(p).volume for p in cold.pieces)
    assert mesh.volume * 0.99 <= hull_volume <= mesh.volume * 1.1

    # a different mesh or different parameters miss the cache; clearing it forces a rerun
    mesh_decompose.decompose_mesh(vertices * 1.5, faces, directory=tmp_path)
    assert len(calls) == 2
    assert mesh_decompose.clear_cache(tmp_path) == 2
    assert not mesh_decompose.decompose_mesh(vertices, faces, directory=tmp_path).cache_hit
    assert len(calls) == 3


def test_coacd_is_deterministic(tmp_path):
    vertices, faces = _l_prism()
    a = mesh_decompose.decompose_mesh(vertices, faces, directory=tmp_path / "a")
    b = mesh_decompose.decompose_mesh(vertices, faces, directory=tmp_path / "b")
    assert not a.cache_hit and not b.cache_hit
    assert all(np.array_equal(p, q) for p, q in zip(a.pieces, b.pieces, strict=True))


def test_cache_dir_from_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMGRASP_CACHE", str(tmp_path / "c"))
    assert mesh_decompose.cache_dir() == tmp_path / "c"
    monkeypatch.delenv("SYMGRASP_CACHE")
    assert mesh_decompose.cache_dir().parts[-2:] == (".cache", "symgrasp")


def _corruptions(good: bytes) -> dict[str, bytes]:
    """Ways a cache file goes bad: cut short by a kill, overwritten, a flipped byte."""
    import io
    import zipfile

    flipped = bytearray(good)
    flipped[len(good) // 3] ^= 0xFF  # inside the first array's data: a bad CRC
    renamed = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(good)) as src, zipfile.ZipFile(renamed, "w") as dst:
        for info in src.infolist():
            dst.writestr(info.filename.replace("p0", "q0"), src.read(info))
    wrong_shape = io.BytesIO()
    np.savez(wrong_shape, p0=np.zeros((4, 2)))
    return {
        "empty": b"",
        "truncated": good[: len(good) // 2],
        "garbage": b"not a zip file at all" * 10,
        "flipped byte": bytes(flipped),
        "wrong names": renamed.getvalue(),
        "wrong shape": wrong_shape.getvalue(),
    }


def test_a_corrupted_cache_file_is_deleted_recomputed_and_rewritten(tmp_path, monkeypatch, capsys):
    import coacd

    cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float) * 0.02
    calls = []
    monkeypatch.setattr(coacd, "run_coacd", lambda *a, **k: calls.append(1) or [(cube, None)])
    vertices, faces = _l_prism()
    first = mesh_decompose.decompose_mesh(vertices, faces, directory=tmp_path)
    good = first.cache_file.read_bytes()
    assert not first.cache_hit and len(calls) == 1
    assert capsys.readouterr().err == ""
    for n, (what, data) in enumerate(_corruptions(good).items(), start=2):
        first.cache_file.write_bytes(data)
        again = mesh_decompose.decompose_mesh(vertices, faces, directory=tmp_path)
        err = capsys.readouterr().err
        assert not again.cache_hit and len(calls) == n, what  # recomputed
        assert err.count("\n") == 1 and err.startswith("symgrasp: warning: unreadable CoACD")
        assert err.rstrip().endswith("recomputing it"), what
        assert np.array_equal(again.pieces[0], cube)
        assert first.cache_file.read_bytes() == good  # rewritten whole
        hit = mesh_decompose.decompose_mesh(vertices, faces, directory=tmp_path)
        assert hit.cache_hit and len(calls) == n and capsys.readouterr().err == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == [first.cache_file.name]  # no tmp
