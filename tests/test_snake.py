"""The imploding B-spline snake on synthetic images with known outlines."""

import numpy as np
import pytest

from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.snake import SnakeConfig, implode
from symgrasp.sim import synthetic as syn


def _mean_error(result, outline):
    """Mean distance of the locked snake to the outline, and of the outline to the snake."""
    _, points = result.contour.sample(400)
    return (
        syn.distance_to_outline(points, outline).mean(),
        syn.distance_to_outline(outline[::5], points).mean(),
    )


@pytest.mark.parametrize(("noise", "limit"), [(0.0, 1.0), (10.0, 2.0)], ids=["clean", "noise10"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_locks_onto_outline_from_the_periphery(noise, limit, seed):
    rng = np.random.default_rng(40 + seed)
    outline = syn.random_blob(rng)
    colour = tuple(rng.choice([rng.uniform(0, 60, 3), rng.uniform(190, 255, 3)]))
    image = syn.render([outline], [colour], syn.SceneStyle(noise_sigma=noise), seed=seed)
    result = implode(image)
    assert result.converged, result.reason
    assert result.reason == "locked"
    assert isinstance(result.contour, Contour)
    np.testing.assert_array_equal(result.contour.control_points, result.control_points)
    to_outline, to_snake = _mean_error(result, outline)
    assert to_outline < limit and to_snake < limit
    # In practice far better than the acceptance limit:
    assert to_outline < 0.3


def test_blurred_noisy_ellipse():
    outline = syn.ellipse_outline((250.0, 260.0), (140.0, 60.0), 0.7)
    image = syn.render([outline], [(40, 90, 200)], syn.SceneStyle(noise_sigma=10, blur_sigma=1.5))
    result = implode(image)
    assert result.converged
    assert max(_mean_error(result, outline)) < 1.0


def test_start_box_selects_one_object():
    left = syn.ellipse_outline((160.0, 240.0), (70.0, 50.0), 0.3)
    right = syn.blob_outline((470.0, 230.0), 80.0, [(3, 0.08, 0.0)])
    image = syn.render([left, right], [(220, 40, 40), (30, 30, 30)], syn.SceneStyle(noise_sigma=3))
    result = implode(image, box=(360.0, 120.0, 590.0, 340.0))
    assert result.converged
    assert max(_mean_error(result, right)) < 1.0


def test_nothing_to_lock_onto_collapses():
    image = syn.render([], [], syn.SceneStyle(noise_sigma=10.0))
    result = implode(image)
    assert not result.converged
    assert result.contour is None
    assert "nothing to lock onto" in result.reason


def test_two_objects_from_the_periphery_is_not_one_outline():
    outlines = [
        syn.ellipse_outline((200.0, 240.0), (90.0, 60.0), 0.0),
        syn.ellipse_outline((470.0, 240.0), (60.0, 40.0), 1.0),
    ]
    image = syn.render(outlines, [(40, 90, 210), (230, 230, 230)], syn.SceneStyle(noise_sigma=5))
    result = implode(image)
    assert not result.converged and result.contour is None
    assert "off the edges" in result.reason


def test_iteration_budget_is_reported():
    outline = syn.ellipse_outline((320.0, 240.0), (100.0, 70.0), 0.0)
    image = syn.render([outline], [(250, 250, 250)])
    result = implode(image, SnakeConfig(max_iterations=20))
    assert not result.converged
    assert result.iterations == 20
    assert "no convergence within 20 iterations" in result.reason


def test_bad_inputs():
    image = syn.render([], [])
    with pytest.raises(PlannerError, match="box"):
        implode(image, box=(100.0, 100.0, 101.0, 300.0))
    with pytest.raises(PlannerError, match="image"):
        implode(image.astype(float))
