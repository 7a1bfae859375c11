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

import importlib
import importlib.metadata
import inspect
import os
import sys
from collections.abc import Callable, Sequence

import numpy as np

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import FailureKind
from symgrasp.controllers.state import GraspPlanner
from symgrasp.planner.a_samples import sampled_a_grasps
from symgrasp.planner.antisymmetry_brute import antisymmetry_set_brute
from symgrasp.planner.baselines import pca_grasp, random_antipodal_grasp
from symgrasp.planner.bspline import Contour
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.errors import PlannerError, SymgraspError
from symgrasp.planner.fingers import ThinFingerGripper, find_finger_grasps
from symgrasp.planner.grasps import Grasp, default_antisymmetry, find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.protocol import (
    ContourPlanner,
    GraspRanking,
    Observation,
    PlanarGrasp,
    Planner,
    grasp_on_contour,
)
from symgrasp.planner.quality import MU_UNKNOWN, rank_by_weight
from symgrasp.sim.errors import SimError

PLANNERS = ("symmetry", "paper", "brute", "pca", "random")
SELECTIVE = ("symmetry", "paper", "brute")  # execute only an executable grasp
PLUGIN_SYNTAX = "module:Class or module:function"
ENTRY_POINT_GROUP = "symgrasp.planners"  # installed plug-ins: name = "module:attr"


# ---------------------------------------------------------------------- built-in planners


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


def ranking(name: str, seed: int) -> GraspRanking:
    """The built-in planner `name`'s grasps on a contour, best first (mu None: unknown).

    Args:
        name: one of `PLANNERS`.
        seed: seeds "random" (its generator is drawn on by every call).
    """
    if name not in PLANNERS:
        raise SimError(f"unknown built-in planner {name!r}; choose from {', '.join(PLANNERS)}")
    if name == "symmetry":
        return lambda contour, gripper, mu: for_lifting(
            contour, optimal_grasps(contour, gripper, mu), gripper, mu
        )
    if name == "paper":
        return lambda contour, gripper, mu: optimal_grasps(contour, gripper, mu)
    if name == "brute":
        return lambda contour, gripper, mu: for_lifting(
            contour,
            optimal_grasps(contour, gripper, mu, antisymmetry=antisymmetry_set_brute),
            gripper,
            mu,
        )
    if name == "pca":
        return lambda contour, gripper, mu: _listed(pca_grasp(contour, gripper))
    rng = np.random.default_rng([seed, 1])
    return lambda contour, gripper, mu: _listed(
        random_antipodal_grasp(contour, gripper, MU_UNKNOWN if mu is None else mu, rng)
    )


def optimal_grasps(contour: Contour, gripper, mu: float | None, antisymmetry=None) -> list[Grasp]:
    """The optimal grasps for the gripper: `find_grasps` for flat pads (grasps on A),
    `symgrasp.planner.fingers.find_finger_grasps` for thin fingers (on A and S, type 2s included)."""
    if isinstance(gripper, ThinFingerGripper):
        return find_finger_grasps(contour, gripper, mu, antisymmetry)
    return find_grasps(contour, gripper, mu, antisymmetry=antisymmetry)


def for_lifting(
    contour: Contour, grasps: list[Grasp], gripper: ParallelJawGripper, mu: float | None
) -> list[Grasp]:
    """The symmetry planners' ranking: the optimal grasps by `rank_by_weight`; when the jaws
    can take none of them, the executable grasps sampled along A
    (`symgrasp.planner.a_samples.sampled_a_grasps`) ranked the same way, then the rest."""
    ranked = rank_by_weight(contour, grasps, gripper, mu)
    if any(g.executable for g in ranked):
        return ranked
    sampled = sampled_a_grasps(contour, default_antisymmetry(contour), gripper, mu)
    return rank_by_weight(contour, sampled, gripper, mu) + ranked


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


# ---------------------------------------------------------------------- adapters


def _first_line(err: BaseException) -> str:
    text = str(err).strip()
    name = type(err).__name__
    return f"{name}: {text.splitlines()[0]}" if text else name


class ViewPlanner:
    """An image-level planner run as the episode's contour-level `GraspPlanner`.

    The episode shows it the inspection view (`show`) before the plan phase calls it with
    the world contour; it builds the `Observation` (that view's RGB image and camera, the
    gripper, mu, the table height; depth None: the robot's camera is an RGB camera), asks
    the planner, and returns its first grasp as a `Grasp` on the world contour
    (`symgrasp.planner.protocol.grasp_on_contour`: the access verdict and mu_required the record
    reports). The grasp is executed as planned, accessible or not (the plug-in decides).

    Args:
        planner: a `Planner`, or a function of an `Observation` returning planar grasps.
        name: how errors name it (the planner's spec).
    """

    def __init__(self, planner: Planner | Callable[[Observation], Sequence[PlanarGrasp]], name=""):
        self.planner = planner
        self.name = name or repr(planner)
        self.view: tuple[np.ndarray, PinholeCamera, float] | None = None

    def show(self, image: np.ndarray, camera: PinholeCamera, table_height: float) -> None:
        """The view to plan on: RGB image (H, W, 3) uint8, its camera, the table's z [m]."""
        self.view = (image, camera, float(table_height))

    def observation(self, gripper: ParallelJawGripper, mu: float | None) -> Observation:
        """The observation of the view shown."""
        if self.view is None:
            raise PlannerError(f"planner {self.name}: no view shown to plan on")
        image, camera, table_height = self.view
        return Observation(image, camera, gripper, table_height, mu)

    def plan(self, observation: Observation) -> list[PlanarGrasp]:
        """The planner's grasps, checked: a list of `PlanarGrasp`.

        Raises:
            PlannerError: the planner raised, or returned something else.
        """
        plan = getattr(self.planner, "plan", self.planner)
        try:
            grasps = list(plan(observation))
        except SymgraspError:
            raise
        except Exception as err:  # a plug-in's bug is the episode's planning failure
            raise PlannerError(f"planner {self.name} raised {_first_line(err)}") from err
        bad = [type(g).__name__ for g in grasps if not isinstance(g, PlanarGrasp)]
        if bad:
            raise PlannerError(
                f"planner {self.name} returned {bad[0]} in its list, not a PlanarGrasp"
            )
        return grasps

    def __call__(
        self, contour: Contour, gripper: ParallelJawGripper, mu: float | None
    ) -> Grasp | None:
        grasps = self.plan(self.observation(gripper, mu))
        return grasp_on_contour(grasps[0], contour, gripper) if grasps else None


class ContourPlugin:
    """A user's contour-level planner, its answer checked (a `GraspPlanner`).

    Args:
        planner: ``(contour, gripper, mu) -> Grasp | PlanarGrasp | None``.
        name: how errors name it (the planner's spec).
    """

    def __init__(self, planner: Callable, name: str):
        self.planner = planner
        self.name = name

    def __call__(
        self, contour: Contour, gripper: ParallelJawGripper, mu: float | None
    ) -> Grasp | None:
        try:
            grasp = self.planner(contour, gripper, mu)
        except SymgraspError:
            raise
        except Exception as err:  # a plug-in's bug is the episode's planning failure
            raise PlannerError(f"planner {self.name} raised {_first_line(err)}") from err
        if isinstance(grasp, PlanarGrasp):
            return grasp_on_contour(grasp, contour, gripper)
        if grasp is None or isinstance(grasp, Grasp):
            return grasp
        raise PlannerError(
            f"planner {self.name} returned {type(grasp).__name__}, not a Grasp, a "
            "PlanarGrasp or None"
        )


# ---------------------------------------------------------------------- plug-ins by name


def installed_planners() -> dict[str, str]:
    """name -> ``module:attr`` of every planner the installed distributions declare in the
    entry-point group `ENTRY_POINT_GROUP` (a built-in's name is never shadowed)."""
    found = importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)
    return {ep.name: ep.value for ep in found if ep.name not in PLANNERS}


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


def resolve(spec: str) -> object:
    """The object a ``module:attr`` name refers to, its module imported.

    Raises:
        SimError: a malformed name, a module that is missing or fails to import, a missing
            attribute (one line each).
    """
    module_name, _, attr = spec.partition(":")
    module_name, attr = module_name.strip(), attr.strip()
    if not module_name or not attr:
        raise SimError(f"planner {spec!r}: expected {PLUGIN_SYNTAX}")
    if os.getcwd() not in sys.path:
        sys.path.append(os.getcwd())  # as `python -m` would, after the installed modules
    try:
        obj = importlib.import_module(module_name)
    except ModuleNotFoundError as err:
        if err.name and (module_name == err.name or module_name.startswith(err.name + ".")):
            raise SimError(f"planner {spec!r}: no module named {err.name!r}") from None
        raise SimError(
            f"planner {spec!r}: importing {module_name} raised {_first_line(err)}"
        ) from None
    except Exception as err:
        raise SimError(
            f"planner {spec!r}: importing {module_name} raised {_first_line(err)}"
        ) from None
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise SimError(f"planner {spec!r}: {obj.__name__} has no attribute {part!r}")
        obj = getattr(obj, part)
    return obj


def _takes(fn: Callable, n: int, bound: bool = False) -> bool:
    """Whether ``fn`` can be called with ``n`` positional arguments (after self if bound)."""
    try:
        inspect.signature(fn).bind(*([None] * (n + bound)))
    except (TypeError, ValueError):
        return False
    return True


def plugin_kind(obj: object) -> str:
    """How a plug-in plans: "planner" (``plan(observation)``), "observation" (a function of
    an observation) or "contour" (``(contour, gripper, mu)``); "" when it is no planner.

    A class is judged by its instances (not instantiated here).
    """
    if callable(getattr(obj, "plan", None)):
        return "planner"
    if isinstance(obj, type):
        call = next(
            (k.__dict__["__call__"] for k in obj.__mro__[:-1] if "__call__" in k.__dict__), None
        )
        if call is None:
            return ""
        fn, bound = call, True
    elif callable(obj):
        fn, bound = obj, False
    else:
        return ""
    if _takes(fn, 3, bound):
        return "contour"
    return "observation" if _takes(fn, 1, bound) else ""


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


def _instantiate(cls: type, seed: int, spec: str) -> object:
    try:
        takes_seed = "seed" in inspect.signature(cls).parameters
    except (TypeError, ValueError):
        takes_seed = False
    try:
        return cls(seed=seed) if takes_seed else cls()
    except Exception as err:
        raise SimError(f"planner {spec!r}: {cls.__name__}() raised {_first_line(err)}") from None


def make_planner(name: str, seed: int) -> GraspPlanner:
    """The contour-level planner an episode runs for `name` (module doc).

    Args:
        name: one of `PLANNERS`, or a plug-in ``module:attr``.
        seed: the episode's seed: seeds "random", and a plug-in class taking ``seed=``.

    Returns:
        The `GraspPlanner`; for an image-level plug-in a `ViewPlanner`, to be shown the
        inspection view before it plans.

    Raises:
        SimError: an unknown name, or a plug-in that does not resolve to a planner.
    """
    if name in PLANNERS:
        rank = ranking(name, seed)
        if name in SELECTIVE:
            return lambda contour, gripper, mu: first_executable(rank(contour, gripper, mu))
        return lambda contour, gripper, mu: next(iter(rank(contour, gripper, mu)), None)
    obj, kind = _plugin(name)
    if isinstance(obj, type):
        obj = _instantiate(obj, seed, name)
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
