"""Plug-in planners: a ``module:attr`` name resolved to an object, what kind of planner it
is, the planners installed distributions declare (`ENTRY_POINT_GROUP`), and the adapters
that run a user's planner as the episode's contour-level `GraspPlanner` with its answer
checked (`ViewPlanner` for an image-level `Planner`, `ContourPlugin` for a function of a
contour). The names of the built-ins and the choice between them are
`symgrasp.tasks.planners`."""

from __future__ import annotations

import importlib
import importlib.metadata
import inspect
import os
import sys
from collections.abc import Callable, Sequence

import numpy as np

from symgrasp.planner.bspline import Contour
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.errors import PlannerError, SymgraspError
from symgrasp.planner.grasps import Grasp
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.protocol import Observation, PlanarGrasp, Planner, grasp_on_contour
from symgrasp.sim.errors import SimError

PLUGIN_SYNTAX = "module:Class or module:function"
ENTRY_POINT_GROUP = "symgrasp.planners"  # installed plug-ins: name = "module:attr"


def first_line(err: BaseException) -> str:
    text = str(err).strip()
    name = type(err).__name__
    return f"{name}: {text.splitlines()[0]}" if text else name


def plugin_failure(name: str, err: BaseException) -> PlannerError:
    """The planning failure of a plug-in that raised ``err`` (or called sys.exit)."""
    if isinstance(err, SystemExit):
        return PlannerError(f"planner {name} called sys.exit({err.code!r})")
    return PlannerError(f"planner {name} raised {first_line(err)}")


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
        except (SymgraspError, KeyboardInterrupt):
            raise
        except BaseException as err:  # a plug-in's bug (sys.exit too) fails the planning
            raise plugin_failure(self.name, err) from err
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
        except (SymgraspError, KeyboardInterrupt):
            raise
        except BaseException as err:  # a plug-in's bug (sys.exit too) fails the planning
            raise plugin_failure(self.name, err) from err
        if isinstance(grasp, PlanarGrasp):
            return grasp_on_contour(grasp, contour, gripper)
        if grasp is None or isinstance(grasp, Grasp):
            return grasp
        raise PlannerError(
            f"planner {self.name} returned {type(grasp).__name__}, not a Grasp, a "
            "PlanarGrasp or None"
        )


def entry_point_planners() -> dict[str, str]:
    """name -> ``module:attr`` of every planner the installed distributions declare in the
    entry-point group `ENTRY_POINT_GROUP`."""
    found = importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)
    return {ep.name: ep.value for ep in found}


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
            f"planner {spec!r}: importing {module_name} raised {first_line(err)}"
        ) from None
    except Exception as err:
        raise SimError(
            f"planner {spec!r}: importing {module_name} raised {first_line(err)}"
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


def instantiate(cls: type, seed: int, spec: str) -> object:
    try:
        takes_seed = "seed" in inspect.signature(cls).parameters
    except (TypeError, ValueError):
        takes_seed = False
    try:
        return cls(seed=seed) if takes_seed else cls()
    except KeyboardInterrupt:
        raise
    except BaseException as err:  # sys.exit in a constructor too: a bad planner
        raise SimError(f"planner {spec!r}: {cls.__name__}() raised {first_line(err)}") from None
