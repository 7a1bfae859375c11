"""`symgrasp figures`: the paper's pictures for the built-in outlines, as PNGs.

For each of the egg, an ellipse, the smile, the Gaussian bell and the bell-shaped cookie
cutter it writes:

    <name>_image_sets.png  the curve with A (thick, chord midpoints) and S (thin: chord
                           midpoints, and dotted the bitangent-circle centres) in the image
                           (figures 1, 3, 6)
    <name>_cspace.png      A and S in C-space with the type 1, 2a, 2s grasps (figures 7, 10)
    <name>_boxes.png       the sub-span box grid, boxes emptied by the fast null test
                           shaded, boxes holding an arc of A outlined (figure 12)
    <name>_grasps.png      the best accessible grasps (green) and the best inaccessible
                           ones (red, with the reason) on the curve, parallel-jaw pads drawn
                           at the contacts (thin fingers for type 2s)

and figure 4, ``figure4_rendered.png``: the bell cookie cutter, as a 0.2 mm plate, rendered
by MuJoCo from two cameras with the wrist camera's intrinsics 0.3 m away, one straight
down, one tilted by 35 deg (`symgrasp.tasks.affine_views`, which measures it): each
view's silhouette with its A and S midpoints, and in view 2 view 1's carried over by the
affine map between the views. The planar figures import no mujoco; figure 4 imports its
experiment (and so the renderer, EGL) only when it is drawn.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle

from symgrasp.planner import shapes
from symgrasp.planner.antisymmetry import AntiSymmetrySet, antisymmetry_set
from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasps import Grasp, find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.symmetry import SymmetrySet, symmetry_set
from symgrasp.sim.atomic import staged
from symgrasp.sim.paths import output_dir

SHAPES = ("egg", "ellipse", "smile", "gaussian_bell", "cookie_cutter_bell")
GRIPPER = ParallelJawGripper(jaw_thickness=0.08, jaw_depth=0.5, max_opening=2.6, clearance=0.05)
SHOWN_GRASPS = 6
MARKERS = {"1": ("o", "tab:blue"), "2a": ("^", "tab:orange"), "2s": ("s", "tab:purple")}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("out/figures"), help="output folder")


def run(args: argparse.Namespace) -> int:
    out: Path = output_dir(args.out, "--out")
    for name in SHAPES:
        contour = Contour.fit(getattr(shapes, name)(600))
        anti = antisymmetry_set(contour)
        sym = symmetry_set(contour)
        grasps = find_grasps(contour, GRIPPER, include_symmetric=True)
        for kind, draw in (
            ("image_sets", _image_sets),
            ("cspace", draw_cspace_axes),
            ("boxes", _boxes),
            ("grasps", _grasps),
        ):
            fig = Figure(figsize=(7.6, 6.4), layout="constrained")
            draw(fig.add_subplot(), name, contour, anti, sym, grasps)
            path = out / f"{name}_{kind}.png"
            with staged(path) as tmp:
                fig.savefig(tmp, dpi=110)
            print(path)
    from symgrasp.tasks.affine_views import affine_views  # renders: only when drawn

    views = affine_views()
    fig = Figure(figsize=(12.0, 5.4), layout="constrained")
    _figure4(fig, views)
    path = out / "figure4_rendered.png"
    with staged(path) as tmp:
        fig.savefig(tmp, dpi=110)
    print(path)
    return 0


def _figure4(fig: Figure, views) -> None:
    """Both rendered views (an `AffineViews`) with their A and S midpoints; in view 2 also
    view 1's, carried over by the affine map, as in the paper's figure 4."""
    axes = fig.subplots(1, 2)
    for k, (ax, view) in enumerate(zip(axes, views.views, strict=True)):
        ax.imshow(view.image, alpha=0.45)
        curve = _curve(view.contour)
        ax.plot(curve[:, 0], curve[:, 1], color="0.2", lw=1.0)
        sets = [("S", view.sym.midpoints, "tab:red", 0.7, "-"),
                ("A", view.anti.midpoints, "k", 2.2, "-")]  # fmt: skip
        if k == 1:
            one = views.views[0]
            sets += [("view 1's S, mapped", [views.mapped(m) for m in one.sym.midpoints],
                      "tab:orange", 0.6, "--"),
                     ("view 1's A, mapped", [views.mapped(m) for m in one.anti.midpoints],
                      "tab:cyan", 0.9, "--")]  # fmt: skip
        for label, branches, colour, width, style in sets:
            for j, mid in enumerate(branches):
                ax.plot(mid[:, 0], mid[:, 1], color=colour, lw=width, ls=style,
                        label=label if j == 0 else None)  # fmt: skip
        lo, hi = curve.min(axis=0), curve.max(axis=0)
        margin = 0.08 * (hi - lo).max()
        ax.set_xlim(lo[0] - margin, hi[0] + margin)
        ax.set_ylim(hi[1] + margin, lo[1] - margin)  # image rows grow downwards
        ax.set_aspect("equal")
        ax.set_xlabel("u [px]")
        ax.set_ylabel("v [px]")
        ax.legend(loc="lower left", fontsize=7)
    axes[0].set_title("view 1 (rendered): straight down", fontsize=9)
    axes[1].set_title(
        f"view 2 (rendered): tilted {views.tilt_deg:.0f} deg; view 1 mapped by the affine fit\n"
        f"(outline residual {views.affine_residual:.2f} px)\n"
        f"discrepancy median / 95th pct: A {views.a_median:.2f} / {views.a_p95:.2f} px, "
        f"S {views.s_median:.2f} / {views.s_p95:.2f} px",
        fontsize=9,
    )


def _curve(contour: Contour) -> np.ndarray:
    _, points = contour.sample(600)
    return np.vstack([points, points[:1]])


def _torus_lines(ax, branches, period: float, **style) -> None:
    """Draw (s1, s2) polylines, broken where they wrap round the torus (one legend entry)."""
    for branch in branches:
        jumps = np.flatnonzero(np.abs(np.diff(branch, axis=0)).max(axis=1) > 0.5 * period) + 1
        for piece in np.split(branch, jumps):
            if len(piece) > 1:
                ax.plot(piece[:, 0], piece[:, 1], **style)
                style.pop("label", None)


def _image_sets(ax, name, contour, anti: AntiSymmetrySet, sym: SymmetrySet, grasps) -> None:
    curve = _curve(contour)
    ax.plot(curve[:, 0], curve[:, 1], color="0.2", lw=1.2)
    for k, centre in enumerate(sym.centres):  # figure 1: centres of the bitangent circles
        label = "S (circle centres)" if k == 0 else None
        ax.plot(centre[:, 0], centre[:, 1], color="tab:green", lw=0.5, ls=":", label=label)
    for k, mid in enumerate(sym.midpoints):
        label = "S (midpoints)" if k == 0 else None
        ax.plot(mid[:, 0], mid[:, 1], color="tab:red", lw=0.7, zorder=3, label=label)
    for k, mid in enumerate(anti.midpoints):  # dots too: an ellipse's A is a single point
        label = "A (midpoints)" if k == 0 else None
        ax.plot(mid[:, 0], mid[:, 1], color="k", lw=2.4, marker=".", ms=4, zorder=2, label=label)
    type1 = [g for g in grasps if g.kind == "1"]
    for g in type1:
        ax.plot(*np.c_[g.p1, g.p2], color="tab:blue", lw=0.8, ls="--", alpha=0.6, zorder=1)
    if type1:
        mids = np.array([g.midpoint for g in type1])
        ax.plot(mids[:, 0], mids[:, 1], "o", mfc="none", mec="tab:blue", ms=7, zorder=4,
                label="type 1 midpoints")  # fmt: skip
    ax.set_title(f"{name}: anti-symmetry (thick) and symmetry (thin) sets")
    lo, hi = curve.min(axis=0), curve.max(axis=0)
    margin = 0.05 * (hi - lo).max()
    ax.set_xlim(lo[0] - margin, hi[0] + margin)  # far-away circle centres are cut off
    ax.set_ylim(lo[1] - margin, hi[1] + margin)
    ax.set_aspect("equal")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)


def draw_cspace_axes(ax, name, contour, anti: AntiSymmetrySet, sym: SymmetrySet, grasps) -> None:
    length = contour.length
    _torus_lines(ax, sym.branches, length, color="0.6", lw=0.8, label="S")
    _torus_lines(ax, anti.branches_s, length, color="k", lw=1.6, label="A")
    for kind, (marker, colour) in MARKERS.items():
        chosen = [g for g in grasps if g.kind == kind]
        if chosen:
            s = np.array([(g.s1, g.s2) for g in chosen])
            s = np.vstack([s, s[:, ::-1]])  # both finger orders
            ax.plot(s[:, 0], s[:, 1], marker, color=colour, ms=6, ls="none", label=f"type {kind}")
    ax.set_xlim(0, length)
    ax.set_ylim(0, length)
    ax.set_aspect("equal")
    ax.set_xlabel("s1 (arc length)")
    ax.set_ylabel("s2 (arc length)")
    ax.set_title(f"{name}: C-space")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)


def _boxes(ax, name, contour, anti: AntiSymmetrySet, sym, grasps) -> None:
    edges = np.r_[anti.pieces_s[:, 0], contour.length]
    m = len(anti.pieces_s)
    for i in range(m):
        for j in range(m):
            x0, x1, y0, y1 = edges[i], edges[i + 1], edges[j], edges[j + 1]
            if anti.box_empty[i, j]:
                ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.85", lw=0))
            elif anti.box_has_arc[i, j]:
                ax.add_patch(
                    Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="tab:green", lw=0.8)
                )
    for e in edges:
        ax.axvline(e, color="0.6", lw=0.3)
        ax.axhline(e, color="0.6", lw=0.3)
    _torus_lines(ax, anti.branches_s, contour.length, color="k", lw=1.2)
    ax.add_patch(Rectangle((0, 0), 0, 0, color="0.85", label="emptied by the null test"))
    ax.add_patch(Rectangle((0, 0), 0, 0, fill=False, ec="tab:green", label="holds an arc of A"))
    ax.add_patch(Rectangle((0, 0), 0, 0, fill=False, ec="0.6", label="tested, no arc"))
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    empty = int(anti.box_empty.sum())
    ax.set_xlim(0, contour.length)
    ax.set_ylim(0, contour.length)
    ax.set_aspect("equal")
    ax.set_xlabel("s1 (arc length)")
    ax.set_ylabel("s2 (arc length)")
    ax.set_title(f"{name}: {m} x {m} sub-span boxes, {empty} emptied by the null test")


def _grasps(ax, name, contour, anti, sym, grasps: list[Grasp]) -> None:
    curve = _curve(contour)
    ax.fill(curve[:, 0], curve[:, 1], color="0.92")
    ax.plot(curve[:, 0], curve[:, 1], color="0.2", lw=1.2)
    accessible = [g for g in grasps if g.accessible]
    shown = accessible[: SHOWN_GRASPS - 2]
    shown += [g for g in grasps if not g.accessible][: SHOWN_GRASPS - len(shown)]
    for rank, g in enumerate(shown, start=1):
        colour = "tab:green" if g.accessible else "tab:red"
        style = "-" if g.accessible else ":"
        if g.kind == "2s":  # thin fingers: no pads
            for p in (g.p1, g.p2):
                ax.add_patch(Circle(p, 0.03, fc=colour, alpha=0.5))
        else:
            for pad in _pads(g, GRIPPER):
                ax.add_patch(Polygon(pad, closed=True, fc=colour, ec=colour, alpha=0.35, ls=style))
        ax.plot(*np.c_[g.p1, g.p2], color=colour, lw=1.0, ls=style)
        ax.plot(*np.c_[g.p1, g.p2], "o", color=colour, ms=3)
        ax.annotate(str(rank), g.midpoint, fontsize=8, ha="center", va="center")
    lines = [
        f"{rank}: type {g.kind}, mu >= {g.mu_required:.2f}"
        + (f", stability {g.stability:+.2f}" if g.stability is not None else "")
        + ("" if g.accessible else f"\n    {g.reason}")
        for rank, g in enumerate(shown, start=1)
    ]
    ax.text(0.01, 0.01, "\n".join(lines), transform=ax.transAxes, fontsize=6.5, va="bottom")
    ax.set_aspect("equal")
    ax.set_title(f"{name}: best accessible (green) and inaccessible (red) of {len(grasps)}")
    lo, hi = curve.min(axis=0), curve.max(axis=0)
    pad = 0.35 * (hi - lo).max()
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - 1.6 * pad, hi[1] + pad)


def _pads(g: Grasp, gripper: ParallelJawGripper) -> list[np.ndarray]:
    """Corners (4, 2) of both jaw pads at the contacts (faces perpendicular to the closing)."""
    axis = np.array([np.cos(g.angle), np.sin(g.angle)])
    across = np.array([-axis[1], axis[0]])
    half = 0.5 * gripper.jaw_depth
    pads = []
    for sign in (-1.0, 1.0):
        face = 0.5 * g.width * sign
        back = face + sign * gripper.jaw_thickness
        corners = [(face, -half), (back, -half), (back, half), (face, half)]
        pads.append(np.array([g.midpoint + x * axis + y * across for x, y in corners]))
    return pads
