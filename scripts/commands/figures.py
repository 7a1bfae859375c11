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

and figure 4, ``figure4_affine.png``: the bell cookie cutter (60 mm, on the table plane)
seen by two 640 x 480 wrist cameras 0.3 m away, one looking straight down, one tilted by
`TILT_DEG` (`affine_views`). Not rendered: the exact outline is projected through the two
`PinholeCamera`s (a rendered silhouette adds only its ~0.1 px boundary error, README
"Vision"). Each view's projected outline is fitted and its A and S midpoints computed; view
1's are mapped into view 2 by the least-squares affine map between the two outlines, and
their distance to view 2's sets is the discrepancy: small for A (an affine invariant, paper
section 3), large for S (not one).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle
from scipy.spatial import cKDTree

from planner import shapes
from planner.antisymmetry import AntiSymmetrySet, antisymmetry_set
from planner.bspline import Contour
from planner.camera import PinholeCamera, look_at
from planner.grasps import Grasp, find_grasps
from planner.gripper import ParallelJawGripper
from planner.symmetry import SymmetrySet, symmetry_set

SHAPES = ("egg", "ellipse", "smile", "gaussian_bell", "cookie_cutter_bell")
GRIPPER = ParallelJawGripper(jaw_thickness=0.08, jaw_depth=0.5, max_opening=2.6, clearance=0.05)
SHOWN_GRASPS = 6
MARKERS = {"1": ("o", "tab:blue"), "2a": ("^", "tab:orange"), "2s": ("s", "tab:purple")}
TILT_DEG = 35.0  # tilt of figure 4's second view about the table's x axis
VIEW_DISTANCE = 0.3  # [m] from the object, as the wrist camera's survey height
OBJECT_SIZE = 0.06  # [m] largest extent of figure 4's cookie cutter


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("out/figures"), help="output folder")


def run(args: argparse.Namespace) -> int:
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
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
            fig.savefig(path, dpi=110)
            print(path)
    views = affine_views()
    fig = Figure(figsize=(12.0, 5.4), layout="constrained")
    _figure4(fig, views)
    path = out / "figure4_affine.png"
    fig.savefig(path, dpi=110)
    print(path)
    return 0


@dataclass(frozen=True)
class AffineViews:
    """Figure 4's two views of the planar cookie cutter and the discrepancies measured.

    Attributes:
        contours: the fitted outline in each view [px].
        anti, sym: A and S of each view's contour.
        affine: the least-squares affine map view 1 -> view 2 [px], shape (2, 3).
        affine_residual: RMS distance of the affinely mapped outline points from view 2's
            (the perspective the affine map leaves out) [px].
        a_discrepancy, s_discrepancy: 95th percentile of the distance [px] from view 1's
            A (S) midpoints, mapped into view 2, to the nearest of view 2's, and back (view
            2's mapped by the inverse), over both directions.
    """

    contours: tuple[Contour, Contour]
    anti: tuple[AntiSymmetrySet, AntiSymmetrySet]
    sym: tuple[SymmetrySet, SymmetrySet]
    affine: np.ndarray
    affine_residual: float
    a_discrepancy: float
    s_discrepancy: float


def affine_views(tilt_deg: float = TILT_DEG, n: int = 600) -> AffineViews:
    """Figure 4 measured (module doc): two views of the cookie cutter differing by a tilt."""
    outline = shapes.cookie_cutter_bell(n)
    outline = OBJECT_SIZE * (outline - outline.mean(axis=0)) / np.ptp(outline, axis=0).max()
    world = np.c_[outline, np.zeros(len(outline))]
    tilt = np.radians(tilt_deg)
    eyes = (
        [0.0, 0.0, VIEW_DISTANCE],
        [0.0, -VIEW_DISTANCE * np.sin(tilt), VIEW_DISTANCE * np.cos(tilt)],
    )
    pixels = []
    for eye in eyes:
        camera = PinholeCamera.from_fovy(640, 480, 40.0, look_at(eye, [0.0, 0.0, 0.0]))
        pixels.append(camera.project(world))
    contours = tuple(Contour.fit(uv) for uv in pixels)
    anti = tuple(antisymmetry_set(c) for c in contours)
    sym = tuple(symmetry_set(c) for c in contours)
    design = np.c_[pixels[0], np.ones(len(outline))]
    affine = np.linalg.lstsq(design, pixels[1], rcond=None)[0].T  # (2, 3)
    residual = float(np.sqrt(np.mean(np.sum((design @ affine.T - pixels[1]) ** 2, axis=1))))
    inverse = np.linalg.inv(np.r_[affine, [[0.0, 0.0, 1.0]]])[:2]

    def discrepancy(sets: tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]) -> float:
        one, two = (np.vstack(s) for s in sets)
        forward = cKDTree(two).query(np.c_[one, np.ones(len(one))] @ affine.T)[0]
        backward = cKDTree(one).query(np.c_[two, np.ones(len(two))] @ inverse.T)[0]
        return float(np.percentile(np.r_[forward, backward], 95))

    return AffineViews(
        contours,
        anti,
        sym,
        affine,
        residual,
        discrepancy((anti[0].midpoints, anti[1].midpoints)),
        discrepancy((sym[0].midpoints, sym[1].midpoints)),
    )


def _figure4(fig: Figure, views: AffineViews) -> None:
    """View 1, view 2 with view 1's sets mapped into it, as in the paper's figure 4."""
    axes = fig.subplots(1, 2)
    affine = views.affine
    for k, ax in enumerate(axes):
        curve = _curve(views.contours[k])
        ax.plot(curve[:, 0], curve[:, 1], color="0.2", lw=1.2)
        for j, mid in enumerate(views.sym[k].midpoints):
            ax.plot(mid[:, 0], mid[:, 1], color="tab:red", lw=0.7,
                    label="S (midpoints)" if j == 0 else None)  # fmt: skip
        for j, mid in enumerate(views.anti[k].midpoints):
            ax.plot(mid[:, 0], mid[:, 1], color="k", lw=2.2,
                    label="A (midpoints)" if j == 0 else None)  # fmt: skip
        if k == 1:  # view 1's sets carried over by the affine map
            for j, mid in enumerate(views.anti[0].midpoints):
                mapped = np.c_[mid, np.ones(len(mid))] @ affine.T
                ax.plot(mapped[:, 0], mapped[:, 1], color="tab:cyan", lw=0.9, ls="--",
                        label="view 1's A, mapped" if j == 0 else None)  # fmt: skip
            for j, mid in enumerate(views.sym[0].midpoints):
                mapped = np.c_[mid, np.ones(len(mid))] @ affine.T
                ax.plot(mapped[:, 0], mapped[:, 1], color="tab:orange", lw=0.6, ls="--",
                        label="view 1's S, mapped" if j == 0 else None)  # fmt: skip
        lo, hi = curve.min(axis=0), curve.max(axis=0)
        margin = 0.08 * (hi - lo).max()
        ax.set_xlim(lo[0] - margin, hi[0] + margin)
        ax.set_ylim(hi[1] + margin, lo[1] - margin)  # image rows grow downwards
        ax.set_aspect("equal")
        ax.set_xlabel("u [px]")
        ax.set_ylabel("v [px]")
        ax.legend(loc="lower left", fontsize=7)
    axes[0].set_title("view 1: straight down")
    axes[1].set_title(
        f"view 2: tilted {TILT_DEG:.0f} deg; view 1 mapped by the affine fit "
        f"(outline residual {views.affine_residual:.2f} px)\n"
        f"discrepancy (95th percentile): A {views.a_discrepancy:.2f} px, "
        f"S {views.s_discrepancy:.2f} px",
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
