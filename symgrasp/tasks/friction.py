"""The friction experiment (run by ``symgrasp evaluate --friction-sweep``).

With flat pads (``--gripper jaws``) it runs on type 2a grasps, with thin fingers
(``--gripper fingers``, `symgrasp.planner.fingers`) on type 2s grasps (the Gaussian bell's and the
smile's, `FINGER_OBJECTS`): the fingers close along the line of their centres, which for
a 2s grasp is parallel to the chord p1 -> p2 (`best_type2` says which 2s grasp).

For objects with an accessible type 2a grasp (a local minimum of the friction function on
the anti-symmetry set, so its mu_required = tan a > 0 is known), run episodes that execute
that grasp with the simulated pad friction set to mu = ratio x mu_required for each ratio,
and report success against mu / mu_required. The theory (paper equation 5) says the grasp
fails below 1 and holds above.

The grasp is known: the best accessible type 2a grasp of the object's exact outline at its
simulated size, with the gripper measured in the compiled model (`reference_grasp`). In
each episode the planner registers that exact outline to the contour the robot sees (wrist
image and parallax; rigid 2D ICP from the principal axes, `register_outline`) and maps the
reference grasp onto it, ignoring mu. So the experiment tests the physics of one grasp of
known mu_required, not the vision's re-planning of it (on the seen contour the type 2a
minima move with its noise: the bell's is not found at all). The registration residual
and the mapped grasp are recorded in each JSON line. An episode whose registration fits
worse than `REGISTRATION_MAX_RMS`, or that never reached planning (a vision failure), says
nothing about friction: it is kept in the lines, left out of the tables and counted apart.

Three outcomes per episode, each tabulated against the ratio: squeezed at the planned
contacts (both measured pad contacts, force-weighted, after closing, within
`CONTACT_MATCH` of the plan: the planar statics the theory speaks about), held at the
planned contacts (that and the episode's success: lifted and held), and the episode's own
success. Below mu_required the jaws cannot hold the object at the planned contacts, but
closing jaws may slide it into another grasp that holds (measured ``contact_offset``).

The jaws close along the grasp's common contact normal (`Grasp.angle`), as the sequence
does for every grasp on A: the two contacts of a type 2a grasp are offset across the pads
by width x tan a, so the chord p1 -> p2 is not the closing direction.

Each episode runs `symgrasp.tasks.episode.run_episode` with this module's planner in
place of the configured one (`_reference_planner`); `symgrasp.reporting.friction_report`
tabulates and plots the lines.
"""

from __future__ import annotations

import functools
import time
from typing import Any

import numpy as np

from symgrasp.controllers.state import GraspPlanner
from symgrasp.planner.bspline import Contour
from symgrasp.planner.fingers import ThinFingerGripper, find_finger_grasps
from symgrasp.planner.grasps import Grasp, find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.quality import centre_of_mass
from symgrasp.planner.registration import moved_grasp, register_outline
from symgrasp.sim.compose import build_scene
from symgrasp.sim.objects import load_object
from symgrasp.sim.robot import FINGER_RADIUS, gripper_from_model
from symgrasp.tasks.episode import EpisodeConfig, run_episode
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.spec import EpisodeSpec, crash_record, evaluation_keys

# Type 2a grasps, flat pads. The cookie-cutter bell's 2a grasp (mu_required 0.267) was the
# smooth fit's ripple on its straight base; the default corner fit has no accessible 2a grasp
# on it (tests/test_grasps.py), so the sweep's default is the smile alone.
FRICTION_OBJECTS = ("smile",)


FINGER_OBJECTS = ("gaussian_bell", "smile")  # type 2s grasps, thin fingers


PLANNER_NAME = "type2a"


PLANNER_NAMES = {"jaws": "type2a", "fingers": "type2s"}  # the line's planner, per gripper


CONTACT_MATCH = 0.003  # measured contacts this close to the planned ones: as planned [m]


REGISTRATION_MAX_RMS = 0.002  # a worse fit of the exact outline is a failed registration [m]


def best_type2(contour: Contour, gripper: ParallelJawGripper | ThinFingerGripper) -> Grasp | None:
    """The reference grasp, planned without a mu filter: for flat pads the accessible type
    2a grasp of least mu_required; for thin fingers the accessible type 2s grasp whose
    contact line passes nearest the centre of mass (a point contact has almost no
    torsional friction, so the weight's moment about the grasp axis is what the fingers
    cannot carry; the 2s grasps of least mu_required lie across the bell's thin tails, 1
    mm from its corners, 34 mm from the centre of mass, where the fingers squeeze the
    piece out at any mu, or across the smile's tips). Not the grip per weight of
    `symgrasp.planner.quality`: without a mu it rates every grasp above its `MU_UNKNOWN`
    infinite."""
    if isinstance(gripper, ThinFingerGripper):
        grasps = [
            g for g in find_finger_grasps(contour, gripper) if g.kind == "2s" and g.accessible
        ]
        com = centre_of_mass(contour)

        def arm(g: Grasp) -> float:
            chord = g.p2 - g.p1
            offset = com - g.p1
            cross = chord[0] * offset[1] - chord[1] * offset[0]
            return abs(float(cross)) / float(np.linalg.norm(chord))

        return min(grasps, key=arm, default=None)
    grasps = [g for g in find_grasps(contour, gripper) if g.kind == "2a" and g.accessible]
    return min(grasps, key=lambda g: g.mu_required, default=None)


@functools.cache
def _model_gripper(gripper: str, finger_radius: float) -> ParallelJawGripper | ThinFingerGripper:
    scene = build_scene([], 1.0, 0, gripper=gripper, finger_radius=finger_radius)
    return gripper_from_model(scene.model)


@functools.cache
def reference_grasp(name: str, finger_radius: float | None = None) -> Grasp:
    """The reference grasp (`best_type2`) of a built-in extrusion's exact outline [m], for
    the jaws (``finger_radius`` None) or thin fingers of that radius [m], as measured in
    the model.

    Raises:
        EvaluationError: for an object without an exact outline or without such a grasp.
    """
    gripper = "jaws" if finger_radius is None else "fingers"
    obj = load_object(name)
    if obj.outline is None:
        raise EvaluationError(f"{name}: the friction sweep needs an extrusion's exact outline")
    grasp = best_type2(
        Contour.fit(obj.outline), _model_gripper(gripper, finger_radius or FINGER_RADIUS)
    )
    if grasp is None:
        kind = PLANNER_NAMES[gripper][4:]
        raise EvaluationError(f"{name}: no accessible type {kind} grasp for the friction sweep")
    return grasp


def reference_for(name: str, gripper: str, finger_radius: float) -> Grasp:
    return reference_grasp(name) if gripper == "jaws" else reference_grasp(name, finger_radius)


def _reference_planner(
    name: str, planned: list[tuple[Grasp, float]], gripper: str, finger_radius: float
) -> GraspPlanner:
    """A planner executing the reference grasp of object ``name``, registered onto the
    seen contour (module doc); each planned grasp and its registration
    residual [m] are appended to ``planned``."""
    reference = reference_for(name, gripper, finger_radius)
    outline = load_object(name).outline

    def plan(contour: Contour, gripper: ParallelJawGripper, mu: float) -> Grasp | None:
        R, t, rms = register_outline(outline, contour)
        grasp = moved_grasp(reference, R, t)
        planned.append((grasp, rms))
        return grasp if rms <= REGISTRATION_MAX_RMS else None

    return plan


def run_friction_spec(
    spec: EpisodeSpec, gripper: str = "jaws", finger_radius: float = FINGER_RADIUS
) -> dict[str, Any]:
    """One friction-sweep episode as a JSON line dict (never raises for the episode)."""
    t0 = time.perf_counter()
    reference = reference_for(spec.object, gripper, finger_radius)
    planned: list[tuple[Grasp, float]] = []
    try:
        # the configured planner is replaced by the reference one; the line says which
        config = EpisodeConfig(
            object=spec.object,
            seed=spec.seed,
            mu=spec.mu,
            planner="symmetry",
            gripper=gripper,
            finger_radius=finger_radius,
        )
        plan = _reference_planner(spec.object, planned, gripper, finger_radius)
        record = run_episode(config, planner=plan).to_dict()
    except Exception as err:  # an evaluation never loses results
        record = crash_record(spec, err)
    record.update(evaluation_keys(spec, time.perf_counter() - t0))
    record["mu_required_reference"] = reference.mu_required
    record["ratio"] = round(spec.mu / reference.mu_required, 4)
    if planned:
        g, rms = planned[-1]
        record["registration_rms"] = rms
        record["registered"] = rms <= REGISTRATION_MAX_RMS
        record["contacts_planned"] = [[float(v) for v in g.p1], [float(v) for v in g.p2]]
        offset = contact_offset(record.get("measured_contacts"), g)
        record["contact_offset"] = offset
        record["held_as_planned"] = bool(
            record["success"] and offset is not None and offset < CONTACT_MATCH
        )
    else:
        record["registered"] = False
        record["contact_offset"] = None
        record["held_as_planned"] = False
    return record


def contact_offset(measured: dict[str, Any] | None, grasp: Grasp) -> float | None:
    """Largest horizontal distance of the measured pad contacts from the planned ones [m].

    The pads are matched to the contacts the way that gives the smaller distance; None
    when a pad has no contact.
    """
    if not measured or measured.get("left_point") is None or measured.get("right_point") is None:
        return None
    pads = np.array([measured["left_point"][:2], measured["right_point"][:2]])
    planned = np.array([grasp.p1, grasp.p2])
    return float(
        min(
            np.linalg.norm(pads - planned, axis=1).max(),
            np.linalg.norm(pads[::-1] - planned, axis=1).max(),
        )
    )
