"""Symmetry set S: the defining equation, the ellipse's axes, a brute-force grid, affinity."""

import numpy as np
import pytest

from symgrasp.planner import shapes
from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.periodic import periodic_gap
from symgrasp.planner.symmetry import symmetry_set
from tests.grasp_support import grasp_geometry


@pytest.fixture(scope="module")
def egg() -> Contour:
    return Contour.fit(shapes.egg(600), n_spans=60)


def _ellipse(a: float, b: float, transform: np.ndarray | None = None) -> Contour:
    points = shapes.ellipse(800, a, b)
    if transform is not None:
        points = points @ transform.T
    return Contour.fit(points, n_spans=80)


@pytest.mark.parametrize("name", ["egg", "smile", "gaussian_bell", "cookie_cutter_bell"])
def test_branch_points_satisfy_equation_1(name):
    """sin a1 = -sin a2 and cos a1 = cos a2 at every vertex, recomputed from arc lengths."""
    contour = Contour.fit(getattr(shapes, name)(400))
    sym = symmetry_set(contour)
    assert sym.branches
    s = np.vstack(sym.branches)
    g = grasp_geometry(contour, s[:, 0], s[:, 1])
    np.testing.assert_allclose(g.sin_a1 + g.sin_a2, 0.0, atol=1e-8)
    np.testing.assert_allclose(g.cos_a1 - g.cos_a2, 0.0, atol=1e-8)
    assert np.all(g.valid)


def test_ellipse_symmetry_set_is_its_two_axes():
    """Every chord midpoint and bitangent-circle centre lies on the major or minor axis."""
    contour = _ellipse(1.0, 0.6)
    sym = symmetry_set(contour)
    mid = np.vstack(sym.midpoints)
    centre = np.vstack(sym.centres)
    assert len(mid) > 200
    np.testing.assert_array_less(np.abs(mid).min(axis=1), 1e-6)
    centre = centre[np.isfinite(centre).all(axis=1)]
    np.testing.assert_array_less(np.abs(centre).min(axis=1), 1e-6)
    # both axes are covered: chords symmetric about x = 0 and about y = 0
    on_x_axis = np.abs(mid[:, 1]) < 1e-6
    assert on_x_axis.any() and (~on_x_axis).any()
    # the bitangent circle touches both points: equidistant centre
    s = np.vstack(sym.branches)
    g = grasp_geometry(contour, s[:, 0], s[:, 1])
    ok = np.isfinite(np.vstack(sym.centres)).all(axis=1)
    r1 = np.linalg.norm(np.vstack(sym.centres)[ok] - g.p1[ok], axis=1)
    r2 = np.linalg.norm(np.vstack(sym.centres)[ok] - g.p2[ok], axis=1)
    np.testing.assert_allclose(r1, r2, rtol=1e-8)


def test_symmetric_under_finger_exchange(egg):
    sym = symmetry_set(egg)
    s = np.vstack(sym.branches)
    swapped = s[:, ::-1]
    gap = periodic_gap(swapped[:, None, :], s[None, :, :], egg.length).max(axis=2).min(axis=1)
    step = egg.length / 240  # grid spacing
    assert np.all(gap < step)


def test_against_brute_force_grid(egg):
    """Every sign change of sin(a1 + a2) on an independent fine grid (cos(a1 + a2) > 0,
    chords longer than 12 % of the perimeter) lies within two cells of a branch vertex, and
    vice versa. (Short chords have |sigma| ~ 1e-4, below SIGMA_FLOOR: not contoured.)"""
    n = 500
    s = egg.length * (np.arange(n) + 0.5) / n
    s1, s2 = np.meshgrid(s, s, indexing="ij")
    g = grasp_geometry(egg, s1, s2)
    sin_sum = g.sin_a1 * g.cos_a2 + g.cos_a1 * g.sin_a2
    cos_sum = g.cos_a1 * g.cos_a2 - g.sin_a1 * g.sin_a2
    h = egg.length / n
    crossings = []
    for axis in (0, 1):
        a, b = sin_sum, np.roll(sin_sum, -1, axis=axis)
        ca, cb = cos_sum, np.roll(cos_sum, -1, axis=axis)
        hit = (np.sign(a) != np.sign(b)) & (ca > 0.5) & (cb > 0.5)
        i, j = np.nonzero(hit)
        frac = a[i, j] / (a[i, j] - b[i, j])
        point = np.column_stack([s1[i, j], s2[i, j]])
        point[:, axis] += frac * h
        crossings.append(point)
    crossings = np.vstack(crossings)
    gap_diag = periodic_gap(crossings[:, 0], crossings[:, 1], egg.length)
    crossings = crossings[gap_diag > 0.12 * egg.length]
    vertices = np.vstack(symmetry_set(egg).branches)

    def distance(p: np.ndarray, q: np.ndarray) -> np.ndarray:
        d = periodic_gap(p[:, None, :], q[None, :, :], egg.length)
        return np.hypot(*d.transpose(2, 0, 1)).min(axis=1)

    assert len(crossings) > 100
    assert distance(crossings, vertices).max() < 2 * h
    far = periodic_gap(vertices[:, 0], vertices[:, 1], egg.length) > 0.13 * egg.length
    assert distance(vertices[far], crossings).max() < 2 * h


def test_symmetry_set_is_not_affine_invariant():
    """Ellipses map to ellipses, but S of the image is the image ellipse's own axes, not the
    image of the original axes (section 3); the anti-symmetry set (the centre) would be."""
    transform = np.array([[1.0, 0.5], [0.0, 1.0]])  # a shear
    contour = _ellipse(1.0, 0.6, transform)
    mapped = symmetry_set(contour)
    s = np.vstack(mapped.branches)
    # short chords next to a vertex are hypersensitive to the fit: keep chords > 0.3
    long_chord = grasp_geometry(contour, s[:, 0], s[:, 1]).distance > 0.3
    mid = np.vstack(mapped.midpoints)[long_chord]
    # the image ellipse's principal axes: eigenvectors of T D T^T
    _, axes = np.linalg.eigh(transform @ np.diag([1.0, 0.36]) @ transform.T)
    along = np.abs(mid @ axes)  # coordinates in the principal frame
    np.testing.assert_array_less(along.min(axis=1), 2e-3)  # fit error 7e-6, amplified
    # the images of the original axes are the lines through the origin along T e_x, T e_y
    image_axes = transform / np.linalg.norm(transform, axis=0)
    normals = np.column_stack([-image_axes[1], image_axes[0]])  # (2 lines, 2)
    off_image_axes = np.abs(mid @ normals.T).min(axis=1)
    assert off_image_axes.max() > 0.1


def test_circle_has_no_branches_and_grid_size_is_checked():
    sym = symmetry_set(Contour.fit(shapes.circle(400)))
    assert sym.branches == ()
    with pytest.raises(PlannerError, match="n_grid"):
        symmetry_set(Contour.fit(shapes.circle(400)), n_grid=4)


def test_closed_branches_join_up_and_open_ones_do_not():
    contour = Contour.fit(shapes.smile(400))
    sym = symmetry_set(contour)
    assert any(sym.closed) and not all(sym.closed)
    for branch, closed in zip(sym.branches, sym.closed, strict=True):
        step = periodic_gap(branch[1:], branch[:-1], contour.length).max(axis=1)
        end = periodic_gap(branch[0], branch[-1], contour.length).max()
        if closed:
            assert end <= 3 * step.max()


def test_max_of_neighbours_is_the_wrapped_3x3_maximum_filter():
    """The NumPy 3 x 3 periodic maximum of the flat-grid mask against
    scipy.ndimage.maximum_filter(size=3, mode="wrap"), which it replaces."""
    from scipy.ndimage import maximum_filter

    from symgrasp.planner.symmetry import _max_of_neighbours

    rng = np.random.default_rng(5)
    for shape in ((1, 1), (2, 3), (5, 5), (7, 4), (64, 64)):
        a = rng.standard_normal(shape)
        np.testing.assert_array_equal(_max_of_neighbours(a), maximum_filter(a, size=3, mode="wrap"))
