"""The friction experiment (run by ``symgrasp evaluate --friction-sweep``).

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

Jaw direction: parallel jaws take a grasp on A with their faces along the (parallel)
contact tangents, i.e. closing along the common normal (`Grasp.angle`), the two contacts
offset across the pads by width x tan a. `controllers.sequence` aims the jaws along the
chord p1 -> p2 (right for type 1 grasps, where chord and normal agree). So the planner of
this experiment hands the sequence the jaw line instead of the contacts: the points
``midpoint -+ (width / 2) x closing direction``, which puts the pads centred on the grasp
midpoint, closing along the normal, at the planned opening; the true contacts stay in the
JSON lines (``contacts_planned``).

Each episode runs `scripts.experiments.episode.run_episode` with this module's planner in
place of the
configured one (`_reference_planner`).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from scipy.spatial import cKDTree

from controllers.sequence import GraspPlanner
from planner.baselines import minor_axis
from planner.bspline import Contour
from planner.grasps import Grasp, find_grasps
from planner.gripper import ParallelJawGripper
from scripts.experiments.episode import EpisodeConfig, run_episode
from scripts.experiments.evaluation import (
    EpisodeSpec,
    EvaluationError,
    crash_record,
    error_bars,
    evaluation_keys,
    markdown_table,
    pyplot,
    reason_class,
    run_batch,
    success_rates,
    trial_seed,
)
from sim.objects import load_object
from sim.robot import SCENE_PATH, gripper_from_model

FRICTION_OBJECTS = ("smile", "cookie_cutter_bell")
PLANNER_NAME = "type2a"
CONTACT_MATCH = 0.003  # measured contacts this close to the planned ones: as planned [m]
ICP_ITERATIONS = 30
ICP_STARTS = 8  # initial rotations: the principal-axis alignment plus multiples of pi / 4
REGISTRATION_MAX_RMS = 0.002  # a worse fit of the exact outline is a failed registration [m]
REGISTRATION_SAMPLES = 400


def best_type2(contour: Contour, gripper: ParallelJawGripper) -> Grasp | None:
    """The accessible type 2a grasp of least mu_required, planned without a mu filter."""
    grasps = [g for g in find_grasps(contour, gripper) if g.kind == "2a" and g.accessible]
    return min(grasps, key=lambda g: g.mu_required, default=None)


def jaw_line(grasp: Grasp) -> Grasp:
    """The grasp with p1, p2 moved onto its jaw closing line (module doc).

    The midpoint stays; p1, p2 become ``midpoint -+ (width / 2) (cos angle, sin angle)``,
    so their chord is the closing direction and its length the pad separation.
    """
    axis = np.array([np.cos(grasp.angle), np.sin(grasp.angle)])
    half = 0.5 * grasp.width * axis
    return replace(grasp, p1=grasp.midpoint - half, p2=grasp.midpoint + half)


@functools.cache
def _model_gripper() -> ParallelJawGripper:
    return gripper_from_model(mujoco.MjModel.from_xml_path(str(SCENE_PATH)))


@functools.cache
def reference_grasp(name: str) -> Grasp:
    """The best accessible type 2a grasp of a built-in extrusion's exact outline [m].

    Raises:
        EvaluationError: for an object without an exact outline or without such a grasp.
    """
    obj = load_object(name)
    if obj.outline is None:
        raise EvaluationError(f"{name}: the friction sweep needs an extrusion's exact outline")
    grasp = best_type2(Contour.fit(obj.outline), _model_gripper())
    if grasp is None:
        raise EvaluationError(f"{name}: no accessible type 2a grasp for the friction sweep")
    return grasp


def register_outline(outline: np.ndarray, contour: Contour) -> tuple[np.ndarray, np.ndarray, float]:
    """Rigid motion (no reflection) taking an exact outline onto a seen contour.

    Starts from the centroids and the rotation aligning the principal axes, and from that
    rotation plus multiples of pi / 4 (the axis sign is ambiguous and ICP has local
    minima), refines each by point-to-point ICP against dense contour samples and keeps
    the one with the smallest residual.

    Args:
        outline: the exact outline, shape (N, 2) [m].
        contour: the seen contour [m].

    Returns:
        R, shape (2, 2), and t, shape (2,), with seen = R @ outline + t; the RMS distance
        of the moved outline to the contour [m].
    """
    exact = Contour.fit(outline)
    _, src = exact.sample(REGISTRATION_SAMPLES)
    _, dst = contour.sample(REGISTRATION_SAMPLES)
    tree = cKDTree(dst)
    c_src, a_src = minor_axis(exact)
    c_dst, a_dst = minor_axis(contour)
    base = np.arctan2(a_dst[1], a_dst[0]) - np.arctan2(a_src[1], a_src[0])
    best = None
    for theta in base + np.pi / 4 * np.arange(ICP_STARTS):
        R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
        t = c_dst - R @ c_src
        for _ in range(ICP_ITERATIONS):
            moved = src @ R.T + t
            _, nearest = tree.query(moved)
            R, t = _kabsch(src, dst[nearest])
        distance, _ = tree.query(src @ R.T + t)
        rms = float(np.sqrt(np.mean(distance**2)))
        if best is None or rms < best[2]:
            best = (R, t, rms)
    return best


def _kabsch(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares rotation and translation with dst ~ R @ src + t (2D, det R = +1)."""
    mu_src, mu_dst = src.mean(axis=0), dst.mean(axis=0)
    u, _, vt = np.linalg.svd((src - mu_src).T @ (dst - mu_dst))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    R = vt.T @ np.diag([1.0, d]) @ u.T
    return R, mu_dst - R @ mu_src


def moved_grasp(grasp: Grasp, R: np.ndarray, t: np.ndarray) -> Grasp:
    """The grasp carried by the rigid motion (R, t): contacts and closing direction."""
    turn = float(np.arctan2(R[1, 0], R[0, 0]))
    angle = float(np.angle(np.exp(1j * (grasp.angle + turn))))
    return replace(grasp, p1=R @ grasp.p1 + t, p2=R @ grasp.p2 + t, angle=angle)


def _reference_planner(name: str, planned: list[tuple[Grasp, float]]) -> GraspPlanner:
    """A planner executing the reference grasp of object ``name``, registered onto the
    seen contour, on its jaw line (module doc); each planned grasp and its registration
    residual [m] are appended to ``planned``."""
    reference = reference_grasp(name)
    outline = load_object(name).outline

    def plan(contour: Contour, gripper: ParallelJawGripper, mu: float) -> Grasp | None:
        R, t, rms = register_outline(outline, contour)
        grasp = moved_grasp(reference, R, t)
        planned.append((grasp, rms))
        return jaw_line(grasp) if rms <= REGISTRATION_MAX_RMS else None

    return plan


def run_friction_spec(spec: EpisodeSpec) -> dict[str, Any]:
    """One friction-sweep episode as a JSON line dict (never raises for the episode)."""
    t0 = time.perf_counter()
    reference = reference_grasp(spec.object)
    planned: list[tuple[Grasp, float]] = []
    try:
        # the configured planner is replaced by the type 2a one; the line says "type2a"
        config = EpisodeConfig(object=spec.object, seed=spec.seed, mu=spec.mu, planner="symmetry")
        record = run_episode(config, planner=_reference_planner(spec.object, planned)).to_dict()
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


def sweep_specs(
    objects: Sequence[str], ratios: Sequence[float], trials: int, seed: int
) -> list[EpisodeSpec]:
    """Episodes of the sweep: object, then trial (pose), then ratio."""
    if trials < 1:
        raise EvaluationError(f"--trials must be at least 1, got {trials}")
    if not ratios or any(not (r > 0 and np.isfinite(r)) for r in ratios):
        raise EvaluationError(f"every ratio must be positive and finite, got {list(ratios)}")
    specs: list[EpisodeSpec] = []
    for name in objects:
        mu_required = reference_grasp(name).mu_required
        concave = bool(load_object(name).concave)
        for trial in range(trials):
            for ratio in ratios:
                specs.append(
                    EpisodeSpec(
                        len(specs),
                        name,
                        trial,
                        trial_seed(seed, trial),
                        float(ratio * mu_required),
                        PLANNER_NAME,
                        concave,
                    )
                )
    return specs


def run_sweep(
    objects: Sequence[str] | None,
    ratios: Sequence[float],
    trials: int,
    seed: int,
    out_path: str | Path,
    jobs: int = 1,
) -> list[dict[str, Any]]:
    """Runs the sweep, one JSON line per episode (`scripts.experiments.evaluation.run_batch`)."""
    specs = sweep_specs(objects or FRICTION_OBJECTS, ratios, trials, seed)
    return run_batch(specs, out_path, jobs=jobs, runner=run_friction_spec)


def report_text(records: Sequence[dict[str, Any]]) -> str:
    """Markdown: success against mu / mu_required per object and pooled, with the
    reference mu_required, the registration residual and the failure reasons."""
    if not records:
        raise EvaluationError("no episodes to summarise")
    excluded = [r for r in records if not r.get("registered")]
    records = [r for r in records if r.get("registered")]
    lines = [f"# Friction experiment: {len(records)} episodes", ""]
    if excluded:
        counts: dict[str, int] = {}
        for r in excluded:
            reason = reason_class(r.get("failure_reason"))
            counts[reason] = counts.get(reason, 0) + 1
        listed = "; ".join(f"{reason} x{n}" for reason, n in counts.items())
        lines += [f"Left out (no registered grasp): {len(excluded)} episodes: {listed}.", ""]
    if not records:
        return "\n".join(lines) + "\n"
    ratios = sorted({float(r["ratio"]) for r in records})
    objects = _objects(records)
    lines += [
        "Type 2a grasps executed at mu = ratio x mu_required; columns are the ratio; cells",
        "are success with the 95% Wilson interval.",
    ]
    for title, outcome in (
        ("Squeezed at the planned contacts (after closing, both pads within 3 mm)", "closed"),
        ("Held at the planned contacts (lifted and held, pads within 3 mm)", "held"),
        ("Lifted and held (the episode's success, wherever the pads ended)", "success"),
    ):
        lines += ["", f"## {title}", ""]
        lines += _ratio_table(records, ratios, objects, outcome)
    lines += ["", "## Medians per ratio [mm]", ""]
    rows = []
    for name in objects:
        mine = [r for r in records if r["object"] == name]
        rows.append(
            [name, "pad contact offset from the plan after closing"]
            + [_median_mm(mine, x, lambda r: r.get("contact_offset")) for x in ratios]
        )
        rows.append(
            [name, "object slip relative to the pads in the hold"]
            + [_median_mm(mine, x, _hold_slip) for x in ratios]
        )
    lines += markdown_table(["object", "quantity", *[f"{x:g}" for x in ratios]], rows)
    failures = success_rates(
        [r for r in records if not r["success"]],
        lambda r: (f"{float(r['ratio']):g}", reason_class(r.get("failure_reason"))),
    )
    lines += ["", "## Failure reasons by ratio", ""]
    rows = [[g[0], g[1], str(rate.n)] for g, rate in sorted(failures.items())]
    lines += markdown_table(["ratio", "reason", "episodes"], rows) if rows else ["none"]
    return "\n".join(lines) + "\n"


def _hold_slip(record: dict[str, Any]) -> float | None:
    held = (record.get("criteria") or {}).get("is_held") or {}
    return held.get("value")


def _median_mm(records: Sequence[dict[str, Any]], ratio: float, value) -> str:
    """Median of ``value(record)`` [m] over the records at ``ratio``, in mm ("-" if none)."""
    values = [value(r) for r in records if float(r["ratio"]) == ratio]
    values = [v for v in values if v is not None]
    return f"{1e3 * float(np.median(values)):.1f}" if values else "-"


def records_mu(records: Sequence[dict[str, Any]], name: str) -> float:
    """The reference mu_required of object ``name`` in the records."""
    return float(next(r["mu_required_reference"] for r in records if r["object"] == name))


def _objects(records: Sequence[dict[str, Any]]) -> list[str]:
    return list(dict.fromkeys(r["object"] for r in records))


def _ratio_table(
    records: Sequence[dict[str, Any]], ratios: list[float], objects: list[str], outcome: str
) -> list[str]:
    """Rows object (and "all"), columns ratio, cells the outcome's success rate."""

    def score(r: dict[str, Any]) -> bool:
        if outcome == "closed":
            return r.get("contact_offset") is not None and r["contact_offset"] < CONTACT_MATCH
        return bool(r.get("held_as_planned")) if outcome == "held" else bool(r["success"])

    scored = [{**r, "success": score(r)} for r in records]
    by_ratio = success_rates(scored, lambda r: (r["object"], f"{float(r['ratio']):g}"))
    pooled = success_rates(scored, lambda r: ("all", f"{float(r['ratio']):g}"))
    header = ["object", "mu_required", "registration rms [mm]"] + [f"{x:g}" for x in ratios]
    rows = []
    for name in [*objects, "all"]:
        subset = [r for r in records if name in ("all", r["object"])]
        ref = sorted({round(float(r["mu_required_reference"]), 4) for r in subset})
        rms = [r["registration_rms"] for r in subset if "registration_rms" in r]
        table = pooled if name == "all" else by_ratio
        rows.append(
            [
                name,
                ", ".join(f"{x:.3f}" for x in ref),
                f"{1e3 * np.median(rms):.2f} (max {1e3 * np.max(rms):.2f})" if rms else "-",
                *[
                    table[(name, f"{x:g}")].cell() if (name, f"{x:g}") in table else "-"
                    for x in ratios
                ],
            ]
        )
    return markdown_table(header, rows)


def write_report(records: Sequence[dict[str, Any]], out_path: str | Path) -> dict[str, Path]:
    """Writes ``<out>.summary.md`` and ``<out>.success_vs_ratio.png``; returns the paths."""
    stem = Path(out_path).with_suffix("")
    paths = {
        "summary": stem.with_name(stem.name + ".summary.md"),
        "plot": stem.with_name(stem.name + ".success_vs_ratio.png"),
    }
    paths["summary"].write_text(report_text(records), encoding="utf-8")
    records = [r for r in records if r.get("registered")]
    plt = pyplot()
    names = _objects(records)
    fig, axes = plt.subplots(
        1, len(names), figsize=(4.2 * len(names), 4.0), dpi=110, sharey=True, squeeze=False
    )
    outcomes = {
        "squeezed at the planned contacts": (
            lambda r: r.get("contact_offset") is not None and r["contact_offset"] < CONTACT_MATCH,
            "--",
        ),
        "held at the planned contacts": (lambda r: bool(r.get("held_as_planned")), "-"),
        "lifted and held anywhere": (lambda r: bool(r["success"]), ":"),
    }
    for ax, name in zip(axes[0], names, strict=True):
        for k, (label, (outcome, style)) in enumerate(outcomes.items()):
            subset = [{**r, "success": outcome(r)} for r in records if r["object"] == name]
            items = sorted(success_rates(subset, lambda r: (float(r["ratio"]),)).items())
            x = np.array([g[0] for g, _ in items])
            y = np.array([q.rate for _, q in items])
            err = error_bars([q for _, q in items])
            ax.errorbar(x + 0.01 * (k - 1), y, yerr=err, marker="o", capsize=3, ls=style,
                        label=label)  # fmt: skip
        ax.axvline(1.0, color="grey", ls="--", lw=1)
        ax.set_xlabel("simulated mu / mu_required")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.set_title(f"{name} (type 2a, mu_required {records_mu(records, name):.3f})")
    axes[0, 0].set_ylabel("fraction of episodes (95% Wilson)")
    axes[0, 0].legend(fontsize="x-small", loc="center right")
    fig.tight_layout()
    fig.savefig(paths["plot"])
    plt.close(fig)
    return paths
