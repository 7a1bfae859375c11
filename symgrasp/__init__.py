"""symgrasp: vision-guided parallel-jaw grasping from the symmetry and anti-symmetry sets
of a silhouette (Blake, Taylor and Cox, "Grasping visual symmetry"), simulated in MuJoCo.

The public API (each name is imported on first use, so ``import symgrasp`` stays cheap and
planning from a photo never imports mujoco)::

    import cv2, symgrasp

    image = cv2.cvtColor(cv2.imread("object.png"), cv2.COLOR_BGR2RGB)
    plan = symgrasp.plan_image(image)                  # grasps in pixels, best first
    record = symgrasp.run_episode(symgrasp.EpisodeConfig(object="box", seed=0))
    print(record.success, record.failure_reason)

- `plan_image(image, camera=None, gripper=None, mu=None, ...) -> PlanResult`: grasps
  planned from an RGB (H, W, 3) or grey (H, W) uint8 image (`symgrasp.planner.pipeline`).
- `plan_rgbd(color, depth, intrinsics, gripper=None, mu=None, ...) -> RGBDPlan`: the same
  from an RGB-D frame, in pixels and in metres in the camera's optical frame
  (`symgrasp.planner.rgbd`: the support plane by RANSAC, the objects standing on it).
- `run_episode(config) -> EpisodeRecord` and `EpisodeConfig`: one simulated episode.
- `evaluate(plan, out_path, jobs=1, ...) -> list[dict]` and `EvaluationPlan`: many episodes,
  one JSON line each in ``out_path`` (resumable).
- `Planner` (the plug-in protocol: ``plan(observation) -> list[PlanarGrasp]``, best first),
  `Observation`, `PlanarGrasp`.

Layers (each imports only those below it; ``tests/test_layers.py`` checks):
``planner`` < ``sim`` < ``controllers`` < ``tasks`` < ``reporting`` < ``running`` <
``bench`` < ``scripts`` (the command lines) and this package's API.

The Gymnasium env ``symgrasp/Grasp-v0`` is registered when symgrasp is imported after
gymnasium, Gymnasium 1.x's convention::

    import gymnasium, symgrasp
    gymnasium.register_envs(symgrasp)
    env = gymnasium.make("symgrasp/Grasp-v0", object="box")
    # or, in one step: gymnasium.make("symgrasp:symgrasp/Grasp-v0")

(imported before gymnasium, call `register_envs()`: symgrasp does not import gymnasium for
every command line.)
"""

from __future__ import annotations

import importlib
import sys

import symgrasp.sim  # noqa: F401  (sets MUJOCO_GL before anything imports mujoco)
from symgrasp.tasks import ENV_ID
from symgrasp.tasks import register_env as register_envs

__version__ = "0.1.0"

# public name -> the module that defines it
_API = {
    "plan_image": "symgrasp.planner.pipeline",
    "plan_rgbd": "symgrasp.planner.rgbd",
    "PlanResult": "symgrasp.planner.pipeline",
    "Planner": "symgrasp.planner.protocol",
    "Observation": "symgrasp.planner.protocol",
    "PlanarGrasp": "symgrasp.planner.protocol",
    "SymgraspError": "symgrasp.planner.errors",
    "run_episode": "symgrasp.tasks.episode",
    "EpisodeConfig": "symgrasp.tasks.record",
    "EpisodeRecord": "symgrasp.tasks.record",
    "evaluate": "symgrasp.running.batch",
    "EvaluationPlan": "symgrasp.running.plan",
}

__all__ = [*_API, "ENV_ID", "register_envs"]


def __getattr__(name: str):
    if name in _API:
        value = getattr(importlib.import_module(_API[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'symgrasp' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_API])


if "gymnasium" in sys.modules:
    register_envs()
