"""Cluttered layouts (symgrasp.sim.layout): deterministic, touching pairs touching before and after
settling, nothing interpenetrating, everything in the region."""

import numpy as np
import pytest

from symgrasp.sim.errors import SimError
from symgrasp.sim.layout import CLEARANCE, TOUCH_GAP, layout_scene, pair_distance, touching_pairs
from symgrasp.sim.objects import load_object
from symgrasp.sim.workspace import Workspace

REGION = Workspace(x_min=0.425, x_max=0.595, y_min=-0.12, y_max=0.12)
NAMES = ["circle", "box", "star", "l_shape", "novel:3"]


def _objects():
    return [load_object(name, size=0.05) for name in NAMES]


@pytest.fixture(scope="module")
def layout():
    return layout_scene(_objects(), seed=4, touching=1.0, region=REGION)


def test_same_seed_same_layout(layout):
    again = layout_scene(_objects(), seed=4, touching=1.0, region=REGION)
    assert np.array_equal(again.scene.initial_poses, layout.scene.initial_poses)
    assert again.touching == layout.touching
    other = layout_scene(_objects(), seed=5, touching=1.0, region=REGION)
    assert not np.allclose(other.scene.initial_poses[:, :2], layout.scene.initial_poses[:, :2])


def test_pairs_touch_and_nothing_interpenetrates(layout):
    scene, n = layout.scene, len(NAMES)
    assert len(layout.touching) == n - 1  # touching=1: every later object touches one
    for j in range(n):
        for k in range(j + 1, n):
            d = pair_distance(scene, j, k)
            if (j, k) in layout.touching:
                assert d == pytest.approx(TOUCH_GAP, abs=1e-4)
            else:
                assert d >= CLEARANCE - 1e-6
    xy = scene.initial_poses[:, :2]
    assert np.all(xy[:, 0] > REGION.x_min) and np.all(xy[:, 0] < REGION.x_max)
    assert np.all(xy[:, 1] > REGION.y_min) and np.all(xy[:, 1] < REGION.y_max)


def test_touching_pairs_still_touch_after_settling(layout):
    scene = layout.scene
    report = scene.settle()
    assert report.ok
    for j, k in layout.touching:
        assert -1e-3 < pair_distance(scene, j, k) < 1e-3
    assert set(layout.touching) <= set(touching_pairs(scene))
    scene.reset()


def test_no_touching_keeps_every_pair_apart():
    layout = layout_scene(_objects()[:3], seed=1, touching=0.0, region=REGION)
    assert layout.touching == ()
    assert touching_pairs(layout.scene, within=CLEARANCE - 1e-6) == ()


def test_bad_requests_are_one_line_errors():
    with pytest.raises(SimError, match="probability"):
        layout_scene(_objects()[:1], seed=0, touching=1.5)
    tiny = Workspace(x_min=0.5, x_max=0.52, y_min=0.0, y_max=0.02)
    with pytest.raises(SimError, match="cannot lay out"):
        layout_scene(_objects()[:1], seed=0, region=tiny)
