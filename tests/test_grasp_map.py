"""Grasp map: sign conventions against finite differences of the distance, analytic cases."""

import numpy as np
import pytest

from symgrasp.planner import shapes
from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasp_map import mu_from_friction
from tests.grasp_support import grasp_geometry


@pytest.fixture(scope="module")
def egg() -> Contour:
    return Contour.fit(shapes.egg(400), n_spans=40)


def _pairs(contour: Contour, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    s1 = rng.uniform(0, contour.length, n)
    s2 = np.mod(s1 + rng.uniform(0.1, 0.9, n) * contour.length, contour.length)
    return s1, s2


def _distance(contour: Contour, s1: np.ndarray, s2: np.ndarray) -> np.ndarray:
    p1 = contour.position(contour.param(s1))
    p2 = contour.position(contour.param(s2))
    return np.linalg.norm(p1 - p2, axis=-1)


def test_grasp_map_is_the_gradient_of_the_distance(egg):
    """Equation (9): G_i = dR/ds_i = sin a_i, by central differences of R itself."""
    s1, s2 = _pairs(egg, 50, seed=0)
    geometry = grasp_geometry(egg, s1, s2)
    h = 1e-5
    d1 = (_distance(egg, s1 + h, s2) - _distance(egg, s1 - h, s2)) / (2 * h)
    d2 = (_distance(egg, s1, s2 + h) - _distance(egg, s1, s2 - h)) / (2 * h)
    np.testing.assert_allclose(geometry.sin_a1, d1, atol=1e-7)
    np.testing.assert_allclose(geometry.sin_a2, d2, atol=1e-7)
    np.testing.assert_allclose(geometry.sin_a1**2 + geometry.cos_a1**2, 1.0, atol=1e-12)


def test_jacobian_matches_finite_differences(egg):
    s1, s2 = _pairs(egg, 50, seed=1)
    jac = grasp_geometry(egg, s1, s2).jacobian
    h = 1e-5
    col1 = (grasp_geometry(egg, s1 + h, s2).G - grasp_geometry(egg, s1 - h, s2).G) / (2 * h)
    col2 = (grasp_geometry(egg, s1, s2 + h).G - grasp_geometry(egg, s1, s2 - h).G) / (2 * h)
    np.testing.assert_allclose(jac[..., :, 0], col1, atol=1e-6)
    np.testing.assert_allclose(jac[..., :, 1], col2, atol=1e-6)


def test_ellipse_axis_ends_are_compressive_and_frictionless():
    a, b = 1.0, 0.6
    contour = Contour.fit(shapes.ellipse(512, a, b), n_spans=64)
    u = np.linspace(0, contour.n_spans, 4000, endpoint=False)
    p = contour.position(u)
    s_right = contour.arclength(u[np.argmax(p[:, 0])])
    s_left = contour.arclength(u[np.argmin(p[:, 0])])
    g = grasp_geometry(contour, s_right, s_left)
    assert abs(g.distance - 2 * a) < 1e-4
    assert g.friction < 2e-3
    assert g.compressive and g.valid and not g.expansive


def _densify(vertices: np.ndarray, per_edge: int) -> np.ndarray:
    nxt = np.roll(vertices, -1, axis=0)
    t = np.arange(per_edge)[:, None, None] / per_edge
    return (vertices[None] + t * (nxt - vertices)[None]).transpose(1, 0, 2).reshape(-1, 2)


def test_u_notch_walls_are_expansive():
    """Across the U's notch the inward normals point into the walls, away from each other."""
    contour = Contour.fit(_densify(shapes.u_shape(), 40), n_spans=80)
    u = np.linspace(0, contour.n_spans, 4000, endpoint=False)
    p = contour.position(u)
    on_left = np.argmin(np.hypot(p[:, 0] + 0.35, p[:, 1] - 0.9))
    on_right = np.argmin(np.hypot(p[:, 0] - 0.35, p[:, 1] - 0.9))
    g = grasp_geometry(contour, contour.arclength(u[on_left]), contour.arclength(u[on_right]))
    assert g.expansive and g.valid and not g.compressive
    np.testing.assert_allclose([g.cos_a1, g.cos_a2], [-1.0, -1.0], atol=1e-3)
    # from the left wall of the notch to the outer right wall: normals disagree, invalid
    outer = np.argmin(np.hypot(p[:, 0] - 0.8, p[:, 1] - 0.9))
    g = grasp_geometry(contour, contour.arclength(u[on_left]), contour.arclength(u[outer]))
    assert not g.valid


def test_mu_from_friction_is_tan_asin():
    f = np.array([0.0, 0.3, 0.7, 1.0])
    np.testing.assert_allclose(mu_from_friction(f)[:3], np.tan(np.arcsin(f[:3])))
    assert np.isinf(mu_from_friction(f)[3])


def test_coincident_fingers_are_invalid(egg):
    g = grasp_geometry(egg, 1.0, 1.0)
    assert not g.valid
