"""Procedural novel objects: shapes nobody here tuned on, reproducible from one number K.

``novel:K`` is object K of a generator with five families, chosen by K's own random
stream (`numpy.random.default_rng([K, NOVEL_STREAM])`):

- ``star``: a star-shaped outline r(theta) = 1 + sum_j a_j cos(j theta + phi_j) (2 to 6
  harmonics, mostly non-convex), extruded to a random height;
- ``polygon``: a random star-shaped polygon of 5 to 11 vertices (corners, straight sides);
- ``union``: a union of 2 to 4 discs and rectangles, its outline traced from a raster;
- ``flat``: a star or polygon outline extruded to a flat piece 6 to 12 mm thick;
- ``bent``: an annular sector (a bent bar) of random radius, thickness and angle;
- ``superquadric``: a superellipsoid solid with exponents in [0.3, 1.8] (rest poses from
  its hull, as for any mesh).

Every object's largest extent is drawn in [SIZE_MIN, SIZE_MAX] = [3, 9] cm.

Split: seeds in `TUNING_SEEDS` are the ones code and constants may be tuned on; seeds in
`REPORT_SEEDS` are only ever used to report results (README and the session notes say
which range each figure comes from).
"""

from __future__ import annotations

import cv2
import numpy as np
import trimesh

from symgrasp.planner import shapes
from symgrasp.sim.errors import SimError

NOVEL_PREFIX = "novel:"
NOVEL_STREAM = 11  # second seed word of the generator (independent of pose seeds)
SIZE_MIN, SIZE_MAX = 0.03, 0.09  # largest extent [m]
HEIGHT_MIN, HEIGHT_MAX = 0.015, 0.05  # extrusion height [m]
FLAT_MIN, FLAT_MAX = 0.006, 0.012  # flat piece thickness [m]
TUNING_SEEDS = range(0, 1000)
REPORT_SEEDS = range(1000, 2000)
FAMILIES = ("star", "polygon", "union", "flat", "bent", "superquadric")
OUTLINE_POINTS = 256
RASTER = 512  # raster size of the union outline [px]


def is_novel(name: str) -> bool:
    """Whether `name` names a novel object (``novel:K``)."""
    return str(name).startswith(NOVEL_PREFIX)


def novel_seed(name: str) -> int:
    """K of ``novel:K``; SimError for anything else."""
    text = str(name)[len(NOVEL_PREFIX) :]
    if not text.isdigit():
        raise SimError(f"a novel object is novel:K with K a non-negative integer, got {name!r}")
    return int(text)


def novel_spec(k: int) -> dict:
    """The recipe of novel object K: family, size, height and shape parameters (JSON-able).

    The object is a deterministic function of this recipe; building it is `symgrasp.sim.objects`.
    """
    rng = np.random.default_rng([int(k), NOVEL_STREAM])
    family = FAMILIES[int(rng.integers(len(FAMILIES)))]
    size = float(rng.uniform(SIZE_MIN, SIZE_MAX))
    spec = {"family": family, "size": size, "height": float(rng.uniform(HEIGHT_MIN, HEIGHT_MAX))}
    if family == "flat":
        spec["height"] = float(rng.uniform(FLAT_MIN, FLAT_MAX))
        spec["outline"] = "star" if rng.random() < 0.5 else "polygon"
    if family in ("star", "flat"):
        n = int(rng.integers(2, 7))
        spec["harmonics"] = [
            [int(j), float(a), float(p)]
            for j, a, p in zip(
                rng.choice(np.arange(2, 8), n, replace=False),
                rng.uniform(0.03, 0.28, n),
                rng.uniform(0, 2 * np.pi, n),
                strict=True,
            )
        ]
    if family in ("polygon", "flat"):
        m = int(rng.integers(5, 12))
        angles = np.sort(rng.uniform(0, 2 * np.pi, m))
        spec["polygon"] = [
            [float(a), float(r)] for a, r in zip(angles, rng.uniform(0.45, 1.0, m), strict=True)
        ]
    if family == "union":
        parts = []
        for _ in range(int(rng.integers(2, 5))):
            centre = rng.uniform(-0.45, 0.45, 2)
            if rng.random() < 0.5:
                parts.append(["disc", *map(float, centre), float(rng.uniform(0.2, 0.5))])
            else:
                half = rng.uniform([0.1, 0.25], [0.3, 0.6])
                parts.append(
                    ["rect", *map(float, centre), *map(float, half), float(rng.uniform(0, np.pi))]
                )
        spec["parts"] = parts
    if family == "bent":
        spec["bent"] = {
            "radius": float(rng.uniform(0.6, 2.0)),
            "thickness": float(rng.uniform(0.18, 0.45)),
            "angle": float(rng.uniform(0.6, 1.8)),
        }
    if family == "superquadric":
        spec["axes"] = [1.0, float(rng.uniform(0.45, 1.0)), float(rng.uniform(0.3, 0.8))]
        spec["exponents"] = [float(rng.uniform(0.3, 1.8)), float(rng.uniform(0.3, 1.8))]
    return spec


def novel_outline(spec: dict) -> shapes.Outline:
    """The outline (CCW) of an extruded novel object's recipe (unit scale)."""
    family = spec["family"]
    if family == "flat":
        family = spec["outline"]
    if family == "star":
        t = np.linspace(0, 2 * np.pi, OUTLINE_POINTS, endpoint=False)
        r = 1.0 + sum(a * np.cos(j * t + p) for j, a, p in spec["harmonics"])
        r = np.maximum(r, 0.25)
        return shapes.Outline("novel", np.column_stack([r * np.cos(t), r * np.sin(t)]))
    if family == "polygon":
        a, r = np.array(spec["polygon"]).T
        pts = np.column_stack([r * np.cos(a), r * np.sin(a)])
        return shapes.Outline("novel", pts, polygonal=True)
    if family == "union":
        return shapes.Outline("novel", _union_outline(spec["parts"]), polygonal=True)
    if family == "bent":
        b = spec["bent"]
        t = np.linspace(-b["angle"] / 2, b["angle"] / 2, OUTLINE_POINTS // 2)
        outer = b["radius"] + b["thickness"] / 2
        inner = b["radius"] - b["thickness"] / 2
        pts = np.vstack(
            [
                np.column_stack([outer * np.cos(t), outer * np.sin(t)]),
                np.column_stack([inner * np.cos(t[::-1]), inner * np.sin(t[::-1])]),
            ]
        )
        return shapes.Outline("novel", pts)
    raise SimError(f"novel family {spec['family']!r} has no outline")


def _union_outline(parts: list) -> np.ndarray:
    """Outer boundary of a union of discs and rectangles (unit coordinates), CCW."""
    mask = np.zeros((RASTER, RASTER), np.uint8)
    scale = RASTER / 3.0

    def px(x, y):
        return (round((x + 1.5) * scale), round((1.5 - y) * scale))

    for part in parts:
        if part[0] == "disc":
            _, x, y, r = part
            cv2.circle(mask, px(x, y), round(r * scale), 255, -1)
        else:
            _, x, y, hx, hy, angle = part
            box = cv2.boxPoints(((x, y), (2 * hx, 2 * hy), np.degrees(angle)))
            cv2.fillPoly(mask, [np.array([px(*p) for p in box], np.int32)], 255)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    outer = max(contours, key=cv2.contourArea)
    poly = cv2.approxPolyDP(outer, 1.0, True)[:, 0, :].astype(float)
    pts = np.column_stack([poly[:, 0] / scale - 1.5, 1.5 - poly[:, 1] / scale])
    return pts if shapes.signed_area(pts) > 0 else pts[::-1]


def superquadric_mesh(spec: dict) -> trimesh.Trimesh:
    """A closed superellipsoid mesh of the recipe, largest extent 1 (unit scale)."""
    sphere = trimesh.creation.icosphere(4, 1.0)
    v = np.asarray(sphere.vertices)
    e1, e2 = spec["exponents"]
    axes = np.asarray(spec["axes"])
    # radial scaling of each unit direction onto |x|^(2/e2) + |y|^(2/e2))^(e2/e1) + |z|^(2/e1) = 1
    x, y, z = np.abs(v.T) + 1e-12
    f = ((x ** (2 / e2) + y ** (2 / e2)) ** (e2 / e1) + z ** (2 / e1)) ** (-e1 / 2)
    mesh = trimesh.Trimesh(v * f[:, None] * axes, sphere.faces, process=True)
    mesh.apply_scale(1.0 / float(np.ptp(mesh.vertices, axis=0).max()))
    return mesh
