"""The planners an episode can run, by name: the one list of them.

"symmetry" (the optimal grasps of `find_grasps` on the fast anti-symmetry set, ranked for
lifting by `planner.quality.rank_by_weight`: the grip each needs under the object's
weight), "paper" (the same grasps in the paper's ranking: type 1 by stability, then type 2
by mu_required), "brute" (the symmetry planner on the brute-force anti-symmetry set),
"pca" and "random" (`planner.baselines`). The symmetry planners execute only an
accessible grasp (or, when none is left, one bridging a concavity); the baselines execute
what they return, as a naive planner would.
"""

from __future__ import annotations

import numpy as np

from controllers.errors import ControlError
from controllers.failures import FailureKind
from controllers.state import GraspPlanner
from planner.antisymmetry_brute import antisymmetry_set_brute
from planner.baselines import pca_grasp, random_antipodal_grasp
from planner.grasps import Grasp, find_grasps
from planner.quality import rank_by_weight
from sim.errors import SimError

PLANNERS = ("symmetry", "paper", "brute", "pca", "random")


def check_planner(name: str) -> str:
    """`name` if it is one of `PLANNERS`; else SimError naming the choices."""
    if name not in PLANNERS:
        raise SimError(f"unknown planner {name!r}; choose from {', '.join(PLANNERS)}")
    return name


def first_executable(grasps: list[Grasp]) -> Grasp:
    """The best ranked grasp that can be executed (accessible, then bridging).

    Raises:
        ControlError: kind NO_ACCESSIBLE_GRASP, naming the best grasp's reason.
    """
    chosen = next((g for g in grasps if g.executable), None)
    if chosen is None:
        best = f"best (type {grasps[0].kind}): {grasps[0].reason}" if grasps else "none found"
        raise ControlError(best, FailureKind.NO_ACCESSIBLE_GRASP, candidates=len(grasps))
    return chosen


def make_planner(name: str, seed: int) -> GraspPlanner:
    """The grasp planner called `name` (one of `PLANNERS`); `seed` seeds "random"."""
    check_planner(name)
    if name == "symmetry":
        return lambda contour, gripper, mu: first_executable(
            rank_by_weight(contour, find_grasps(contour, gripper, mu), gripper, mu)
        )
    if name == "paper":
        return lambda contour, gripper, mu: first_executable(find_grasps(contour, gripper, mu))
    if name == "brute":
        return lambda contour, gripper, mu: first_executable(
            rank_by_weight(
                contour,
                find_grasps(contour, gripper, mu, antisymmetry=antisymmetry_set_brute),
                gripper,
                mu,
            )
        )
    if name == "pca":
        return lambda contour, gripper, mu: pca_grasp(contour, gripper)
    rng = np.random.default_rng([seed, 1])
    return lambda contour, gripper, mu: random_antipodal_grasp(contour, gripper, mu, rng)
