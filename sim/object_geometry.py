"""What an object is made of, and its MJCF: extrusions, primitives and meshes.

Geoms (no default classes): *visual* geoms (group 2, no contacts) carry all the mass,
computed by MuJoCo from the density and the exact geometry (primitive formulas, or the
closed triangle mesh with ``inertia="exact"``); *collision* geoms (group 3, mass 0) are
convex: the primitive itself, or convex pieces, because MuJoCo collides every mesh as its
convex hull. Extrusions are split by the exact convex partition of their outline
(`symgrasp.sim.polygon_partition`), non-convex meshes by CoACD (`symgrasp.sim.mesh_decompose`,
cached on
disk). Collision geoms keep the table's plain friction; the pads' priority decides pad
contacts (`symgrasp.sim.compose`).

Object frame: origin at the centre of mass. An extrusion's outline lies in the x-y plane,
extruded over z in [-h/2, h/2].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh
from dm_control import mjcf

from symgrasp.planner import shapes
from symgrasp.sim import mesh_decompose, polygon_partition, triangulation
from symgrasp.sim.errors import SimError

DEFAULT_DENSITY = 500.0  # [kg/m^3], a light wood or a dense fruit
OUTLINE_SAMPLES = 256  # samples of a smooth outline (visual mesh, `SimObject.outline`)
COLLISION_TOL = 5e-4  # largest gap between a smooth outline and its collision polygon [m]
OBJECT_FRICTION = (0.5, 0.005, 0.0001)  # plain table friction (sliding, torsional, rolling)
CONVEX_TOL = 0.01  # a closed mesh whose hull is this much larger (relative) collides as its hull


@dataclass(frozen=True)
class ObjectGeometry:
    """What an object is made of, in its frame (origin at the centre of mass) [m].

    ``primitive`` is (MuJoCo geom type, size) for a primitive solid, else None and
    ``mesh`` (vertices (V, 3), faces (F, 3)) is the visual mesh; ``pieces`` are the vertex
    sets of the convex collision pieces (unused for primitives). Built geometry is
    memoised and shared, so its arrays are read-only.

    Attributes:
        kind: ``"extrusion"``, ``"solid"`` or ``"mesh"``.
        volume: [m^3] of the exact geometry (the hull for a mesh that is not closed).
        vertices: points of the visual surface, shape (V, 3) [m].
        primitive: (geom type, size) of a primitive solid, else None.
        mesh: visual triangle mesh (vertices (V, 3) [m], faces (F, 3)), else None.
        exact_inertia: the mesh is closed: MuJoCo computes its exact inertia.
        pieces: vertices of each convex collision piece, arrays (K, 3) [m].
        concave: the collision is in several pieces (or the outline has holes).
        outline, holes, height: extrusions only, see `symgrasp.sim.objects.SimObject`.
        rest_quats: stable rest orientations (w, x, y, z), shape (K, 4).
    """

    kind: str
    volume: float
    vertices: np.ndarray
    primitive: tuple[str, tuple[float, ...]] | None = None
    mesh: tuple[np.ndarray, np.ndarray] | None = None
    exact_inertia: bool = True
    pieces: tuple[np.ndarray, ...] = ()
    concave: bool = False
    outline: np.ndarray | None = None
    holes: tuple[np.ndarray, ...] = ()
    height: float | None = None
    rest_quats: np.ndarray = field(default_factory=lambda: np.array([[1.0, 0.0, 0.0, 0.0]]))

    def __post_init__(self) -> None:
        # memoised and shared by every SimObject built from it: freeze the arrays
        arrays = [self.vertices, self.rest_quats, *self.pieces, *self.holes]
        arrays += [*(self.mesh or ()), *([] if self.outline is None else [self.outline])]
        for a in arrays:
            a.flags.writeable = False


def extrusion_geometry(name: str, size: float, height: float) -> ObjectGeometry:
    """An outline of `symgrasp.planner.shapes` scaled to `size` [m] (largest extent), extruded."""
    return outline_extrusion(shapes.get_outline(name, OUTLINE_SAMPLES), size, height)


def outline_extrusion(out: shapes.Outline, size: float, height: float) -> ObjectGeometry:
    """An outline (CCW, holes CW) scaled to `size` [m] (largest extent), extruded.

    The visual mesh is the exact outline (as sampled); the collision pieces are the exact
    convex partition of the outline, simplified within `COLLISION_TOL` when it is smooth.
    Origin at the centroid, outline in the x-y plane, z in [-height/2, height/2] [m].
    """
    k = size / float(np.ptp(out.points, axis=0).max())
    loops = [out.points * k, *(h * k for h in out.holes)]
    areas = [shapes.signed_area(p) for p in loops]
    centroid = sum(shapes.polygon_centroid(p) * a for p, a in zip(loops, areas, strict=True))
    centroid = centroid / sum(areas)
    outer, *holes = (p - centroid for p in loops)
    if out.polygonal:
        coll_outer, coll_holes = outer, tuple(holes)
    else:
        coll_outer = polygon_partition.simplify_polygon(outer, COLLISION_TOL)
        coll_holes = tuple(polygon_partition.simplify_polygon(h, COLLISION_TOL) for h in holes)
    pieces = polygon_partition.convex_partition(coll_outer, coll_holes)
    verts2, tris = triangulation.triangulate(outer, tuple(holes))
    vertices, faces = _prism(verts2, tris, [outer, *holes], height)
    return ObjectGeometry(
        kind="extrusion",
        volume=sum(areas) * height,
        vertices=vertices,
        mesh=(vertices, faces),
        pieces=tuple(_extrude(p, height) for p in pieces),
        concave=len(pieces) > 1 or bool(holes),
        outline=outer,
        holes=tuple(holes),
        height=height,
    )


def _extrude(piece: np.ndarray, height: float) -> np.ndarray:
    n = len(piece)
    z = np.repeat([-height / 2, height / 2], n)[:, None]
    return np.hstack([np.vstack([piece, piece]), z])


def _prism(
    verts2: np.ndarray, tris: np.ndarray, loops: list[np.ndarray], height: float
) -> tuple[np.ndarray, np.ndarray]:
    """Closed, outward-oriented triangle mesh of an extruded outline with holes."""
    ring = np.vstack(loops)
    n = len(ring)
    vertices = np.vstack(
        [np.column_stack([ring, np.full(n, -height / 2)]),
         np.column_stack([ring, np.full(n, height / 2)])]
    )  # fmt: skip
    # caps: map the triangulation's vertices (bridge endpoints repeated) onto the loops
    index = {tuple(p): i for i, p in enumerate(ring.tolist())}
    cap = np.array([[index[tuple(verts2[j])] for j in t] for t in tris.tolist()])
    faces = [cap[:, ::-1], cap + n]
    start = 0
    for loop in loops:
        i = start + np.arange(len(loop))
        j = start + (np.arange(len(loop)) + 1) % len(loop)
        faces += [np.column_stack([i, j, j + n]), np.column_stack([i, j + n, i + n])]
        start += len(loop)
    return vertices, np.vstack(faces)


def primitive_geometry(
    kind: str, size: tuple[float, ...], rest: list[np.ndarray]
) -> ObjectGeometry:
    """A MuJoCo primitive (its ``size`` attribute) centred at the origin, axis along z.

    Args:
        kind: "sphere", "capsule", "cylinder", "box" or "ellipsoid".
        size: MuJoCo's ``size`` of that geom type [m].
        rest: its stable rest orientations, quaternions (w, x, y, z), most probable first.
    """
    if kind == "sphere":
        (r,) = size
        mesh, volume = trimesh.creation.icosphere(3, r), 4 / 3 * np.pi * r**3
    elif kind == "capsule":
        r, half = size
        mesh = trimesh.creation.capsule(height=2 * half, radius=r, count=[32, 32])
        volume = np.pi * r**2 * 2 * half + 4 / 3 * np.pi * r**3
    elif kind == "cylinder":
        r, half = size
        mesh, volume = trimesh.creation.cylinder(r, 2 * half, sections=64), np.pi * r**2 * 2 * half
    elif kind == "box":
        mesh, volume = trimesh.creation.box(2 * np.asarray(size)), 8 * float(np.prod(size))
    elif kind == "ellipsoid":
        mesh = trimesh.creation.icosphere(3, 1.0)
        mesh.apply_scale(size)
        volume = 4 / 3 * np.pi * float(np.prod(size))
    else:
        raise SimError(f"unknown primitive {kind!r}")
    return ObjectGeometry(
        kind="solid",
        volume=float(volume),
        vertices=np.asarray(mesh.vertices),
        primitive=(kind, tuple(float(s) for s in size)),
        rest_quats=np.array(rest),
    )


def mesh_geometry(mesh: trimesh.Trimesh, kind: str, label: str) -> ObjectGeometry:
    """Geometry of a solid or loaded mesh: centred on its centre of mass, decomposed.

    A closed mesh whose hull is at most `CONVEX_TOL` larger collides as its hull; any
    other goes through CoACD (`symgrasp.sim.mesh_decompose`). The rest orientation is the
    identity: the caller finds the stable ones (`symgrasp.sim.objects`).

    Args:
        mesh: the surface [m] (copied, not modified).
        kind: ``"solid"`` or ``"mesh"``.
        label: how error messages name the mesh.

    Raises:
        SimError: the mesh has no volume.
    """
    mesh = mesh.copy()
    if mesh.is_watertight and not mesh.is_volume:
        trimesh.repair.fix_normals(mesh)  # e.g. a closed mesh written inside out
    closed = bool(mesh.is_volume)
    try:
        hull = mesh.convex_hull
        hull_volume = float(hull.volume)
    except Exception:  # qhull fails on flat or degenerate point sets
        hull_volume = 0.0
    size = float(np.ptp(mesh.vertices, axis=0).max())
    if not np.isfinite(hull_volume) or hull_volume <= 1e-9 * size**3:
        raise SimError(f"mesh {label} has no volume (flat or degenerate)")
    volume = float(mesh.volume) if closed else hull_volume
    centre = mesh.center_mass if closed else hull.center_mass
    mesh.apply_translation(-centre)
    convex = closed and hull_volume <= (1.0 + CONVEX_TOL) * volume
    if convex:
        pieces = (np.asarray(mesh.convex_hull.vertices),)
    else:
        pieces = mesh_decompose.decompose_mesh(mesh.vertices, mesh.faces).pieces
    return ObjectGeometry(
        kind=kind,
        volume=volume,
        vertices=np.asarray(mesh.vertices),
        mesh=(np.asarray(mesh.vertices), np.asarray(mesh.faces)),
        exact_inertia=closed,
        pieces=pieces,
        concave=not convex,
    )


def object_mjcf(name: str, geom: ObjectGeometry, density: float, rgba) -> mjcf.RootElement:
    """The MJCF model of an object: one body ``object`` (no joint) with its geoms.

    Visual geoms (group 2, no contacts) carry the mass from `density` [kg/m^3]; collision
    geoms (group 3, mass 0) are the primitive or the convex pieces, with `OBJECT_FRICTION`.

    Args:
        name: model name (sanitised to letters, digits, ``_`` and ``-``).
        geom: the geometry.
        density: [kg/m^3].
        rgba: colour of every geom, 4 floats in [0, 1].
    """
    model = "".join(c if c.isalnum() or c in "_-" else "_" for c in name) or "object"
    root = mjcf.RootElement(model=model)
    body = root.worldbody.add("body", name="object")
    visual = dict(contype=0, conaffinity=0, group=2, density=density, rgba=rgba)
    collision = dict(group=3, mass=0, friction=OBJECT_FRICTION, rgba=rgba)
    if geom.primitive is not None:
        kind, size = geom.primitive
        body.add("geom", name="visual", type=kind, size=size, **visual)
        body.add("geom", name="collision", type=kind, size=size, **collision)
        return root
    vertices, faces = geom.mesh
    root.asset.add(
        "mesh", name="visual", vertex=vertices.ravel(), face=faces.ravel(),
        inertia="exact" if geom.exact_inertia else "convex",
    )  # fmt: skip
    body.add("geom", name="visual", type="mesh", mesh="visual", **visual)
    for i, piece in enumerate(geom.pieces):
        root.asset.add("mesh", name=f"piece{i}", vertex=piece.ravel())
        body.add("geom", name=f"collision{i}", type="mesh", mesh=f"piece{i}", **collision)
    return root
