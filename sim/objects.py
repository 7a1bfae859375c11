"""Objects to grasp: built-in extrusions and solids by name, or any mesh file, as MJCF bodies.

`load_object` returns a `SimObject` whose ``mjcf_model`` holds one body named ``object``
with no joint: `symgrasp.sim.compose` attaches it and adds the free joint. Attach each model once;
load the object again for a second copy (built geometry is memoised, so that is cheap).
What the geometry and its geoms are made of: `symgrasp.sim.object_geometry`.

Object frame: origin at the centre of mass. An extrusion's outline lies in the x-y plane
(its exact outline is ``SimObject.outline``), extruded over z in [-h/2, h/2]; it rests
flat on the table. A solid's rest poses are the stable ones that MuJoCo holds
(``SimObject.rest_quats``, from `symgrasp.sim.rest_poses` and `symgrasp.sim.poses`).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from dm_control import mjcf

from symgrasp.planner import shapes
from symgrasp.sim import mesh_decompose, novel, novel3d, poses, rest_poses, solids
from symgrasp.sim.errors import SimError
from symgrasp.sim.frames import quat_axis_angle
from symgrasp.sim.object_geometry import (
    DEFAULT_DENSITY,
    ObjectGeometry,
    extrusion_geometry,
    mesh_geometry,
    object_mjcf,
    outline_extrusion,
    primitive_geometry,
)
from symgrasp.sim.paths import input_file

DEFAULT_OBJECT = "egg"  # the paper's generic egg: what `make run` grasps
EXTRUSION_SIZE = 0.07  # default largest extent of an extrusion's outline [m]
EXTRUSION_HEIGHT = 0.04  # default extrusion height [m]
# Extrusions of their own size and height: name -> (largest extent, height) [m]. The
# washer: 78 mm across (its 62.4 mm hole takes the closed jaws,
# `symgrasp.planner.shapes.WASHER_INNER`; squeezed from outside it needs an opening of
# 98 mm of the jaws' 100), 16 mm thick (the catalogue's thinnest: every built-in is over
# 15 mm thick, tests/test_objects).
_EXTRUSION_SIZES: dict[str, tuple[float, float]] = {"washer": (0.078, 0.016)}
MESH_FILE_SUFFIXES = (".obj", ".stl", ".ply", ".glb", ".gltf", ".off")
MIN_SIZE = 0.005  # smallest largest extent of an object [m]: below it nothing is seen or held
MIN_THICKNESS = 0.0005  # thinnest extent of a mesh object [m] (a thinner plate is degenerate)
MAX_SIZE = 1.0  # largest extent of an object [m]: a mesh over it was likely in millimetres


@dataclass(frozen=True)
class SimObject:
    """An object ready to be attached to a scene.

    Attributes:
        name: built-in name or mesh file stem.
        kind: ``"extrusion"``, ``"solid"`` or ``"mesh"`` (loaded from a file).
        mjcf_model: model whose worldbody holds the one body ``object`` (no joint).
        density: [kg/m^3].
        volume: [m^3], of the exact geometry (convex hull for a mesh file that is not
            closed).
        mass: density x volume [kg]; equals the compiled body mass.
        extent: bounding-box size in the object frame, shape (3,) [m].
        vertices: points of the visual surface in the object frame, shape (V, 3) [m]
            (their hull is the object's hull): lowest points, bounding boxes.
        concave: True when the object is not convex (its collision is in pieces).
        n_collision: number of collision geoms.
        outline: extrusions only: exact counter-clockwise outline, shape (N, 2) [m].
        holes: extrusions only: clockwise inner boundaries, each (M, 2) [m].
        height: extrusions only: extrusion height [m].
        rest_quats: quaternions (w, x, y, z) rotating the object frame into its stable
            rest poses on a horizontal table, most probable first, shape (K, 4) (read-only);
            yaw about z is free.
    """

    name: str
    kind: str
    mjcf_model: mjcf.RootElement
    density: float
    volume: float
    mass: float
    extent: np.ndarray
    vertices: np.ndarray
    concave: bool
    n_collision: int
    outline: np.ndarray | None
    holes: tuple[np.ndarray, ...]
    height: float | None
    rest_quats: np.ndarray


_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
_LYING = quat_axis_angle((1, 0, 0), np.pi / 2)  # object z axis -> horizontal


def _scaled(mesh: trimesh.Trimesh, size: float) -> trimesh.Trimesh:
    mesh.apply_scale(size / float(np.ptp(mesh.vertices, axis=0).max()))
    return mesh


def _mesh_solid(mesh: trimesh.Trimesh, kind: str, label: str) -> ObjectGeometry:
    """A mesh's geometry with the stable rest orientations that MuJoCo holds."""
    geom = mesh_geometry(mesh, kind, label)
    rest = poses.settling_quats(geom, rest_poses.stable_quats(geom.vertices))
    return dataclasses.replace(geom, rest_quats=rest)


# Built-ins: name -> (default largest extent [m], builder(size) -> ObjectGeometry).
_SOLIDS: dict[str, tuple[float, Callable[[float], ObjectGeometry]]] = {
    "sphere": (0.06, lambda s: primitive_geometry("sphere", (s / 2,), [_IDENTITY])),
    "capsule": (0.09, lambda s: primitive_geometry("capsule", (0.22 * s, 0.28 * s), [_LYING])),
    "box": (0.06, lambda s: primitive_geometry(
        "box", (0.5 * s, 0.375 * s, 0.29 * s),
        [_IDENTITY, _LYING, quat_axis_angle((0, 1, 0), np.pi / 2)])),
    "cylinder_standing": (0.075, lambda s: primitive_geometry(
        "cylinder", (0.34 * s, 0.5 * s), [_IDENTITY])),
    "cylinder_lying": (0.08, lambda s: primitive_geometry(
        "cylinder", (0.25 * s, 0.5 * s), [_LYING])),
    "ellipsoid": (0.08, lambda s: primitive_geometry(
        "ellipsoid", (0.5 * s, 0.37 * s, 0.28 * s), [_IDENTITY])),
    "egg_solid": (0.065, lambda s: _mesh_solid(_scaled(solids.revolution(solids.egg_profile()), s),
                                               "solid", "egg_solid")),
    "apple": (0.075, lambda s: _mesh_solid(_scaled(solids.revolution(solids.apple_profile()), s),
                                           "solid", "apple")),
    "pear": (0.09, lambda s: _mesh_solid(_scaled(solids.revolution(solids.pear_profile()), s),
                                         "solid", "pear")),
    "banana": (0.095, lambda s: _mesh_solid(_scaled(solids.banana(), s), "solid", "banana")),
}  # fmt: skip

_COLOURS = {
    "extrusion": (0.85, 0.45, 0.2, 1.0),
    "solid": (0.75, 0.25, 0.25, 1.0),
    "mesh": (0.3, 0.45, 0.8, 1.0),
    "apple": (0.75, 0.1, 0.1, 1.0),
    "pear": (0.7, 0.75, 0.2, 1.0),
    "banana": (0.95, 0.8, 0.2, 1.0),
    "egg_solid": (0.93, 0.88, 0.78, 1.0),
}


def list_objects() -> tuple[str, ...]:
    """Names of the built-in objects: the extrusions of `symgrasp.planner.shapes`, then the
    solids."""
    return tuple(shapes.OUTLINE_NAMES) + tuple(_SOLIDS)


@functools.lru_cache(maxsize=128)
def _builtin_geometry(name: str, size: float) -> ObjectGeometry:
    if name in _SOLIDS:
        return _SOLIDS[name][1](size)
    return extrusion_geometry(name, size, extrusion_height(name))


def extrusion_height(name: str) -> float:
    """Height [m] of the built-in extrusion ``name`` (`EXTRUSION_HEIGHT` unless its own)."""
    return _EXTRUSION_SIZES.get(name, (EXTRUSION_SIZE, EXTRUSION_HEIGHT))[1]


@functools.lru_cache(maxsize=128)
def _novel_geometry(k: int, size: float) -> ObjectGeometry:
    spec = novel.novel_spec(k)
    if spec["family"] == "superquadric":
        return _mesh_solid(_scaled(novel.superquadric_mesh(spec), size), "solid", f"novel:{k}")
    return outline_extrusion(novel.novel_outline(spec), size, spec["height"])


@functools.lru_cache(maxsize=128)
def _novel3d_geometry(k: int, size: float) -> ObjectGeometry:
    mesh = _scaled(novel3d.novel3d_mesh(novel3d.novel3d_spec(k)), size)
    return _mesh_solid(mesh, "solid", f"novel3d:{k}")


def clear_cache(disk: bool = True) -> int:
    """Forget the memoised built-in geometry and (with ``disk``) the disk cache of CoACD.

    For timing builds: ``clear_cache()`` makes the next load cold; ``clear_cache(False)``
    makes it what a fresh process sees, decompositions read from the disk cache
    (`symgrasp.sim.mesh_decompose.cache_dir` says where it is; point ``$SYMGRASP_CACHE`` at
    a scratch directory to keep the user's).

    Returns:
        The number of cache files removed.
    """
    _builtin_geometry.cache_clear()
    _novel_geometry.cache_clear()
    _novel3d_geometry.cache_clear()
    return mesh_decompose.clear_cache() if disk else 0


def _file_geometry(path: Path, size: float | None, scale: float | None) -> ObjectGeometry:
    if not path.exists():
        raise SimError(f"no such mesh file: {path}")
    input_file(path, "mesh file")  # a FIFO or a device: refused unopened (it would block)
    try:
        loaded = trimesh.load(str(path), force="mesh")
    except Exception as err:
        reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise SimError(f"cannot read mesh file {path}: {reason}") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise SimError(f"mesh file {path} holds no triangles")
    if not np.all(np.isfinite(loaded.vertices)) or np.ptp(loaded.vertices, axis=0).max() <= 0:
        raise SimError(f"mesh {path} has no extent (its vertices coincide or are not finite)")
    extent = np.ptp(loaded.vertices, axis=0)
    if scale is None and size is None and extent.max() > MAX_SIZE:
        raise SimError(
            f"mesh {path} is {extent.max():g} units across, taken as metres; if its units "
            f"are millimetres give --size {extent.max() * 1e-3:g} (its largest extent in "
            "metres; scale=0.001 from Python)"
        )
    if scale is not None:
        loaded.apply_scale(scale)
    elif size is not None:
        _scaled(loaded, size)
    extent = np.ptp(loaded.vertices, axis=0)
    _check_size(float(extent.max()), f"mesh {path}")
    if 0 < extent.min() < MIN_THICKNESS:  # exactly flat: mesh_geometry says "no volume"
        raise SimError(
            f"mesh {path} is {extent.min():.3g} m thin: below the thinnest object, "
            f"{MIN_THICKNESS * 1e3:g} mm (a flat or degenerate mesh)"
        )
    return _mesh_solid(loaded, "mesh", f"file {path}")


def _check_size(size: float, what: str) -> None:
    """Refuses an object whose largest extent [m] is outside [MIN_SIZE, MAX_SIZE]."""
    if size < MIN_SIZE:
        raise SimError(
            f"{what} would be {size:.3g} m across: below the smallest object, "
            f"{MIN_SIZE * 1e3:g} mm (--size is the largest extent in metres)"
        )
    if size > MAX_SIZE:
        raise SimError(
            f"{what} would be {size:.3g} m across: above the largest object, {MAX_SIZE:g} m "
            "(--size is the largest extent in metres)"
        )


def load_object(
    name_or_path: str | Path,
    size: float | None = None,
    scale: float | None = None,
    density: float = DEFAULT_DENSITY,
    rgba: tuple[float, float, float, float] | None = None,
) -> SimObject:
    """A built-in object by name, or a mesh file (anything trimesh reads) by path.

    Args:
        name_or_path: one of `list_objects()`, ``novel:K`` / ``novel3d:K`` (procedural
            object K of `symgrasp.sim.novel` / `symgrasp.sim.novel3d`), or a path to an
            OBJ/STL/PLY/GLB file.
        size: largest extent of the object [m] (a built-in's outline for extrusions).
        scale: factor on the built-in's default size, or on a mesh file's own units (which
            are taken as metres). Give at most one of ``size`` and ``scale``.
        density: [kg/m^3].
        rgba: colour of the visual geoms; default by kind.

    Raises:
        SimError: unknown name, unreadable, empty or flat mesh file, bad size or density;
            a largest extent outside [`MIN_SIZE`, `MAX_SIZE`] (a mesh over `MAX_SIZE` in
            its own units, likely millimetres, names the ``--size`` in metres) or a mesh
            thinner than `MIN_THICKNESS`.
    """
    if size is not None and scale is not None:
        raise SimError("give either size or scale, not both")
    for label, value in (("size", size), ("scale", scale), ("density", density)):
        if value is not None and not (np.isfinite(value) and value > 0):
            raise SimError(f"{label} must be a positive number, got {value}")
    key = str(name_or_path)
    if key in list_objects():
        if key in _SOLIDS:
            default = _SOLIDS[key][0]
        else:
            default = _EXTRUSION_SIZES.get(key, (EXTRUSION_SIZE, EXTRUSION_HEIGHT))[0]
        s = size if size is not None else default * (scale or 1.0)
        _check_size(float(s), key)
        geom, name = _builtin_geometry(key, float(s)), key
    elif novel.is_novel(key):
        k = novel.novel_seed(key)
        s = size if size is not None else novel.novel_spec(k)["size"] * (scale or 1.0)
        _check_size(float(s), key)
        geom, name = _novel_geometry(k, float(s)), f"novel_{k}"
    elif novel3d.is_novel3d(key):
        k = novel3d.novel3d_seed(key)
        s = size if size is not None else novel3d.SIZE * (scale or 1.0)
        _check_size(float(s), key)
        geom, name = _novel3d_geometry(k, float(s)), f"novel3d_{k}"
    elif Path(key).suffix.lower() in MESH_FILE_SUFFIXES or Path(key).exists():
        geom, name = _file_geometry(Path(key), size, scale), Path(key).stem
    else:
        raise SimError(f"unknown object {key!r}; built-ins: {', '.join(list_objects())}")
    colour = rgba or _COLOURS.get(name, _COLOURS[geom.kind])
    return SimObject(
        name=name,
        kind=geom.kind,
        mjcf_model=object_mjcf(name, geom, density, colour),
        density=float(density),
        volume=geom.volume,
        mass=float(density) * geom.volume,
        extent=np.ptp(geom.vertices, axis=0),
        vertices=geom.vertices,
        concave=geom.concave,
        n_collision=1 if geom.primitive else len(geom.pieces),
        outline=geom.outline,
        holes=geom.holes,
        height=geom.height,
        rest_quats=geom.rest_quats,
    )
