"""Grasps among neighbours: will the open jaws fit between the other objects on the table?

The paper's accessibility test (section 6: can the jaws close onto the contacts?) looks at
the grasped object alone. On a cluttered table the jaws must also fit between its
neighbours. Each jaw sweeps, as it descends and closes, a rectangle in the table plane
(`jaw_sweeps`): across the closing line its pad's face depth (``jaw_depth``, centred on the
grasp midpoint), along it from the open pad's back (half the opening plus the pad's
thickness from the midpoint) in to its contact. A grasp is blocked when one of these
rectangles comes within ``clearance`` of a neighbour's outline; it is then inaccessible,
its reason naming the neighbour (`among_neighbours`). Of the grasps that fit, those whose
jaws pass a neighbour closer than ``preferred`` are ranked after the others (in the
planner's order otherwise): a pad brushing a neighbour pushes it, and a pushed neighbour
can tip into the jaws' path or off the table.

Outlines and grasps share the contour's plane and units (metres on the robot's table).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.grasps import Grasp
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.shapes import point_in_polygon, segment_distance

# Nearest a jaw may pass a neighbour's outline, as a fraction of the jaw thickness (3 mm for
# the simulated 15 mm pads): above the wrist camera's outline error (about 0.5 mm) and the
# arm's 1 mm settling tolerance.
CLEARANCE_OF_THICKNESS = 0.2
# Grasps whose jaws pass a neighbour closer than this fraction of the jaw depth (6 mm for
# the 25 mm pads) are ranked after those that pass wider.
PREFERRED_OF_DEPTH = 0.25


@dataclass(frozen=True)
class Neighbour:
    """Another object's outline on the table.

    Attributes:
        name: how a blocked grasp's reason names it.
        outline: closed polygon (N, 2), N >= 3, either orientation, in the contour's frame
            and units.
    """

    name: str
    outline: np.ndarray

    def __post_init__(self) -> None:
        outline = np.asarray(self.outline, dtype=float)
        if outline.ndim != 2 or outline.shape[1] != 2 or len(outline) < 3:
            raise PlannerError(
                f"neighbour {self.name!r}: an outline is an (N >= 3, 2) array, got shape "
                f"{outline.shape}"
            )
        if not np.all(np.isfinite(outline)):
            raise PlannerError(f"neighbour {self.name!r}: the outline has non-finite points")
        object.__setattr__(self, "outline", outline)


def jaw_sweeps(grasp: Grasp, gripper: ParallelJawGripper) -> tuple[np.ndarray, np.ndarray]:
    """The two rectangles the jaws sweep from open to their contacts, each (4, 2) [units].

    Jaw 1 is on p1's side of the midpoint. Along the closing line u (direction
    ``grasp.angle``) a rectangle spans from the contact's projection to the back of the
    open pad (opening / 2 + jaw_thickness from the midpoint); across it, jaw_depth centred
    on the grasp line.
    """
    u = np.array([np.cos(grasp.angle), np.sin(grasp.angle)])
    v = np.array([-u[1], u[0]])
    mid = 0.5 * (np.asarray(grasp.p1, dtype=float) + np.asarray(grasp.p2, dtype=float))
    back = 0.5 * gripper.opening(grasp.width) + gripper.jaw_thickness
    half = 0.5 * gripper.jaw_depth
    sweeps = []
    for p in (grasp.p1, grasp.p2):
        along = float(np.dot(np.asarray(p, dtype=float) - mid, u))
        side = 1.0 if along >= 0 else -1.0
        near, far = side * min(abs(along), back), side * back
        sweeps.append(
            np.array(
                [
                    mid + near * u - half * v,
                    mid + far * u - half * v,
                    mid + far * u + half * v,
                    mid + near * u + half * v,
                ]
            )
        )
    return sweeps[0], sweeps[1]


def _segments(polygon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return polygon, np.roll(polygon, -1, axis=0)


def _vertex_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Least distance of the vertices p (P, 2) from the segments a-b (S, 2)."""
    return float(segment_distance(p[:, None], a[None], (b - a)[None]).min())


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (
        b[..., 0] - o[..., 0]
    )


def polygon_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Distance between two closed polygons (N, 2) and (M, 2) as regions: 0 if they overlap.

    Overlap: a vertex of one inside the other, or two edges crossing; otherwise the
    distance is attained at a vertex of one of them (against an edge of the other).
    """
    a0, a1 = _segments(a)
    b0, b1 = _segments(b)
    if point_in_polygon(b, a).any() or point_in_polygon(a, b).any():
        return 0.0
    # edges crossing: the endpoints of each lie strictly on opposite sides of the other
    d1 = _cross(a0[:, None], a1[:, None], b0[None])
    d2 = _cross(a0[:, None], a1[:, None], b1[None])
    d3 = _cross(b0[None], b1[None], a0[:, None])
    d4 = _cross(b0[None], b1[None], a1[:, None])
    if np.any((d1 * d2 < 0) & (d3 * d4 < 0)):
        return 0.0
    return float(min(_vertex_distance(a, b0, b1), _vertex_distance(b, a0, a1)))


def neighbour_distances(
    grasp: Grasp, gripper: ParallelJawGripper, neighbours: Sequence[Neighbour]
) -> np.ndarray:
    """How close the jaws' sweeps come to each neighbour, shape (K,) [units] (0: overlap)."""
    sweeps = jaw_sweeps(grasp, gripper)
    return np.array(
        [min(polygon_distance(s, n.outline) for s in sweeps) for n in neighbours], dtype=float
    )


def among_neighbours(
    grasps: Sequence[Grasp],
    gripper: ParallelJawGripper,
    neighbours: Sequence[Neighbour],
    clearance: float | None = None,
    preferred: float | None = None,
) -> list[Grasp]:
    """The grasps re-judged among neighbours and re-ranked (module doc).

    Args:
        grasps: a planner's grasps, best first.
        gripper: the jaws.
        neighbours: the other objects' outlines.
        clearance: nearest a jaw may pass a neighbour [units]; default
            `CLEARANCE_OF_THICKNESS` x jaw_thickness.
        preferred: jaws passing a neighbour closer than this rank later [units]; default
            `PREFERRED_OF_DEPTH` x jaw_depth.

    Returns:
        The same grasps: the blocked ones inaccessible (no pad contacts, so not
        executable) with the reason "blocked by neighbour NAME: ...", ranked executable
        and passing wide first, then executable and passing close, then the rest, each
        group in the given order.
    """
    clearance = CLEARANCE_OF_THICKNESS * gripper.jaw_thickness if clearance is None else clearance
    preferred = PREFERRED_OF_DEPTH * gripper.jaw_depth if preferred is None else preferred
    if not neighbours:
        return list(grasps)
    judged: list[tuple[int, Grasp]] = []
    for g in grasps:
        d = neighbour_distances(g, gripper, neighbours)
        k = int(np.argmin(d))
        if d[k] < clearance and g.executable:
            reason = (
                f"blocked by neighbour {neighbours[k].name}: the jaws pass within "
                f"{d[k]:.3g} of it (clearance {clearance:.3g})"
            )
            g = dataclasses.replace(g, accessible=False, reason=reason, pad_contacts=None)
        group = 0 if g.executable and d[k] >= preferred else 1 if g.executable else 2
        judged.append((group, g))
    return [g for _, g in sorted(judged, key=lambda item: item[0])]


def among_neighbours_ordered(
    grasps: Sequence[Grasp], gripper: ParallelJawGripper, neighbours: Sequence[Neighbour]
) -> tuple[list[Grasp], np.ndarray]:
    """`among_neighbours` (default clearances), and where each re-judged grasp stood:
    (judged, order) with ``judged[k]`` the re-judged ``grasps[order[k]]``, order int (K,)
    (to keep arrays that run parallel to the grasps, e.g. their pixel contacts, in step)."""
    judged = among_neighbours(grasps, gripper, neighbours)
    places: dict[tuple, list[int]] = {}
    for k, g in enumerate(grasps):
        places.setdefault((g.kind, g.s1, g.s2), []).append(k)
    order = np.array([places[(g.kind, g.s1, g.s2)].pop(0) for g in judged], dtype=int)
    return judged, order
