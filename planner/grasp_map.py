"""The grasp map G, friction function F and validity of two-finger grasps (paper section 5).

For contacts at arc lengths s1, s2 on a counter-clockwise contour r(s) with unit tangent t
and inward normal n = (-t2, t1), let R = r(s1) - r(s2), R = |R| and R_hat = R / R. The
friction angles a1, a2 between the grasp line and the normals follow equations (3)-(4),
with "similarly for a2" read as the same formulas seen from the second finger (the chord
then points from r(s2) to r(s1), i.e. along -R_hat):

    sin a1 =  t(s1) . R_hat        cos a1 = -n(s1) . R_hat
    sin a2 = -t(s2) . R_hat        cos a2 =  n(s2) . R_hat

With this reading G_i = dR/ds_i = sin a_i (equation 9) holds exactly, and cos a_i > 0 means
the inward normal at finger i points at the other finger (a compressive grasp when both are
positive, expansive when both are negative, equation 6). In angles: with phi the direction
of R_hat and theta_i the direction of t(s_i), a1 = pi/2 - theta1 + phi and
a2 = -pi/2 - theta2 + phi, so A (tan a1 = tan a2) is "parallel tangents" and the valid part
of S (a1 = -a2) is "equal and opposite angles to the chord" (figure 2).

The Jacobian of G is the Hessian of the distance R (symmetric):

    dG/ds = [[c1 (c1 / R - kappa1),  c1 c2 / R          ],
             [c1 c2 / R,             c2 (c2 / R - kappa2)]],   c_i = cos a_i.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symgrasp.planner.bspline import Contour


@dataclass(frozen=True)
class CurveFrames:
    """Position, unit tangent, signed curvature and speed at contour parameters u.

    Attributes:
        u: parameters, array of shape S.
        point: r(u), array of shape S + (2,) [units].
        tangent: unit tangent t = dr/ds, array of shape S + (2,).
        curvature: signed curvature kappa (> 0 convex), array of shape S [1/units].
        speed: |dr/du| = ds/du, array of shape S [units].
    """

    u: np.ndarray
    point: np.ndarray
    tangent: np.ndarray
    curvature: np.ndarray
    speed: np.ndarray

    @property
    def normal(self) -> np.ndarray:
        """Inward unit normal n = (-t2, t1), array of shape S + (2,)."""
        return np.stack([-self.tangent[..., 1], self.tangent[..., 0]], axis=-1)


def curve_frames(contour: Contour, u: np.ndarray) -> CurveFrames:
    """Evaluate `CurveFrames` at parameters ``u`` (any shape) from the spline polynomials."""
    u = np.mod(np.asarray(u, dtype=float), contour.n_spans)
    d1 = contour.derivative(u, 1)
    d2 = contour.derivative(u, 2)
    speed = np.linalg.norm(d1, axis=-1)
    cross = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
    return CurveFrames(
        u=u,
        point=contour.position(u),
        tangent=d1 / speed[..., None],
        curvature=cross / speed**3,
        speed=speed,
    )


@dataclass(frozen=True)
class GraspGeometry:
    """Friction angles and the grasp map for finger pairs (vectorised over a shape S).

    Attributes:
        p1, p2: finger positions r(s1), r(s2), arrays of shape S + (2,) [units].
        distance: R = |r(s1) - r(s2)|, array of shape S [units].
        r_hat: unit chord R_hat = (r(s1) - r(s2)) / R, array of shape S + (2,).
        sin_a1, sin_a2, cos_a1, cos_a2: sines and cosines of the friction angles, shape S.
        kappa1, kappa2: signed curvatures at the fingers, shape S [1/units].
    """

    p1: np.ndarray
    p2: np.ndarray
    distance: np.ndarray
    r_hat: np.ndarray
    sin_a1: np.ndarray
    sin_a2: np.ndarray
    cos_a1: np.ndarray
    cos_a2: np.ndarray
    kappa1: np.ndarray
    kappa2: np.ndarray

    @classmethod
    def from_frames(cls, f1: CurveFrames, f2: CurveFrames) -> GraspGeometry:
        """Geometry of the finger pairs (f1[k], f2[k]); the frames broadcast together."""
        chord = f1.point - f2.point
        distance = np.linalg.norm(chord, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            r_hat = chord / distance[..., None]
        return cls(
            p1=f1.point,
            p2=f2.point,
            distance=distance,
            r_hat=r_hat,
            sin_a1=np.sum(f1.tangent * r_hat, axis=-1),
            sin_a2=-np.sum(f2.tangent * r_hat, axis=-1),
            cos_a1=-np.sum(f1.normal * r_hat, axis=-1),
            cos_a2=np.sum(f2.normal * r_hat, axis=-1),
            kappa1=f1.curvature,
            kappa2=f2.curvature,
        )

    @property
    def G(self) -> np.ndarray:
        """Grasp map G = (dR/ds1, dR/ds2) = (sin a1, sin a2), array of shape S + (2,)."""
        return np.stack([self.sin_a1, self.sin_a2], axis=-1)

    @property
    def friction(self) -> np.ndarray:
        """Friction function F = max(|G1|, |G2|) (equation 10), shape S."""
        return np.maximum(np.abs(self.sin_a1), np.abs(self.sin_a2))

    @property
    def valid(self) -> np.ndarray:
        """Validity cos a1 cos a2 > 0 (equation 6) and distinct fingers, bool array, shape S."""
        return (self.cos_a1 * self.cos_a2 > 0) & (self.distance > 0)

    @property
    def compressive(self) -> np.ndarray:
        """Both inward normals point at the other finger (cos a1, cos a2 > 0), shape S."""
        return (self.cos_a1 > 0) & (self.cos_a2 > 0)

    @property
    def expansive(self) -> np.ndarray:
        """Both inward normals point away from the other finger (cos a1, cos a2 < 0)."""
        return (self.cos_a1 < 0) & (self.cos_a2 < 0)

    @property
    def mu_required(self) -> np.ndarray:
        """Least friction coefficient for equilibrium, tan(asin F) = max |tan a_i|, shape S.

        Infinite where F = 1 (a finger slides along the chord); meaningful where `valid`.
        """
        return mu_from_friction(self.friction)

    @property
    def jacobian(self) -> np.ndarray:
        """dG/ds (the Hessian of R), array of shape S + (2, 2) [1/units]."""
        c1, c2, distance = self.cos_a1, self.cos_a2, self.distance
        off = c1 * c2 / distance
        return np.stack(
            [
                np.stack([c1 * (c1 / distance - self.kappa1), off], axis=-1),
                np.stack([off, c2 * (c2 / distance - self.kappa2)], axis=-1),
            ],
            axis=-2,
        )


def mu_from_friction(friction: np.ndarray) -> np.ndarray:
    """Friction coefficient tan(asin F) for friction-function values F in [0, 1]."""
    f = np.clip(np.asarray(friction, dtype=float), 0.0, 1.0)
    with np.errstate(divide="ignore"):
        return f / np.sqrt(1.0 - f * f)


def frame_pair(contour: Contour, u: np.ndarray) -> tuple[CurveFrames, CurveFrames]:
    """Frames at the first and at the second contact of parameter pairs u (M, 2).

    One `curve_frames` evaluation for both contacts (the per-call cost dominates for the
    few dozen pairs of a plan); elementwise, so equal to two separate evaluations.
    """
    f = curve_frames(contour, np.asarray(u).T)
    first, second = (
        CurveFrames(
            u=f.u[k],
            point=f.point[k],
            tangent=f.tangent[k],
            curvature=f.curvature[k],
            speed=f.speed[k],
        )
        for k in (0, 1)
    )
    return first, second
