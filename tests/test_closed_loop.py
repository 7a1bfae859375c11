"""The closed loop on moving objects (controllers/servo.py, tasks/dynamics.py): on a belt
the open loop closes on air and the closed loop grasps; a still object is grasped by both;
a still, open-loop record has no dynamic keys (today's record)."""

import pytest

from symgrasp.tasks.episode import EpisodeConfig, run_episode

BELT = "conveyor:0.04,0.02"


@pytest.mark.slow
def test_closed_loop_grasps_on_a_belt_where_the_open_loop_misses():
    open_run = run_episode(EpisodeConfig(object="egg", seed=0, motion=BELT))
    closed = run_episode(EpisodeConfig(object="egg", seed=0, motion=BELT, loop="closed"))
    assert not open_run.success and open_run.failure.kind.value == "missed"
    assert closed.success, closed.failure_reason
    record = closed.to_dict()
    assert record["loop"] == "closed" and record["motion"]["velocity"] == [0.04, 0.02]
    tracking = record["tracking"]
    assert tracking["error_mm"] < 2.0 and tracking["speed"] == pytest.approx(0.0447, abs=0.005)
    assert tracking["tracked"] >= 8 and tracking["frames"] >= tracking["tracked"]


@pytest.mark.slow
def test_closed_loop_on_a_still_object():
    record = run_episode(EpisodeConfig(object="box", seed=1, loop="closed")).to_dict()
    assert record["success"], record["failure_reason"]
    assert record["motion"] is None and record["tracking"]["speed"] < 0.005


def test_still_open_loop_record_has_no_dynamic_keys():
    """The default episode's record keys are today's (no loop, motion or tracking)."""
    from symgrasp.tasks.record import EpisodeRecord

    assert EpisodeRecord.__dataclass_fields__["dynamics"].default is None
    config = EpisodeConfig(object="box")
    assert config.motion is None and config.loop == "open"


@pytest.mark.slow
def test_following_inspection_measures_the_belt():
    """The closed loop's survey and following inspection (controllers/servo_look.py) on a
    belt of known velocity: the inspection's estimate is where the object is (its body's
    centre, within 4 mm) and its sightings, moved to the measured contour's height, move
    at the belt's velocity within 12 mm/s (measured 9 mm/s off: a silhouette's centroid
    seen from a moving camera is no fixed point of the egg; the tracking's prior only)."""
    import numpy as np

    from symgrasp.controllers.servo_geometry import sightings_at
    from symgrasp.planner.tracking import ConstantVelocityFilter
    from symgrasp.tasks.episode import GraspEpisode

    config = EpisodeConfig(object="egg", seed=0, motion="conveyor:0.06,-0.03", loop="closed")
    episode = GraspEpisode(config)
    assert episode.start() and episode.run_phases(["survey", "inspect"])
    st = episode.sequence.state
    assert np.linalg.norm(st.object_xy - episode.scene.data.xpos[episode.body][:2]) < 0.004
    assert episode.run_phases(["parallax"])
    fit = ConstantVelocityFilter(1.0, dim=2)
    for t, xy in sightings_at(episode.dynamics.closed.prior, st.parallax.height, 0.5):
        fit.update(t, xy)
    assert len(fit) >= 4 and np.allclose(fit.velocity(), [0.06, -0.03], atol=0.012)


@pytest.mark.slow
def test_jaws_held_by_a_push_while_blind_track_again():
    """A push while the strike is blind (l_shape, tuning seed, pushed 29 mm 1.0 s after the
    plan): the jaws land on the moved object; before, the episode failed as blocked 10 mm
    above the grasp height. Held there, the camera goes back to track it again, and the
    grasp succeeds."""
    config = EpisodeConfig(object="l_shape", seed=2083679832, motion="random", loop="closed")
    record = run_episode(config).to_dict()
    assert record["motion"]["kind"] == "push" and record["motion"]["delay"] > 0.9
    assert record["success"], record["failure_reason"]
    assert record["tracking"]["retracks"] >= 1
