"""Conditions near the friction limit, drawn per trial: mass, grip force and mu.

A parallel-jaw grasp through the centre of mass on two vertical faces holds an object of
mass m with a squeeze F per pad when 2 mu F >= m g; the margin ratio 2 mu F / (m g) says
how much grip is left for the weight's moment about the grasp axis, the friction the
squeeze uses and the slope of the faces. `limit_conditions` draws, from a trial's seed and
the object's name (every planner of that trial sees the same draw), mu uniformly in
`MU_RANGE`, F in `GRIP_RANGE` and the ratio in the given range (`LIMIT_RATIO`: 1.3 to 2, a
good grasp holds and a poor one does not), and the mass that makes it so:

    m = 2 mu F / (ratio g).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symgrasp.tasks.record import adversity_seed

G = 9.81  # [m/s^2]
LIMIT_RATIO = (1.3, 2.0)  # 2 mu F / (m g) of the limit suite
MU_RANGE = (0.25, 0.5)
GRIP_RANGE = (8.0, 12.0)  # [N]
LIMIT_STREAM = 17  # third seed word of the draw (independent of the pose and mu draws)


@dataclass(frozen=True)
class LimitConditions:
    """One trial's draw: mass [kg], grip force per pad [N], mu, and their ratio
    2 mu F / (m g)."""

    mass: float
    grip_force: float
    mu: float
    ratio: float


def limit_conditions(
    trial_seed: int, object_name: str, ratio_range: tuple[float, float] = LIMIT_RATIO
) -> LimitConditions:
    """The draw of one object's trial (module doc); values rounded to 4 significant
    places as they go into the records, the ratio recomputed from them."""
    low, high = ratio_range
    if not 0 < low <= high:
        raise ValueError(f"the limit ratio needs 0 < low <= high, got {low}:{high}")
    rng = np.random.default_rng([adversity_seed(trial_seed, object_name), LIMIT_STREAM])
    mu = round(float(rng.uniform(*MU_RANGE)), 4)
    grip = round(float(rng.uniform(*GRIP_RANGE)), 3)
    ratio = float(rng.uniform(low, high))
    mass = round(2.0 * mu * grip / (ratio * G), 4)
    return LimitConditions(mass, grip, mu, 2.0 * mu * grip / (mass * G))
