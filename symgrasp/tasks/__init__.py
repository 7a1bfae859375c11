"""symgrasp.tasks: what one run of the robot is (layer 3, above the controllers).

The grasp episode (`episode`, its record and planners), the clearing task (`clearing`),
the friction experiment's episode (`friction`), the Gymnasium env (`gym_env`), the videos
of an episode or a clearing (`video`, `clear_video`), the failure pictures a record keeps
(`gallery`) and figure 4 rendered (`affine_views`).
"""

ENV_ID = "symgrasp/Grasp-v0"  # the Gymnasium id of `symgrasp.tasks.gym_env.GraspEnv`


def register_env() -> None:
    """Register `ENV_ID` with Gymnasium, once (the env's module, with mujoco, is imported
    only when an env is made)."""
    import gymnasium

    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="symgrasp.tasks.gym_env:GraspEnv")
