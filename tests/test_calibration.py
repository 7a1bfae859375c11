"""The wrist camera's hand-eye error: its draw, the believed camera, and its effect on the
planned grasp of a whole episode."""

import numpy as np
import pytest

from symgrasp.planner.camera import PinholeCamera, look_at
from symgrasp.planner.errors import SymgraspError
from symgrasp.running.plan import EvaluationPlan
from symgrasp.scripts import suites
from symgrasp.sim.calibration import CameraError, parse_camera_error
from symgrasp.sim.errors import SimError
from symgrasp.tasks.episode import EpisodeConfig, GraspEpisode


def _camera(T_world_cam):
    return PinholeCamera.from_fovy(640, 480, 40.0, T_world_cam)


def test_draw_has_the_given_sizes_and_is_deterministic_per_seed():
    a = CameraError.draw(0.002, np.deg2rad(1.0), seed=7)
    assert np.linalg.norm(a.translation) == pytest.approx(0.002, rel=1e-12)
    assert np.linalg.norm(a.rotation) == pytest.approx(np.deg2rad(1.0), rel=1e-12)
    assert a == CameraError.draw(0.002, np.deg2rad(1.0), seed=7)
    b = CameraError.draw(0.002, np.deg2rad(1.0), seed=8)
    assert not np.allclose(a.translation, b.translation)
    assert not np.allclose(a.rotation, b.rotation)
    assert a.size == pytest.approx((0.002, np.deg2rad(1.0)))


def test_directions_are_uniform_on_the_sphere():
    """Over 4000 seeds each coordinate of the unit direction has mean 0 (std 1/sqrt(3n))
    and mean square 1/3 (std ~0.0047): tolerances are about 4 standard deviations."""
    n = 4000
    d = np.array([CameraError.draw(1.0, 1.0, seed=s).translation for s in range(n)])
    r = np.array([CameraError.draw(1.0, 1.0, seed=s).rotation for s in range(n)])
    for u in (d, r):
        np.testing.assert_allclose(u.mean(axis=0), 0.0, atol=4 / np.sqrt(3 * n))
        np.testing.assert_allclose((u**2).mean(axis=0), 1 / 3, atol=0.02)
    # translation and rotation axis are independent draws
    assert abs(np.mean(np.sum(d * r, axis=1))) < 4 / np.sqrt(3 * n)


def test_a_translation_error_moves_every_back_projected_point_by_R_t():
    """The believed camera is the true one moved by R t: a table point seen in the image
    back-projects, through the believed camera onto the plane raised by (R t)_z, to the
    true point plus R t exactly."""
    T = look_at([0.5, 0.1, 0.8], [0.52, 0.08, 0.5], up=[1.0, 0.0, 0.0])
    true = _camera(T)
    error = CameraError(translation=(0.003, -0.001, 0.002), rotation=(0.0, 0.0, 0.0))
    believed = error.believed(true)
    d = true.R_world_cam @ np.array(error.translation)
    rng = np.random.default_rng(0)
    points = np.c_[rng.uniform(0.45, 0.6, (20, 2)), np.full(20, 0.5)]
    uv = true.project(points)
    seen = believed.intersect_plane(uv, 0.5 + d[2])
    np.testing.assert_allclose(seen, points + d, atol=1e-12)


def test_a_rotation_error_turns_every_ray_about_the_camera_centre():
    T = look_at([0.5, 0.1, 0.8], [0.52, 0.08, 0.5], up=[1.0, 0.0, 0.0])
    true = _camera(T)
    angle = np.deg2rad(1.0)
    error = CameraError(translation=(0.0, 0.0, 0.0), rotation=(angle, 0.0, 0.0))
    believed = error.believed(true)
    np.testing.assert_allclose(believed.position, true.position, atol=1e-15)
    # The optical axis (-z) turns by exactly the angle; so does every ray.
    axis_true, axis_believed = -true.R_world_cam[:, 2], -believed.R_world_cam[:, 2]
    assert np.arccos(axis_true @ axis_believed) == pytest.approx(angle, rel=1e-9)
    # Seen at 0.3 m, a table point under the axis moves by 0.3 tan(1 deg) = 5.2 mm.
    centre = np.array([[(640 - 1) / 2, (480 - 1) / 2]])
    p_true, p_believed = true.intersect_plane(centre, 0.5), believed.intersect_plane(centre, 0.5)
    distance = np.linalg.norm(true.position - p_true[0])
    assert np.linalg.norm(p_believed - p_true) == pytest.approx(distance * np.tan(angle), rel=0.02)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("2", "MM,DEG"),
        ("a,1", "MM,DEG"),
        ("-1,1", "MM >= 0"),
        ("1,181", "180"),
        ("1,nan", "DEG in"),
    ],
)
def test_bad_camera_error_text_is_a_one_line_error(text, message):
    with pytest.raises(SimError, match=message):
        parse_camera_error(text)


def test_parse_camera_error_gives_metres_and_radians():
    assert parse_camera_error("2,1") == pytest.approx((0.002, np.deg2rad(1.0)))


def test_bad_sizes_are_refused_by_the_config_and_the_plan():
    with pytest.raises(SymgraspError, match="translation"):
        EpisodeConfig(object="box", camera_error=(-0.001, 0.0))
    with pytest.raises(SymgraspError, match="rotation"):
        EpisodeConfig(object="box", camera_error=(0.001, 4.0))
    with pytest.raises(SymgraspError, match="camera error"):
        EvaluationPlan(("box",), (False,), 1, (1.0,), ("symmetry",), camera_errors=((0, -1),))


def test_every_planner_of_a_trial_sees_the_same_error_and_the_errors_are_a_factor():
    plan = EvaluationPlan(
        ("box",), (False,), 2, (1.0,), ("symmetry", "pca"), camera_errors=(None, (0.002, 0.01))
    )
    specs = plan.episodes()
    assert len(specs) == 2 * 2 * 2
    assert [s.camera_error for s in specs[:4]] == [None, None, (0.002, 0.01), (0.002, 0.01)]
    assert len({s.seed for s in specs[:4]}) == 1  # the same pose, so the same directions


@pytest.fixture(scope="module")
def ellipse_runs():
    """An ellipse (pose seed 2) under random visuals, without and with a 4 mm hand-eye
    translation error (no rotation): the episodes and their records. (Not the box: its
    two full-face grasps need the same grip, and sub-millimetre noise picks either.)"""
    runs = {}
    for label, error in (("clean", None), ("shifted", (0.004, 0.0))):
        episode = GraspEpisode(
            EpisodeConfig(object="ellipse", seed=2, camera_error=error, visual="random")
        )
        runs[label] = (episode, episode.run())
    return runs


def test_a_translation_error_moves_the_planned_grasp_by_it(ellipse_runs):
    """Every view is taken at the same camera yaw looking straight down, so the believed
    world is the true one shifted by d = R t: the planned grasp should move by d. In the
    horizontal plane this holds to what differs between the two runs: the inspection views
    are taken from camera poses d_xy apart (the robot goes where it believes the object
    is), so the silhouette is sampled differently and its noise is another (sub-pixel
    boundaries ~0.1 px, ~0.05 mm at 2.2 px/mm), and contour points the parallax puts below
    the table are clipped to it (a shift of up to |d_z| along rays at most tan 20 deg off
    vertical, about 0.7 mm at one point, much less on the grasp centre): 0.3 mm. Heights
    are not compared (the clipping acts on them directly). The grasp is the same one (same
    width).
    """
    (_, clean), (episode, shifted) = ellipse_runs["clean"], ellipse_runs["shifted"]
    R = episode.sequence.state.view[1].R_world_cam
    d = R @ np.array(episode.camera_error.translation)
    assert np.linalg.norm(d[:2]) > 0.003  # the test sees a real horizontal shift
    assert shifted.grasp.width == pytest.approx(clean.grasp.width, abs=5e-4)
    np.testing.assert_allclose(shifted.grasp.centre[:2] - clean.grasp.centre[:2], d[:2], atol=3e-4)
    error = shifted.to_dict()["camera_error"]
    assert error["size"] == [0.004, 0.0]
    assert np.linalg.norm(error["translation"]) == pytest.approx(0.004, rel=1e-6)
    assert clean.to_dict()["camera_error"] is None
    assert clean.success and shifted.success, (clean.failure_reason, shifted.failure_reason)


def _without_wall_times(record: dict) -> dict:
    out = {k: v for k, v in record.items() if k != "wall_time"}
    out["phases"] = [{k: v for k, v in p.items() if k != "wall_s"} for p in record["phases"]]
    return out


def test_an_episode_with_camera_error_and_random_visuals_is_deterministic(ellipse_runs):
    episode, record = ellipse_runs["shifted"]
    again = GraspEpisode(episode.config).run()
    assert _without_wall_times(again.to_dict()) == _without_wall_times(record.to_dict())
    d = record.to_dict()
    assert d["visual"]["mode"] == "random"
    assert d["visual"]["seed"] == episode.config.adversity_seed  # drawn per object and seed
    assert (
        d["camera_error"]["translation"]
        == CameraError.draw(0.004, 0.0, seed=episode.config.adversity_seed).to_dict()["translation"]
    )


def _evaluate_args(*argv):
    import argparse

    from symgrasp.scripts.commands import evaluate

    parser = argparse.ArgumentParser()
    evaluate.add_arguments(parser)
    args = parser.parse_args(list(argv))
    suites.apply_suite(args)
    return args, evaluate


def test_the_hard_suite_sets_every_adversity_and_explicit_options_win():
    args, evaluate = _evaluate_args("--suite", "hard")
    assert args.objects == f"all,novel:{suites.HARD_NOVEL}"
    assert args.mass == (0.1, 0.3, 0.5) and args.grip_force == (10.0,)
    assert tuple(args.mu) == (0.3, 0.8) and isinstance(args.mu, evaluate.MuRange)
    assert args.visual == "random"
    np.testing.assert_allclose(evaluate._camera_errors(args.camera_error), [[0.002, np.deg2rad(1)]])
    args, _ = _evaluate_args("--suite", "hard", "--mu", "1", "--camera-error", "0,0;4,2")
    assert args.mu == (1.0,) and args.mass == (0.1, 0.3, 0.5)
    np.testing.assert_allclose(
        evaluate._camera_errors(args.camera_error), [[0.0, 0.0], [0.004, np.deg2rad(2.0)]]
    )
    default, _ = _evaluate_args()
    assert (default.objects, default.mu, default.mass, default.grip_force) == (
        "all",
        (1.0,),
        None,
        None,
    )
    assert default.camera_error is None and default.visual == "default"
    with pytest.raises(SimError, match="MM,DEG"):
        evaluate._camera_errors("2,1;3")
