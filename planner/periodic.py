"""Periodic quantities: angles and positions on a closed curve, one definition each.

An angle is wrapped into [-pi, pi) [rad]; a difference of two positions on a closed curve
of period P (arc length s in [0, length) or spline parameter u in [0, L)) is the signed
shortest way round, in [-P / 2, P / 2).
"""

from __future__ import annotations

import numpy as np


def wrap_angle(angle):
    """Angles wrapped into [-pi, pi) [rad]; a float for a float, an array for an array."""
    wrapped = np.mod(np.asarray(angle, dtype=float) + np.pi, 2.0 * np.pi) - np.pi
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def periodic_difference(a, b, period: float):
    """Signed shortest difference a - b on a circle of circumference `period`.

    Args:
        a, b: positions (floats or arrays broadcasting together) [units of period].
        period: circumference, > 0.

    Returns:
        a - b wrapped into [-period / 2, period / 2); a float for floats.
    """
    d = np.mod(np.asarray(a, dtype=float) - b + 0.5 * period, period) - 0.5 * period
    return float(d) if np.ndim(d) == 0 else d


def periodic_gap(a, b, period: float):
    """Unsigned shortest distance between positions a and b on a circle: |difference|."""
    return np.abs(periodic_difference(a, b, period))
