"""The configuration of one clear episode (`ClearConfig`) and the seeded random tables
(`random_objects`) of `symgrasp.tasks.clearing`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symgrasp.sim.errors import SimError
from symgrasp.sim.motion import parse_motion
from symgrasp.sim.novel import REPORT_SEEDS
from symgrasp.sim.objects import list_objects
from symgrasp.tasks.planners import check_planner

MAX_OBJECTS = 10  # objects on one table, at most
# Built-ins too large to share the workspace with neighbours (largest extent > 8 cm) are
# left out of random tables.
RANDOM_EXCLUDE = ("banana",)


def random_objects(n: int, seed: int) -> tuple[str, ...]:
    """`n` object names from `seed`: about half built-in, half novel of the report range."""
    if not 1 <= n <= MAX_OBJECTS:
        raise SimError(f"a table holds 1 to {MAX_OBJECTS} objects, got {n}")
    rng = np.random.default_rng([seed, 7])
    builtins = [name for name in list_objects() if name not in RANDOM_EXCLUDE]
    names = []
    for _ in range(n):
        if rng.random() < 0.5:
            names.append(str(builtins[rng.integers(len(builtins))]))
        else:
            names.append(f"novel:{int(REPORT_SEEDS[rng.integers(len(REPORT_SEEDS))])}")
    return tuple(names)


@dataclass(frozen=True)
class ClearConfig:
    """One clear episode.

    Attributes:
        objects: the objects on the table (built-in names, ``novel:K``, mesh paths).
        size: every object's largest extent [m], or None for their default sizes.
        seed: seed of the layout (and of the random baseline).
        mu: pad-object sliding friction (the planner assumes the same value).
        planner: a built-in planner or a contour-level plug-in ``module:attr``.
        max_picks: most picks tried; None: twice the number of objects, plus two.
        touching: 0 for objects apart (`symgrasp.sim.compose.build_scene`'s non-overlapping
            bounding cylinders), else the probability that an object is laid against an
            earlier one (`symgrasp.sim.layout.layout_scene`: touching pairs, the rest 6 mm
            or more apart).
        motion: ``conveyor:VX,VY`` [m/s]: the table top is a belt from the first look on
            (`symgrasp.sim.motion`), and the picks are the closed loop's
            (`symgrasp.tasks.clear_dynamics`); None: a still table, open-loop picks.
    """

    objects: tuple[str, ...]
    size: float | None = None
    seed: int = 0
    mu: float = 1.0
    planner: str = "symmetry"
    max_picks: int | None = None
    touching: float = 0.0
    motion: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "objects", tuple(str(o) for o in self.objects))
        if not 1 <= len(self.objects) <= MAX_OBJECTS:
            raise SimError(f"a table holds 1 to {MAX_OBJECTS} objects, got {len(self.objects)}")
        check_planner(self.planner)
        if not (np.isfinite(self.mu) and self.mu > 0):
            raise SimError(f"mu must be a positive number, got {self.mu}")
        if int(self.seed) != self.seed or self.seed < 0:
            raise SimError(f"seed must be a non-negative integer, got {self.seed}")
        if not 0.0 <= self.touching <= 1.0:
            raise SimError(f"touching must be a probability in [0, 1], got {self.touching}")
        if self.motion is not None and parse_motion(self.motion)[0] != "conveyor":
            raise SimError(f"clear --motion must be conveyor:VX,VY [m/s], got {self.motion!r}")
        if self.max_picks is not None and self.max_picks < 1:
            raise SimError(f"max picks must be at least 1, got {self.max_picks}")

    @property
    def pick_budget(self) -> int:
        """Most picks tried."""
        return 2 * len(self.objects) + 2 if self.max_picks is None else self.max_picks
