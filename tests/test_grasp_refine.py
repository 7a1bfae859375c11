"""Newton refinement of grasp seeds (planner.grasp_refine), against the ellipse's axes."""

import numpy as np

from planner import shapes
from planner.bspline import Contour
from planner.grasp_refine import refine_type1, refine_type2
from planner.periodic import periodic_gap


def test_a_singular_seed_is_dropped_and_the_others_still_converge():
    """A seed with both fingers at one point has no chord (G is NaN): its Newton step is
    NaN. It is dropped (it once raised IndexError at the next evaluation); the seed near
    the major axis converges to its ends, u = 0 and L / 2 (the fit of an even number of
    spans to a centred ellipse is symmetric)."""
    contour = Contour.fit(shapes.ellipse(400, 1.0, 0.6), n_spans=40)
    seeds = np.array([[3.0, 3.0], [0.1, 20.2]])
    refined = refine_type1(contour, seeds)
    assert refined.shape == (1, 2)
    assert periodic_gap(refined[0], [0.0, 20.0], 40).max() < 1e-6
    np.testing.assert_allclose(np.abs(contour.position(refined[0])), [[1, 0], [1, 0]], atol=1e-4)
    # the ellipse has no type 2 minima on A: F falls to 0 at the axes
    assert refine_type2(contour, seeds, "2a").shape == (0, 2)
