"""One episode of an evaluation: its `EpisodeSpec`, its pose seed (`trial_seed`), its run
(`run_spec`: the JSON line of one episode, never raising) and the keys and crash record an
evaluation adds to each line.

Episode ``i`` of a batch is fully determined by its spec; the pose seed depends only on
the base seed and the trial index, so every planner and every mu sees the same poses (a
paired comparison).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from symgrasp.controllers.failures import Failure, FailureKind
from symgrasp.sim.errors import SimError
from symgrasp.sim.robot import FINGER_RADIUS
from symgrasp.tasks.episode import EpisodeConfig, run_episode


def trial_seed(base_seed: int, trial: int) -> int:
    """The pose seed of trial ``trial`` of an evaluation seeded with ``base_seed`` (>= 0)."""
    if int(base_seed) != base_seed or base_seed < 0:
        raise SimError(f"seed must be a non-negative integer, got {base_seed}")
    return int(np.random.SeedSequence([int(base_seed), int(trial)]).generate_state(1)[0])


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode of an evaluation batch.

    Attributes:
        index: position in the batch (and in the results file).
        object: built-in object name or mesh path.
        trial: trial index (pose number) for this object.
        seed: pose seed, from `trial_seed`.
        mu: pad-object sliding friction coefficient.
        planner: one of `PLANNERS`, or a plug-in ``module:attr``.
        concave: whether the object's outline has concavities.
        mass: the object's mass [kg], or None for the catalogue's density.
        grip_force: the pads' squeeze force limit [N], or None for the model's.
        camera_error: (translation [m], rotation [rad]) of the wrist camera's hand-eye
            error (directions drawn from the seed), or None.
        visual: ``"default"`` or ``"random"`` (`EpisodeConfig.visual`).
        gripper, finger_radius, grasp_mode: the gripper ``"jaws"`` or ``"fingers"``, the
            fingers' radius [m] and ``"external"``, ``"internal"`` or ``"any"``
            (`EpisodeConfig`).
        vision: ``"silhouette"`` or ``"rgbd"`` (`EpisodeConfig.vision`).
        motion, loop: how the object moves (None: still) and ``"open"`` or ``"closed"``
            (`EpisodeConfig`).
    """

    index: int
    object: str
    trial: int
    seed: int
    mu: float
    planner: str
    concave: bool
    mass: float | None = None
    grip_force: float | None = None
    camera_error: tuple[float, float] | None = None
    visual: str = "default"
    gripper: str = "jaws"
    finger_radius: float = FINGER_RADIUS
    grasp_mode: str = "external"
    vision: str = "silhouette"
    motion: str | None = None
    loop: str = "open"

    def key(self) -> str:
        """What identifies it in a results file (`spec_key`)."""
        return spec_key(self)

    def lost(self, err: BaseException, wall_s: float) -> dict[str, Any]:
        """The record of this episode when it raised or its worker was lost."""
        return {**crash_record(self, err), **evaluation_keys(self, wall_s)}


def run_spec(spec: EpisodeSpec) -> dict[str, Any]:
    """Runs one episode and returns its JSON line as a dict; never raises for the episode.

    A `SymgraspError` or any other exception inside the episode becomes a failed record
    of kind ``crash`` (text ``"crash: <ExceptionType>: <first line of the message>"``).
    """
    t0 = time.perf_counter()
    try:
        config = EpisodeConfig(
            object=spec.object,
            seed=spec.seed,
            mu=spec.mu,
            planner=spec.planner,
            mass=spec.mass,
            grip_force=spec.grip_force,
            camera_error=spec.camera_error,
            visual=spec.visual,
            gripper=spec.gripper,
            finger_radius=spec.finger_radius,
            grasp_mode=spec.grasp_mode,
            vision=spec.vision,
            motion=spec.motion,
            loop=spec.loop,
        )
        record = run_episode(config).to_dict()
    except Exception as err:  # an evaluation never loses results
        record = crash_record(spec, err)
    record.update(evaluation_keys(spec, time.perf_counter() - t0))
    return record


def scene_affinity(spec: Any) -> tuple[Any, ...]:
    """What an episode's compiled scene depends on (`symgrasp.sim.scene_cache.SceneKey`:
    the object, the gripper, a random look's seed): the pool sends episodes that share it
    to one worker, which reuses the scene (`symgrasp.running.workers`). Any other spec
    (a clear task's) has one key for all."""
    random_look = getattr(spec, "visual", None) == "random"
    return (
        getattr(spec, "object", None),
        getattr(spec, "gripper", None),
        getattr(spec, "finger_radius", None),
        spec.seed if random_look else None,
    )


def crash_failure(err: BaseException) -> Failure:
    """The ``crash`` failure of an exception: its type and the first line of its message."""
    message = str(err).strip().splitlines()[0] if str(err).strip() else ""
    name = type(err).__name__
    return Failure(FailureKind.CRASH, f"{name}: {message}" if message else name, {"type": name})


def crash_record(spec: EpisodeSpec, err: BaseException) -> dict[str, Any]:
    """The failed record of an episode that raised ``err``."""
    failure = crash_failure(err)
    return {
        "object": spec.object,
        "seed": spec.seed,
        "mu": spec.mu,
        "planner": spec.planner,
        "gripper": spec.gripper,
        "grasp_mode": spec.grasp_mode,
        "vision": spec.vision,
        **({} if spec.motion is None and spec.loop == "open" else {"loop": spec.loop}),
        "success": False,
        "failure": failure.to_dict(),
        "failure_reason": failure.text,
    }


def evaluation_keys(spec: EpisodeSpec, wall_s: float) -> dict[str, Any]:
    """The keys the evaluation adds to each episode record."""
    return {
        "object": spec.object,
        "planner": spec.planner,
        "mu": spec.mu,
        "seed": spec.seed,
        "index": spec.index,
        "trial": spec.trial,
        "concave": spec.concave,
        "episode_wall_s": round(wall_s, 4),
        "spec_key": spec_key(spec),
    }


def spec_key(spec: EpisodeSpec) -> str:
    """What identifies an episode in a results file (the ``spec_key`` of its line)."""
    return (
        (
            f"{spec.index}|{spec.object}|{spec.trial}|{spec.seed}|{spec.mu!r}|{spec.planner}"
            f"|{spec.mass!r}|{spec.grip_force!r}"
        )
        + _adversity_key(spec)
        + _gripper_key(spec)
        + ("" if spec.motion is None and spec.loop == "open" else f"|{spec.motion}|{spec.loop}")
    )


def _adversity_key(spec: EpisodeSpec) -> str:
    """The camera error and look in `spec_key` (nothing when both are the defaults, so a
    results file from before these options keeps its keys)."""
    if spec.camera_error is None and spec.visual == "default":
        return ""
    return f"|{spec.camera_error!r}|{spec.visual}"


def _gripper_key(spec: EpisodeSpec) -> str:
    """The gripper, grasp mode and vision in `spec_key` (nothing for the jaws squeezing from
    outside by parallax, so a results file from before these options keeps its keys)."""
    key = "" if spec.gripper == "jaws" else f"|fingers {spec.finger_radius!r}"
    key += "" if spec.grasp_mode == "external" else f"|{spec.grasp_mode}"
    return key + ("" if spec.vision == "silhouette" else f"|{spec.vision}")
