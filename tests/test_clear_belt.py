"""A clear on a belt (tasks/clear_dynamics.py): the closed loop picks objects off a moving
table top into the bin, the objects the belt carried away are named by where they are;
a clear's motion can only be a conveyor (one line of error)."""

import numpy as np
import pytest

from symgrasp.sim.errors import SimError
from symgrasp.sim.workspace import WORKSPACE
from symgrasp.tasks.clear_config import ClearConfig
from symgrasp.tasks.clearing import ClearEpisode


def test_a_clear_moves_on_a_conveyor_only():
    with pytest.raises(SimError, match="conveyor"):
        ClearConfig(objects=("egg",), motion="push:0.02,0")
    with pytest.raises(SimError):
        ClearConfig(objects=("egg",), motion="conveyor:fast")
    assert ClearConfig(objects=("egg",), motion="conveyor:0,-0.02").motion == "conveyor:0,-0.02"


@pytest.mark.slow
def test_closed_loop_clears_objects_off_a_belt():
    episode = ClearEpisode(ClearConfig(objects=("circle", "box"), motion="conveyor:0,-0.02"))
    record = episode.run()
    assert len(record.in_bin) >= 1 and record.pick_success[0] >= 1
    velocity = episode.scene.model.geom_surfacevel[episode.belt.belt.table, :2]
    np.testing.assert_allclose(velocity, [0.0, -0.02])
    for k, name in enumerate(episode.scene.names):  # carried away: by where it is
        outside = not WORKSPACE.contains(episode.scene.object_position(k)[:2])
        assert (name in record.left_workspace) == (outside and name not in record.in_bin)
