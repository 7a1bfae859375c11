"""Figure 4 of the paper (symgrasp/tasks/affine_views.py, drawn by
scripts/commands/figures.py): the anti-symmetry set of a planar outline seen from two views
is carried onto the other view's by the affine map between them, the symmetry set is not."""

import numpy as np
import pytest

from symgrasp.planner import shapes
from symgrasp.planner.antisymmetry import antisymmetry_set
from symgrasp.planner.bspline import Contour
from symgrasp.planner.shapes import polyline_distance
from symgrasp.planner.symmetry import symmetry_set
from symgrasp.tasks.affine_views import affine_views, set_discrepancy


def test_an_exact_affine_map_carries_a_onto_a_and_not_s_onto_s():
    """The paper's claim in its exact form, no camera: the bell cookie cutter (150 px) and
    its image under a known shear-and-squash affine map. A of the mapped outline is view 1's
    A mapped: 0.07 px median, 0.19 px 95th percentile (nearest vertices of the midpoint
    polylines, not of the curves); S is not: 2.5 px median, 16 px 95th percentile."""
    outline = 150.0 * shapes.cookie_cutter_bell(600)
    affine = np.array([[1.0, 0.35, 12.0], [0.1, 0.7, -5.0]])
    mapped = np.c_[outline, np.ones(len(outline))] @ affine.T
    one, two = Contour.fit(outline), Contour.fit(mapped)
    a = set_discrepancy(antisymmetry_set(one).midpoints, antisymmetry_set(two).midpoints, affine)
    s = set_discrepancy(symmetry_set(one).midpoints, symmetry_set(two).midpoints, affine)
    assert np.median(a) < 0.1 and np.percentile(a, 95) < 0.3
    assert np.median(s) > 1.0 and np.percentile(s, 95) > 10 * np.percentile(a, 95)


def test_polyline_distance_against_a_square():
    """Distances from a unit square's outline, by hand: inside, outside, past a corner."""
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    points = np.array([[0.5, 0.2], [1.5, 0.5], [2.0, 2.0], [0.5, 0.0]])
    np.testing.assert_allclose(
        polyline_distance(points, square), [0.2, 0.5, np.sqrt(2.0), 0.0], atol=1e-12
    )


@pytest.mark.slow
def test_figure4_rendered_a_corresponds_under_the_affine_map_and_s_does_not():
    """The plate rendered from straight down and tilted 35 deg, 0.3 m away (about 3 s).

    The cameras are what was rendered: the exact top outline projected through each lies
    0.07 / 0.08 px (median) from the rendered silhouette, centroids 0.02 / 0.13 px apart.
    The affine fit between the views leaves 1.85 px RMS of perspective; view 1's A, mapped,
    lies 1.37 px (median) / 2.76 px (95th percentile) from view 2's; S 1.77 / 5.27 px: its
    95th percentile nearly twice A's."""
    views = affine_views()
    for view in views.views:
        assert view.boundary_error < 0.2 and view.centroid_offset < 0.2
    assert views.affine_residual == pytest.approx(1.85, abs=0.05)
    assert views.a_p95 < 3.0 and views.a_median < 1.5
    assert views.s_p95 > 5.0 and views.s_p95 > 1.8 * views.a_p95
    assert views.s_median > 1.2 * views.a_median
