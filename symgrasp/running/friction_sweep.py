"""The friction sweep (``symgrasp evaluate --friction-sweep``): objects x trials x ratios,
each episode a `symgrasp.tasks.friction.run_friction_spec` at mu = ratio x the reference
grasp's mu_required, run by `symgrasp.running.batch.run_batch`."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from symgrasp.running.batch import run_batch
from symgrasp.running.plan import check_episodes
from symgrasp.sim.objects import load_object
from symgrasp.sim.robot import FINGER_RADIUS
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.friction import (
    FINGER_OBJECTS,
    FRICTION_OBJECTS,
    PLANNER_NAMES,
    reference_for,
    run_friction_spec,
)
from symgrasp.tasks.spec import EpisodeSpec, trial_seed


def sweep_specs(
    objects: Sequence[str],
    ratios: Sequence[float],
    trials: int,
    seed: int,
    gripper: str = "jaws",
    finger_radius: float = FINGER_RADIUS,
) -> list[EpisodeSpec]:
    """Episodes of the sweep: object, then trial (pose), then ratio."""
    if trials < 1:
        raise EvaluationError(f"--trials must be at least 1, got {trials}")
    if not ratios or any(not (r > 0 and np.isfinite(r)) for r in ratios):
        raise EvaluationError(f"every ratio must be positive and finite, got {list(ratios)}")
    check_episodes(len(objects) * trials * len(ratios), "a friction sweep")
    specs: list[EpisodeSpec] = []
    for name in objects:
        mu_required = reference_for(name, gripper, finger_radius).mu_required
        concave = bool(load_object(name).concave)
        for trial in range(trials):
            for ratio in ratios:
                specs.append(
                    EpisodeSpec(
                        len(specs),
                        name,
                        trial,
                        trial_seed(seed, trial),
                        float(ratio * mu_required),
                        PLANNER_NAMES[gripper],
                        concave,
                    )
                )
    return specs


def run_sweep(
    objects: Sequence[str] | None,
    ratios: Sequence[float],
    trials: int,
    seed: int,
    out_path: str | Path,
    jobs: int = 1,
    gripper: str = "jaws",
    finger_radius: float = FINGER_RADIUS,
    **options: Any,
) -> list[dict[str, Any]]:
    """Runs the sweep, one JSON line per episode (`symgrasp.running.batch.run_batch`,
    which takes ``options``: restart, isolate, timeout, backend, address), with flat pads
    on `FRICTION_OBJECTS` or thin fingers on `FINGER_OBJECTS` by default."""
    default = FINGER_OBJECTS if gripper == "fingers" else FRICTION_OBJECTS
    specs = sweep_specs(objects or default, ratios, trials, seed, gripper, finger_radius)
    runner = functools.partial(run_friction_spec, gripper=gripper, finger_radius=finger_radius)
    return run_batch(specs, out_path, jobs=jobs, runner=runner, **options)
