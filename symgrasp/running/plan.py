"""The plan of an evaluation: objects x trials x masses x grip forces x camera errors x mu
values x planners (`EvaluationPlan`), every option checked before the first episode, and
the objects of an ``--objects`` argument (`resolve_objects`)."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from symgrasp.running.limit_draw import limit_conditions
from symgrasp.sim import novel, novel3d
from symgrasp.sim.errors import SimError
from symgrasp.sim.objects import list_objects, load_object
from symgrasp.sim.robot import FINGER_RADIUS
from symgrasp.tasks.episode import EpisodeConfig
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.planners import PLANNERS, check_planner
from symgrasp.tasks.record import VISUAL_MODES, adversity_seed
from symgrasp.tasks.spec import EpisodeSpec, trial_seed

MU_STREAM = 7  # third seed word of the per-trial mu draw (independent of the pose seed)
# Most episodes of one evaluation (a million: weeks of one core's time), and most objects
# one --objects argument names; a larger request is refused before anything is built.
MAX_EPISODES = 1_000_000
MAX_OBJECTS = 10_000


def check_episodes(n: int, what: str = "an evaluation") -> None:
    """Refuses a plan of more than `MAX_EPISODES` episodes (one line, before it is built).

    Raises:
        EvaluationError: ``n`` is over the limit.
    """
    if n > MAX_EPISODES:
        raise EvaluationError(
            f"{what} of {n:,} episodes is over the limit of {MAX_EPISODES:,}: "
            "ask for fewer trials, objects or conditions"
        )


def resolve_objects(text: str) -> list[tuple[str, bool]]:
    """Objects of an ``--objects`` argument with their concavity flags.

    Args:
        text: comma-separated items, each ``all`` (every built-in object), a built-in name,
            a mesh path, ``novel:N`` (the first N novel objects of the report range,
            `symgrasp.sim.novel.REPORT_SEEDS`), ``novel:A..B`` (novel objects A to B inclusive; the
            tuning range is `symgrasp.sim.novel.TUNING_SEEDS`) or ``novel:K..K`` for one;
            ``novel3d:`` the same for the 3-D solids of `symgrasp.sim.novel3d`.

    Returns:
        (name or path, concave) pairs in the given order.

    Raises:
        SimError: for an unknown name or an unreadable mesh (from `symgrasp.sim.objects`).
    """
    names = [name for item in text.split(",") for name in _expand(item.strip())]
    if not names:
        raise EvaluationError("--objects names no object")
    if len(names) > MAX_OBJECTS:
        raise EvaluationError(f"--objects names {len(names):,} objects, over {MAX_OBJECTS:,}")
    return [(name, bool(load_object(name).concave)) for name in names]


def _expand(item: str) -> list[str]:
    """One ``--objects`` item as object names (see `resolve_objects`)."""
    if item == "all":
        return list(list_objects())
    prefix = next(
        (p for p in (novel.NOVEL_PREFIX, novel3d.NOVEL3D_PREFIX) if item.startswith(p)), None
    )
    if prefix is None:
        return [item] if item else []
    arg = item[len(prefix) :]
    try:
        if ".." in arg:
            low, high = (int(x) for x in arg.split(".."))
        else:
            low = novel.REPORT_SEEDS.start
            high = low + int(arg) - 1
    except ValueError:
        raise EvaluationError(f"--objects: {item!r} is not {prefix}N or {prefix}A..B") from None
    if low < 0 or high < low:
        raise EvaluationError(f"--objects: {item!r} names no novel object")
    if high - low >= MAX_OBJECTS:
        raise EvaluationError(f"--objects: {item!r} names over {MAX_OBJECTS:,} objects")
    return [f"{prefix}{k}" for k in range(low, high + 1)]


@dataclass(frozen=True)
class EvaluationPlan:
    """The batch: objects x trials x masses x grip forces x mu values x planners.

    Attributes:
        objects: object names or mesh paths.
        concave: for each object, whether it has concavities.
        trials: poses per object.
        mus: friction coefficients.
        planners: planner names from `PLANNERS`.
        seed: base seed.
        masses: object masses [kg] (None: the catalogue's density).
        grip_forces: squeeze force limits [N] (None: the model's 30 N).
        mu_range: (low, high): instead of `mus`, one mu per trial drawn uniformly from
            the trial's seed (every planner, mass and force of a trial sees the same mu).
        camera_errors: hand-eye error sizes (translation [m], rotation [rad]), None for
            none; each trial's directions come from its seed (shared by its planners).
        visual: ``"default"`` or ``"random"`` (each trial's look from its seed).
        gripper, finger_radius, grasp_mode, vision: every episode's gripper, finger
            radius [m], grasp mode and vision (`EpisodeConfig`; checked as it checks them).
        motion: every episode's motion of the object (`EpisodeConfig.motion`; drawn per
            trial for ``random``), None: still.
        loops: the loops each episode runs with, side by side (``"open"``, ``"closed"``):
            the same pose and motion for each, paired by episode.
        limit_ratio: (low, high) of 2 mu F / (m g): instead of `mus`, `masses` and
            `grip_forces`, each trial's mass, grip force and mu drawn near the friction
            limit (`symgrasp.running.limit_draw`; the same for every planner of a trial).
    """

    objects: tuple[str, ...]
    concave: tuple[bool, ...]
    trials: int
    mus: tuple[float, ...]
    planners: tuple[str, ...]
    seed: int = 0
    masses: tuple[float | None, ...] = (None,)
    grip_forces: tuple[float | None, ...] = (None,)
    mu_range: tuple[float, float] | None = None
    camera_errors: tuple[tuple[float, float] | None, ...] = (None,)
    visual: str = "default"
    gripper: str = "jaws"
    finger_radius: float = FINGER_RADIUS
    grasp_mode: str = "external"
    vision: str = "silhouette"
    motion: str | None = None
    loops: tuple[str, ...] = ("open",)
    limit_ratio: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not self.objects:
            raise EvaluationError("no objects to evaluate")
        if len(self.concave) != len(self.objects):
            raise EvaluationError("need one concavity flag per object")
        if self.trials < 1:
            raise EvaluationError(f"--trials must be at least 1, got {self.trials}")
        if int(self.seed) != self.seed or self.seed < 0:
            raise EvaluationError(f"seed must be a non-negative integer, got {self.seed}")
        n_mus = 1 if self.mu_range is not None or self.limit_ratio is not None else len(self.mus)
        sizes = (self.masses, self.grip_forces, self.camera_errors, self.planners, self.loops)
        check_episodes(len(self.objects) * self.trials * n_mus * math.prod(map(len, sizes)))
        if self.mu_range is None and self.limit_ratio is None and not self.mus:
            raise EvaluationError("no mu values to evaluate")
        if any(not (mu > 0 and math.isfinite(mu)) for mu in self.mus):
            raise EvaluationError(f"every mu must be positive and finite, got {list(self.mus)}")
        for label, values in (("mass", self.masses), ("grip force", self.grip_forces)):
            bad = [v for v in values if v is not None and not (v > 0 and math.isfinite(v))]
            if not values or bad:
                raise EvaluationError(f"every {label} must be positive and finite, got {bad}")
        if self.limit_ratio is not None and not 0 < self.limit_ratio[0] <= self.limit_ratio[1]:
            raise EvaluationError(f"the limit ratio needs 0 < low <= high, got {self.limit_ratio}")
        if self.mu_range is not None:
            low, high = self.mu_range
            if not (0 < low <= high and math.isfinite(high)):
                raise EvaluationError(f"mu range needs 0 < low <= high, got {low}:{high}")
        if not self.planners:
            raise EvaluationError(f"no planner to evaluate; choose from {', '.join(PLANNERS)}")
        for planner in self.planners:
            try:
                check_planner(planner)  # a plug-in resolves here, before any episode
            except SimError as err:
                raise EvaluationError(str(err)) from None
        bad_errors = [e for e in self.camera_errors if e is not None and not _camera_error_ok(e)]
        if not self.camera_errors or bad_errors:
            raise EvaluationError(
                f"every camera error needs a translation >= 0 and a rotation in [0, 180] "
                f"degrees, got {bad_errors}"
            )
        if self.visual not in VISUAL_MODES:
            raise EvaluationError(
                f"visual must be one of {', '.join(VISUAL_MODES)}, got {self.visual!r}"
            )
        if not self.loops:
            raise EvaluationError("no loop to evaluate")
        try:
            EpisodeConfig(object=self.objects[0], **self._gripper_fields())
            for loop in self.loops:
                EpisodeConfig(object=self.objects[0], motion=self.motion, loop=loop)
        except SimError as err:
            raise EvaluationError(str(err)) from None

    def _gripper_fields(self) -> dict[str, Any]:
        return {
            "gripper": self.gripper,
            "finger_radius": self.finger_radius,
            "grasp_mode": self.grasp_mode,
            "vision": self.vision,
        }

    def trial_mus(self, trial: int, object_name: str) -> tuple[float, ...]:
        """The mu values of one object's trial: `mus`, or one draw from `mu_range` (from
        the trial's pose seed and the object, `record.adversity_seed`: every planner, mass
        and force of that object and trial sees the same mu)."""
        if self.mu_range is None:
            return self.mus
        words = [adversity_seed(trial_seed(self.seed, trial), object_name), MU_STREAM]
        rng = np.random.default_rng(words)
        return (round(float(rng.uniform(*self.mu_range)), 4),)

    def trial_conditions(self, trial: int, object_name: str) -> list[tuple]:
        """(mass, grip force, camera error, mu) of each episode of one object's trial, before
        the planners: the product of the plan's values, or the limit draw."""
        if self.limit_ratio is not None:
            c = limit_conditions(trial_seed(self.seed, trial), object_name, self.limit_ratio)
            return [(c.mass, c.grip_force, error, c.mu) for error in self.camera_errors]
        return list(
            itertools.product(
                self.masses,
                self.grip_forces,
                self.camera_errors,
                self.trial_mus(trial, object_name),
            )
        )

    def episodes(self) -> list[EpisodeSpec]:
        """All episodes in batch order: object, trial, mass, grip force, camera error, mu,
        planner, loop."""
        specs: list[EpisodeSpec] = []
        for (name, concave), trial in itertools.product(
            zip(self.objects, self.concave, strict=True), range(self.trials)
        ):
            seed = trial_seed(self.seed, trial)
            for (mass, force, error, mu), planner, loop in itertools.product(
                self.trial_conditions(trial, name), self.planners, self.loops
            ):
                specs.append(
                    EpisodeSpec(
                        len(specs),
                        name,
                        trial,
                        seed,
                        mu,
                        planner,
                        concave,
                        mass,
                        force,
                        camera_error=error,
                        visual=self.visual,
                        **self._gripper_fields(),
                        motion=self.motion,
                        loop=loop,
                    )
                )
        return specs


def _camera_error_ok(error: tuple[float, float]) -> bool:
    """Whether a camera error is (translation >= 0 [m], rotation in [0, pi] [rad])."""
    translation, rotation = error
    return math.isfinite(translation) and translation >= 0 and 0 <= rotation <= math.pi
