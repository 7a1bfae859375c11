"""Objects that move (sim/motion.py): the belt carries a resting object at its speed, the
push displaces it by its vector, arguments are checked in one line, draws are seeded."""

import numpy as np
import pytest

from symgrasp.sim.compose import build_scene
from symgrasp.sim.errors import SimError
from symgrasp.sim.motion import (
    PUSH_DELAY,
    PUSH_DURATION,
    RANDOM_PUSH,
    RANDOM_SPEED,
    Motion,
    MotionDriver,
    draw_motion,
    parse_motion,
    push_path,
)
from symgrasp.sim.objects import load_object
from symgrasp.tasks.record import EpisodeConfig

CONTROL_STEPS = 5  # physics steps per update (the rig's control period of 10 ms)


def _settled(name: str):
    scene = build_scene([load_object(name)], 1.0, 0)
    assert scene.settle(2.0).at_rest
    return scene, int(scene.ids.object_bodies[0])


def _run(scene, driver, seconds: float, phase: str = "pre_grasp") -> None:
    for _ in range(round(seconds / (CONTROL_STEPS * scene.model.opt.timestep))):
        scene.step(CONTROL_STEPS)
        driver.update(phase)


def test_belt_carries_a_resting_object_at_its_velocity():
    """Against the analytic v t: after the object has caught up with the belt (it
    accelerates by friction within a few steps), its displacement over 1 s is v x 1 s
    within 0.5 mm, and it stays on the table (no vertical motion)."""
    scene, body = _settled("egg")
    v = np.array([0.04, -0.03])
    driver = MotionDriver(scene, body, Motion("conveyor", tuple(v)))
    driver.start()
    _run(scene, driver, 0.2)  # catching up
    p0, t0 = scene.data.xpos[body].copy(), scene.data.time
    _run(scene, driver, 1.0)
    moved = scene.data.xpos[body] - p0
    assert scene.data.time - t0 == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(moved[:2], v * 1.0, atol=5e-4)
    assert abs(moved[2]) < 1e-4


def test_still_scene_has_no_belt():
    """Without a motion the table's surface is still: the compiled flag stays off."""
    scene, _ = _settled("box")
    assert not scene.model.flg_surfacevel
    assert not np.any(scene.model.geom_surfacevel)


@pytest.mark.parametrize("name", ["egg", "box"])
def test_push_displaces_the_object_by_its_vector(name):
    """A push of (30, -40) mm moves the object's centre of mass by that within 1 mm, starts
    `delay` after the first approach phase and lets go after its path and hold."""
    scene, body = _settled(name)
    d = np.array([0.03, -0.04])
    driver = MotionDriver(scene, body, Motion("push", tuple(d), delay=0.2))
    driver.start()
    _run(scene, driver, 0.1, phase="plan")  # nothing before the approach
    assert driver.plan_end is None
    p0 = scene.data.xipos[body].copy()
    _run(scene, driver, 1.5)
    assert driver.push_start - driver.plan_end == pytest.approx(0.2, abs=0.011)
    assert driver.push_done is not None
    np.testing.assert_allclose(scene.data.xipos[body][:2] - p0[:2], d, atol=1e-3)
    assert not np.any(scene.data.xfrc_applied[body])


def test_push_path_is_a_smooth_ease():
    """The path: 0 at the start, the displacement at the end, its rate the finite
    difference of its position."""
    d = np.array([0.02, 0.01])
    assert np.allclose(push_path(d, 0.0)[0], 0) and np.allclose(push_path(d, 9.0)[0], d)
    s, h = 0.3 * PUSH_DURATION, 1e-6
    fd = (push_path(d, s + h)[0] - push_path(d, s - h)[0]) / (2 * h)
    np.testing.assert_allclose(push_path(d, s)[1], fd, rtol=1e-6)
    fd2 = (push_path(d, s + h)[1] - push_path(d, s - h)[1]) / (2 * h)
    np.testing.assert_allclose(push_path(d, s)[2], fd2, rtol=1e-5)


@pytest.mark.parametrize(
    "text, message",
    [
        ("conveyor:0.1", "two numbers"),
        ("conveyor:a,b", "two numbers"),
        ("conveyor:1,0", "<= 0.5 m/s"),
        ("push:0.5,0", "<= 0.2 m"),
        ("push:nan,0", "finite"),
        ("spin:1,2", "must be conveyor"),
        ("random:3", "must be conveyor"),
    ],
)
def test_bad_motion_is_one_line(text, message):
    with pytest.raises(SimError, match=message) as err:
        parse_motion(text)
    assert "\n" not in str(err.value)
    with pytest.raises(SimError, match=message):
        EpisodeConfig(object="box", motion=text)


def test_bad_loop_is_refused():
    with pytest.raises(SimError, match="loop must be one of open, closed"):
        EpisodeConfig(object="box", loop="half")


def test_random_motion_is_drawn_from_the_seed_in_its_ranges():
    draws = [draw_motion("random", seed) for seed in range(200)]
    assert draws == [draw_motion("random", seed) for seed in range(200)]
    belts = [m for m in draws if m.kind == "conveyor"]
    pushes = [m for m in draws if m.kind == "push"]
    assert 60 < len(belts) < 140 and all(m.drawn for m in draws)
    assert all(np.hypot(*m.vector) <= RANDOM_SPEED + 1e-5 and m.delay is None for m in belts)
    lo, hi = RANDOM_PUSH
    assert all(lo - 1e-5 <= np.hypot(*m.vector) <= hi + 1e-5 for m in pushes)
    assert all(PUSH_DELAY[0] <= m.delay <= PUSH_DELAY[1] for m in pushes)
    given = draw_motion("push:0.01,0.02", 5)
    assert given.vector == (0.01, 0.02) and not given.drawn and given.delay is not None
    assert given.to_dict()["displacement"] == [0.01, 0.02]
