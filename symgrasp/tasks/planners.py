"""The planners an episode can run, by name: the one list of them, and plug-ins.

Built-in: "symmetry" (the optimal grasps of `find_grasps` on the fast anti-symmetry set,
ranked for lifting by `symgrasp.planner.quality.rank_by_weight`: the grip each needs under the
object's weight), "paper" (the same grasps in the paper's ranking: type 1 by stability,
then type 2 by mu_required), "brute" (the symmetry planner on the brute-force
anti-symmetry set), "pca" and "random" (`symgrasp.planner.baselines`). The symmetry planners
execute only an accessible grasp (or, when none is left, one bridging a concavity); the
baselines execute what they return, as a naive planner would. `protocol_planner` gives
each as an image-level `symgrasp.planner.protocol.Planner`.

Plug-ins: a name ``module:attr`` (``module:Class``, ``module:function``, dots allowed in
both parts) is a planner a user wrote, imported by `importlib` from ``sys.path`` and the
current directory (as ``python -m`` would), resolved again wherever an episode runs (the
evaluation's spawned workers get the name, a string). A planner another installed
distribution declares in the entry-point group `ENTRY_POINT_GROUP` is a plain name::

    [project.entry-points."symgrasp.planners"]
    mine = "my_package.planning:MyPlanner"    # then: symgrasp episode --planner mine

The object a plug-in names is

- a `symgrasp.planner.protocol.Planner` (a class with ``plan(observation)``, or an instance): run
  on the episode's inspection view by `ViewPlanner`;
- a function of one argument: the same, ``function(observation)``;
- a contour-level `GraspPlanner` ``(contour, gripper, mu)`` (a function, or a class whose
  instances are called so), returning a `symgrasp.planner.grasps.Grasp`, a `PlanarGrasp` or None.

A class is instantiated once per episode, with ``seed=`` (the episode's seed) when its
constructor takes that keyword. A name that does not resolve, or an object that is none
of these, is a one-line `SimError`; an exception the planner raises while planning is the
episode's planning failure (`PlannerError`), never a traceback.
"""

from __future__ import annotations

import numpy as np

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import FailureKind
from symgrasp.controllers.state import GraspPlanner
from symgrasp.planner.a_samples import sampled_a_grasps
from symgrasp.planner.antisymmetry_brute import antisymmetry_set_brute
from symgrasp.planner.baselines import pca_grasp, random_antipodal_grasp
from symgrasp.planner.bspline import Contour
from symgrasp.planner.fingers import ThinFingerGripper, find_finger_grasps
from symgrasp.planner.grasps import Grasp, default_antisymmetry, find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.lifting3d import Seen3D, rank_seen, seen_centre
from symgrasp.planner.protocol import (
    ContourPlanner,
    GraspRanking,
    Planner,
)
from symgrasp.planner.quality import MU_UNKNOWN, rank_by_weight
from symgrasp.planner.support_grasps import support_grasps
from symgrasp.sim.errors import SimError
from symgrasp.tasks.plugins import (
    PLUGIN_SYNTAX,
    ContourPlugin,
    ViewPlanner,
    entry_point_planners,
    instantiate,
    plugin_kind,
    resolve,
)

PLANNERS = ("symmetry", "paper", "brute", "pca", "random")


SELECTIVE = ("symmetry", "paper", "brute")  # execute only an executable grasp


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


def ranking(name: str, seed: int, seen: Seen3D | None = None) -> GraspRanking:
    """The built-in planner `name`'s grasps on a contour, best first (mu None: unknown).

    Args:
        name: one of `PLANNERS`.
        seed: seeds "random" (its generator is drawn on by every call).
        seen: what the robot saw of the object in 3-D (`symgrasp.planner.lifting3d`), for
            the lifting rank of "symmetry" and "brute" (`for_lifting`); None: the outline.
    """
    if name not in PLANNERS:
        raise SimError(f"unknown built-in planner {name!r}; choose from {', '.join(PLANNERS)}")
    if name == "symmetry":
        return lambda contour, gripper, mu: for_lifting(
            contour, optimal_grasps(contour, gripper, mu), gripper, mu, seen
        )
    if name == "paper":
        return lambda contour, gripper, mu: optimal_grasps(contour, gripper, mu)
    if name == "brute":
        return lambda contour, gripper, mu: for_lifting(
            contour,
            optimal_grasps(contour, gripper, mu, antisymmetry=antisymmetry_set_brute),
            gripper,
            mu,
            seen,
        )
    if name == "pca":
        return lambda contour, gripper, mu: _listed(pca_grasp(contour, gripper))
    rng = np.random.default_rng([seed, 1])
    return lambda contour, gripper, mu: _listed(
        random_antipodal_grasp(contour, gripper, MU_UNKNOWN if mu is None else mu, rng)
    )


def optimal_grasps(contour: Contour, gripper, mu: float | None, antisymmetry=None) -> list[Grasp]:
    """The optimal grasps for the gripper: `find_grasps` for flat pads (grasps on A),
    `symgrasp.planner.fingers.find_finger_grasps` for thin fingers (on A and S, type 2s
    included)."""
    if isinstance(gripper, ThinFingerGripper):
        return find_finger_grasps(contour, gripper, mu, antisymmetry)
    return find_grasps(contour, gripper, mu, antisymmetry=antisymmetry)


def for_lifting(
    contour: Contour,
    grasps: list[Grasp],
    gripper: ParallelJawGripper,
    mu: float | None,
    seen: Seen3D | None = None,
) -> list[Grasp]:
    """The symmetry planners' ranking for lifting.

    Seen in 3-D (``seen``): the optimal grasps, the executable ones sampled along A
    (`symgrasp.planner.a_samples.sampled_a_grasps`) and, for flat pads, the pads' grasps
    through and beside the perceived centre of mass
    (`symgrasp.planner.support_grasps`: on a lobed solid no optimal grasp passes near it)
    together, by `symgrasp.planner.lifting3d.rank_seen`.
    On the outline alone: the optimal grasps by `rank_by_weight`; when the jaws can take
    none of them, the sampled ones ranked the same way, then the rest.
    """
    if seen is not None:
        sampled = sampled_a_grasps(contour, default_antisymmetry(contour), gripper, mu)
        if isinstance(gripper, ParallelJawGripper):
            centre = seen_centre(contour, seen)
            sampled += support_grasps(contour, centre, gripper, MU_UNKNOWN if mu is None else mu)
        return rank_seen(contour, grasps + sampled, gripper, mu, seen)
    ranked = rank_by_weight(contour, grasps, gripper, mu)
    if any(g.executable for g in ranked):
        return ranked
    sampled = sampled_a_grasps(contour, default_antisymmetry(contour), gripper, mu)
    return rank_by_weight(contour, sampled, gripper, mu) + ranked


class SeeingPlanner:
    """A built-in symmetry planner as an episode runs it: the first executable grasp of
    its ranking, which uses what the robot saw of the object in 3-D when the episode
    shows it that first (`see`).

    Args:
        name: one of `SELECTIVE`.
        seed: the episode's seed.
    """

    def __init__(self, name: str, seed: int):
        self.name, self.seed = name, seed
        self.seen: Seen3D | None = None

    def see(self, seen: Seen3D | None) -> None:
        """What the robot saw in 3-D, for the next plan (None: the outline alone)."""
        self.seen = seen

    def __call__(self, contour: Contour, gripper, mu: float | None) -> Grasp:
        return first_executable(ranking(self.name, self.seed, self.seen)(contour, gripper, mu))


def _listed(grasp: Grasp | None) -> list[Grasp]:
    return [] if grasp is None else [grasp]


def protocol_planner(name: str, seed: int = 0) -> Planner:
    """The built-in planner `name` as an image-level `symgrasp.planner.protocol.Planner`.

    Its grasps on the observation's world contour (`symgrasp.planner.protocol.ContourPlanner`),
    best first; the symmetry planners list only the executable ones.
    """
    rank = ranking(name, seed)
    if name in SELECTIVE:
        return ContourPlanner(
            lambda contour, gripper, mu: [g for g in rank(contour, gripper, mu) if g.executable],
            name,
        )
    return ContourPlanner(rank, name)


def installed_planners() -> dict[str, str]:
    """name -> ``module:attr`` of every planner the installed distributions declare in the
    entry-point group `ENTRY_POINT_GROUP` (a built-in's name is never shadowed)."""
    return {n: v for n, v in entry_point_planners().items() if n not in PLANNERS}


def plugin_target(name: str) -> str | None:
    """The ``module:attr`` a plug-in name stands for: the name itself when it has a colon,
    an installed planner's entry point, or None when it names nothing."""
    return name if ":" in name else installed_planners().get(name)


def _unknown(name: str) -> SimError:
    installed = sorted(installed_planners())
    choices = ", ".join([*PLANNERS, *installed])
    return SimError(
        f"unknown planner {name!r}; choose from {choices}, or give {PLUGIN_SYNTAX} of your own"
    )


def _plugin(spec: str) -> tuple[object, str]:
    """The plug-in a name (``module:attr`` or an installed planner's name) refers to and
    its `plugin_kind`; SimError if it is no planner."""
    target = plugin_target(spec)
    if target is None:
        raise _unknown(spec)
    obj = resolve(target)
    kind = plugin_kind(obj)
    if not kind:
        name = getattr(obj, "__qualname__", None)
        what = name if isinstance(name, str) else f"the {type(obj).__name__} {obj!r:.40}"
        raise SimError(
            f"planner {spec!r}: {what} is not a planner (need a plan(observation) method, "
            "or a callable of (observation) or of (contour, gripper, mu))"
        )
    return obj, kind


def check_planner(name: str) -> str:
    """`name` if it names a planner (one of `PLANNERS`, or a plug-in that resolves to one).

    Raises:
        SimError: one line naming the choices, or what is wrong with the plug-in.
    """
    if name in PLANNERS:
        return name
    _plugin(name)
    return name


def make_planner(name: str, seed: int, isolate: bool = False) -> GraspPlanner:
    """The contour-level planner an episode runs for `name` (module doc).

    Args:
        name: one of `PLANNERS`, or a plug-in ``module:attr``.
        seed: the episode's seed: seeds "random", and a plug-in class taking ``seed=``.
        isolate: run a plug-in in its own process (`symgrasp.tasks.plugin_process`): one
            that exits or crashes its process is then the episode's planning failure
            too (in-process, an exception or ``sys.exit`` is); built-ins run here.

    Returns:
        The `GraspPlanner`; for an image-level plug-in a `ViewPlanner`, to be shown the
        inspection view before it plans.

    Raises:
        SimError: an unknown name, or a plug-in that does not resolve to a planner.
    """
    if name in PLANNERS:
        if name in SELECTIVE:
            return SeeingPlanner(name, seed)
        rank = ranking(name, seed)
        return lambda contour, gripper, mu: next(iter(rank(contour, gripper, mu)), None)
    obj, kind = _plugin(name)
    if isolate:
        from symgrasp.tasks.plugin_process import IsolatedPlugin

        made = obj
        obj = IsolatedPlugin(
            (lambda: instantiate(made, seed, name)) if isinstance(made, type) else (lambda: made),
            name,
        )
    elif isinstance(obj, type):
        obj = instantiate(obj, seed, name)
    if kind == "contour":
        return ContourPlugin(obj, name)
    return ViewPlanner(obj, name)


def add_planner_option(parser) -> None:
    """The ``--planner NAME`` option of the one-episode commands (episode, video)."""
    parser.add_argument(
        "--planner",
        default="symmetry",
        metavar="NAME",
        help=f"{', '.join([*PLANNERS, *installed_planners()])} (default symmetry), or "
        f"{PLUGIN_SYNTAX} of your own",
    )
