"""Procedural non-convex 3-D solids: lobed shapes with sloped sides, from one number K.

``novel3d:K`` is a star-shaped solid: in each unit direction u its surface is at radius

    r(u) = a(u) (b + sum_j c_j exp((u . d_j - 1) / w_j))

on an ellipsoid a(u) of random axes, with 3 to 6 lobes (directions d_j, heights c_j in
[0.5, 1], widths w_j in [0.04, 0.12]); the core b is found by bisection (in [`CORE_MIN`,
`CORE_MAX`], the hull fraction falls as b does) so that the solid's volume is a target
fraction, drawn in [`HULL_FRACTION_MIN`, `HULL_FRACTION_MAX`] = [0.4, 0.7], of its convex
hull's (or as near as the smallest core gets). Non-convex everywhere between the lobes,
their flanks sloped: a lobe squeezed by a vertical pad is a sloped face, unlike the
vertical sides of the extrusions of `symgrasp.sim.novel`. Every solid's largest extent is
`SIZE` (6 cm). Being star-shaped, the surface is closed and never intersects itself.

Split as for `symgrasp.sim.novel`: seeds in `TUNING_SEEDS` (0-999) are the ones code and
constants may be tuned on; `REPORT_SEEDS` (1000-1999) only report.
"""

from __future__ import annotations

import numpy as np
import trimesh

from symgrasp.sim.errors import SimError

NOVEL3D_PREFIX = "novel3d:"
NOVEL3D_STREAM = 13  # second seed word of the generator (independent of pose seeds)
SIZE = 0.06  # largest extent [m]
HULL_FRACTION_MIN, HULL_FRACTION_MAX = 0.4, 0.7  # volume / convex hull volume
TUNING_SEEDS = range(0, 1000)
REPORT_SEEDS = range(1000, 2000)
SUBDIVISIONS = 4  # icosphere subdivisions of the surface (2562 vertices)
CORE_MIN, CORE_MAX = 0.05, 2.0  # range of the core b
BISECTIONS = 10  # steps of the bisection on log b (to about 0.4 % of b)


def is_novel3d(name: str) -> bool:
    """Whether ``name`` names a procedural 3-D solid (``novel3d:K``)."""
    return str(name).startswith(NOVEL3D_PREFIX)


def novel3d_seed(name: str) -> int:
    """K of ``novel3d:K``; SimError for anything else."""
    text = str(name)[len(NOVEL3D_PREFIX) :]
    if not text.isdigit():
        raise SimError(
            f"a 3-D novel object is novel3d:K with K a non-negative integer, got {name!r}"
        )
    return int(text)


def novel3d_spec(k: int) -> dict:
    """The recipe of solid K (JSON-able): ellipsoid axes, lobes, target hull fraction."""
    rng = np.random.default_rng([int(k), NOVEL3D_STREAM])
    n = int(rng.integers(3, 7))
    directions = rng.normal(size=(n, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    heights, widths = rng.uniform(0.5, 1.0, n), rng.uniform(0.04, 0.12, n)
    return {
        "axes": [1.0, float(rng.uniform(0.6, 1.0)), float(rng.uniform(0.5, 0.9))],
        "lobes": [
            [*map(float, d), float(c), float(w)]
            for d, c, w in zip(directions, heights, widths, strict=True)
        ],
        "hull_fraction": float(rng.uniform(HULL_FRACTION_MIN, HULL_FRACTION_MAX)),
    }


def _surface(spec: dict, core: float) -> trimesh.Trimesh:
    sphere = trimesh.creation.icosphere(SUBDIVISIONS, 1.0)
    u = np.asarray(sphere.vertices)
    lobes = np.asarray(spec["lobes"])
    d, c, w = lobes[:, :3], lobes[:, 3], lobes[:, 4]
    bump = np.exp((u @ d.T - 1.0) / w) @ c
    ellipsoid = 1.0 / np.linalg.norm(u / np.asarray(spec["axes"]), axis=1)  # its radius along u
    return trimesh.Trimesh(u * (ellipsoid * (core + bump))[:, None], sphere.faces, process=False)


def hull_fraction(mesh: trimesh.Trimesh) -> float:
    """Volume of a closed mesh over its convex hull's volume, in (0, 1]."""
    return float(mesh.volume / mesh.convex_hull.volume)


def novel3d_mesh(spec: dict) -> trimesh.Trimesh:
    """The closed surface of a recipe (module doc), largest extent 1 (unit scale)."""
    target = spec["hull_fraction"]
    low, high = np.log(CORE_MIN), np.log(CORE_MAX)  # bisection on log b
    if hull_fraction(_surface(spec, CORE_MIN)) >= target:
        high = low
    for _ in range(BISECTIONS):
        mid = 0.5 * (low + high)
        if hull_fraction(_surface(spec, float(np.exp(mid)))) > target:
            high = mid
        else:
            low = mid
    mesh = _surface(spec, float(np.exp(high)))
    mesh.apply_scale(1.0 / float(np.ptp(mesh.vertices, axis=0).max()))
    return mesh
