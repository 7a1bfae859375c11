"""Approximate convex decomposition of triangle meshes with CoACD, cached on disk.

MuJoCo collides every mesh geom as its convex hull, so a non-convex solid must be built
from convex pieces for its concavities to be real in collision (extrusions are partitioned
exactly instead, `symgrasp.sim.polygon_partition`). CoACD's results are cached on disk by a content
hash of the mesh and the CoACD parameters, in ``$SYMGRASP_CACHE`` or, when that is not
set, ``~/.cache/symgrasp`` (files ``coacd-<hash>.npz``), so a second load is fast. A cache
file is written atomically (temporary file, then rename); one that does not load (cut
short, corrupted, not a decomposition) is deleted with one warning line and recomputed.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symgrasp.sim.atomic import staged
from symgrasp.sim.errors import SimError

# Above this many faces CoACD always remeshes first (its voxel pre-processing at
# ``preprocess_resolution``; by default it does only for non-manifold input): a manifold
# 327k-face sphere then takes 1.9 s instead of about 70 s, for the same single piece.
LARGE_MESH_FACES = 20_000


@dataclass(frozen=True)
class CoacdParams:
    """CoACD settings, coarse enough for objects of a few centimetres to take seconds.

    Attributes:
        threshold: concavity threshold, relative to the mesh size (CoACD's ``threshold``).
        max_convex_hull: largest number of pieces (-1: no limit).
        preprocess_resolution: voxel resolution of the manifold pre-processing.
        resolution: surface samples per cut evaluation.
        mcts_nodes, mcts_iterations, mcts_max_depth: tree search for the cutting planes.
        seed: CoACD's random seed (its result is deterministic for a seed).
    """

    threshold: float = 0.04
    max_convex_hull: int = 12
    preprocess_resolution: int = 30
    resolution: int = 1000
    mcts_nodes: int = 12
    mcts_iterations: int = 60
    mcts_max_depth: int = 2
    seed: int = 0


@dataclass(frozen=True)
class MeshDecomposition:
    """Convex pieces of a mesh.

    Attributes:
        pieces: vertices of each convex piece (their hull is the piece), arrays (K, 3).
        cache_hit: True when read from the disk cache rather than computed.
        seconds: wall time of the decomposition or of the cache read [s].
        cache_file: the cache file holding this result.
    """

    pieces: tuple[np.ndarray, ...]
    cache_hit: bool
    seconds: float
    cache_file: Path


def cache_dir() -> Path:
    """The decomposition cache directory: ``$SYMGRASP_CACHE`` or ``~/.cache/symgrasp``."""
    env = os.environ.get("SYMGRASP_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "symgrasp"


def clear_cache(directory: Path | None = None) -> int:
    """Delete cached CoACD results; returns the number of files removed.

    Args:
        directory: cache directory; default :func:`cache_dir`.
    """
    d = Path(directory) if directory is not None else cache_dir()
    files = list(d.glob("coacd-*.npz")) if d.is_dir() else []
    for f in files:
        f.unlink(missing_ok=True)
    return len(files)


def _mesh_key(vertices: np.ndarray, faces: np.ndarray, params: CoacdParams) -> str:
    """Content hash of the mesh, the parameters and the CoACD version."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(faces, dtype=np.int64).tobytes())
    h.update(repr(params).encode())
    h.update(importlib.metadata.version("coacd").encode())
    if len(faces) > LARGE_MESH_FACES:  # remeshed first (keys of smaller meshes unchanged)
        h.update(b"preprocess_mode=on")
    return h.hexdigest()[:32]


def decompose_mesh(
    vertices: np.ndarray,
    faces: np.ndarray,
    params: CoacdParams = CoacdParams(),
    directory: Path | None = None,
) -> MeshDecomposition:
    """Approximate convex decomposition of a triangle mesh with CoACD, cached on disk.

    Args:
        vertices: array of shape (V, 3) [m].
        faces: triangle vertex indices, array of shape (F, 3).
        params: CoACD settings (part of the cache key).
        directory: cache directory; default :func:`cache_dir`.

    Returns:
        The convex pieces (hull vertices), whether they came from the cache, and the time.
    """
    t0 = time.perf_counter()
    d = Path(directory) if directory is not None else cache_dir()
    path = d / f"coacd-{_mesh_key(vertices, faces, params)}.npz"
    if path.is_file():
        pieces = _read_cache(path)
        if pieces is not None:
            return MeshDecomposition(pieces, True, time.perf_counter() - t0, path)
    import coacd

    coacd.set_log_level("error")
    mesh = coacd.Mesh(np.asarray(vertices, dtype=float), np.asarray(faces, dtype=np.int32))
    parts = coacd.run_coacd(
        mesh,
        threshold=params.threshold,
        max_convex_hull=params.max_convex_hull,
        preprocess_mode="on" if len(faces) > LARGE_MESH_FACES else "auto",
        preprocess_resolution=params.preprocess_resolution,
        resolution=params.resolution,
        mcts_nodes=params.mcts_nodes,
        mcts_iterations=params.mcts_iterations,
        mcts_max_depth=params.mcts_max_depth,
        seed=params.seed,
    )
    pieces = tuple(np.asarray(v, dtype=float) for v, _ in parts if len(v) >= 4)
    if not pieces:
        raise SimError("CoACD returned no convex piece")
    _write_cache(path, pieces)
    return MeshDecomposition(pieces, False, time.perf_counter() - t0, path)


def _read_cache(path: Path) -> tuple[np.ndarray, ...] | None:
    """The pieces in a cache file, or None (file deleted, one warning line) when it does not
    load as a decomposition: truncated or corrupted, or not arrays (K >= 4, 3) of finite
    floats named p0, p1, ..."""
    try:
        with np.load(path, allow_pickle=False) as z:
            names = sorted(z.files, key=lambda name: int(name[1:]) if name[1:].isdigit() else -1)
            if not names or names != [f"p{i}" for i in range(len(names))]:
                raise ValueError(f"arrays {z.files[:4]} are not p0, p1, ...")
            pieces = tuple(np.asarray(z[name], dtype=float) for name in names)
        for piece in pieces:
            if piece.ndim != 2 or piece.shape[1] != 3 or len(piece) < 4:
                raise ValueError(f"a piece of shape {piece.shape} is not (K >= 4, 3)")
            if not np.isfinite(piece).all():
                raise ValueError("a piece has non-finite vertices")
        return pieces
    except Exception as err:  # BadZipFile, EOFError, ValueError, KeyError, zlib.error, ...
        detail = str(err).strip().splitlines()[0] if str(err).strip() else ""
        print(
            f"symgrasp: warning: unreadable CoACD cache file {path} "
            f"({type(err).__name__}{': ' + detail if detail else ''}); recomputing it",
            file=sys.stderr,
        )
        path.unlink(missing_ok=True)
        return None


def _write_cache(path: Path, pieces: tuple[np.ndarray, ...]) -> None:
    """Writes the pieces atomically (`symgrasp.sim.atomic`: staged beside it, renamed)."""
    with staged(path) as tmp, tmp.open("wb") as f:
        np.savez(f, **{f"p{i}": p for i, p in enumerate(pieces)})
