"""Figure 4 of the paper (scripts/commands/figures.py): the anti-symmetry set of a planar
outline seen from two views is carried onto the other view's by the affine map between
them, the symmetry set is not."""

import numpy as np
import pytest

from scripts.commands.figures import affine_views


def test_figure4_a_corresponds_under_the_affine_map_and_s_does_not():
    """Cookie cutter, views 35 degrees apart: the affine fit between the projected outlines
    leaves 1.33 px RMS of perspective; view 1's A, mapped, lies within 1.6 px of view 2's
    (95th percentile, both ways), S only within 3.4 px or more: over twice A's."""
    views = affine_views()
    assert views.affine_residual == pytest.approx(1.33, abs=0.05)
    assert views.a_discrepancy < 1.6
    assert views.s_discrepancy > 3.4 and views.s_discrepancy > 2 * views.a_discrepancy


def test_figure4_affine_views_of_an_untilted_view_agree_exactly():
    """With no tilt both views are the same image: the map is the identity and both sets
    map onto themselves (discrepancy 0 to round-off): the measure itself is sound."""
    views = affine_views(tilt_deg=0.0, n=300)
    np.testing.assert_allclose(views.affine, [[1, 0, 0], [0, 1, 0]], atol=1e-9)
    assert views.affine_residual < 1e-9
    assert views.a_discrepancy < 1e-6 and views.s_discrepancy < 1e-6
