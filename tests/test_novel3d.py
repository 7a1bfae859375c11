"""The procedural 3-D solids: closed, seeded, non-convex by the recipe's hull fraction."""

import numpy as np
import pytest

from symgrasp.sim import novel3d
from symgrasp.sim.errors import SimError


@pytest.mark.parametrize("k", [0, pytest.param(7, marks=pytest.mark.slow), 1000])
def test_solid_is_closed_unit_sized_and_as_non_convex_as_its_recipe(k):
    spec = novel3d.novel3d_spec(k)
    mesh = novel3d.novel3d_mesh(spec)
    assert mesh.is_volume
    assert float(np.ptp(mesh.vertices, axis=0).max()) == pytest.approx(1.0)
    fraction = novel3d.hull_fraction(mesh)
    assert novel3d.HULL_FRACTION_MIN <= spec["hull_fraction"] <= novel3d.HULL_FRACTION_MAX
    # the bisection reaches the target, unless even the smallest core stays more convex
    smallest = novel3d.hull_fraction(novel3d._surface(spec, novel3d.CORE_MIN))
    assert fraction == pytest.approx(max(spec["hull_fraction"], smallest), abs=0.01)
    assert novel3d.novel3d_spec(k) == spec


def test_names():
    assert novel3d.is_novel3d("novel3d:12") and not novel3d.is_novel3d("novel:12")
    assert novel3d.novel3d_seed("novel3d:12") == 12
    with pytest.raises(SimError, match="novel3d:K"):
        novel3d.novel3d_seed("novel3d:x")
