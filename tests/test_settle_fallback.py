"""An object that rocks without MuJoCo's no-slip solver still settles: `Scene.settle`
settles again with it (sim/scene.py)."""

import pytest

from symgrasp.controllers.failures import FailureKind
from symgrasp.tasks.episode import EpisodeConfig, GraspEpisode, run_episode


@pytest.mark.slow
def test_a_solid_that_rocks_without_no_slip_settles_with_it():
    """novel3d:1018 at seed 0 was still moving after 2 s of settling without the no-slip
    solver (every planner failed it "object did not settle"); with the fallback it rests
    and the episode grasps it."""
    task = GraspEpisode(EpisodeConfig(object="novel3d:1018", seed=0))
    task.initialize_episode()
    # at rest, after more than the first 2 s: the second settle (with no-slip) did it
    assert task.settle.at_rest and task.settle.time > 2.0 - 1e-9
    result = run_episode(EpisodeConfig(object="novel3d:1018", seed=0))
    assert result.failure is None or result.failure.kind is not FailureKind.NOT_SETTLED
    assert result.success, result.failure_reason
