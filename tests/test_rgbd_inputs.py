"""RGB-D inputs: intrinsics in both forms, depth files (.npy metres, 16-bit PNG millimetres
or a scale), invalid readings, and the support plane's RANSAC on exact points."""

import json

import cv2
import numpy as np
import pytest

from symgrasp.planner.depth_image import as_depth, read_depth
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.intrinsics import Intrinsics, parse_intrinsics
from symgrasp.planner.support_plane import fit_support_plane


def test_intrinsics_from_numbers_and_from_a_json_file(tmp_path):
    assert parse_intrinsics("600,601.5,319.5,239.5") == Intrinsics(600.0, 601.5, 319.5, 239.5)
    path = tmp_path / "camera.json"
    path.write_text(json.dumps({"fx": 600, "fy": 601.5, "cx": 319.5, "cy": 239.5, "width": 640}))
    assert parse_intrinsics(str(path)) == Intrinsics(600.0, 601.5, 319.5, 239.5)
    k = Intrinsics(600.0, 600.0, 319.5, 239.5)
    p = np.array([[0.1, -0.05, 0.8], [0.0, 0.0, 0.5]])
    uv = k.project(p)
    np.testing.assert_allclose(k.rays(uv) * p[:, 2:], p, atol=1e-12)
    np.testing.assert_allclose(k.K @ p[0] / p[0, 2], [*uv[0], 1.0])


def test_bad_intrinsics_are_one_line_errors(tmp_path):
    with pytest.raises(PlannerError, match="neither fx,fy,cx,cy"):
        parse_intrinsics("600,600,319.5")
    with pytest.raises(PlannerError, match="positive"):
        parse_intrinsics("0,600,319.5,239.5")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(PlannerError, match="not JSON"):
        parse_intrinsics(str(bad))
    bad.write_text(json.dumps({"fx": 600, "fy": 600, "cx": 300}))
    with pytest.raises(PlannerError, match="missing key"):
        parse_intrinsics(str(bad))
    bad.write_text(json.dumps({"fx": "six", "fy": 600, "cx": 300, "cy": 200}))
    with pytest.raises(PlannerError, match="must be a number"):
        parse_intrinsics(str(bad))


def test_depth_files_and_invalid_readings(tmp_path):
    metres = np.full((20, 30), 0.75, np.float32)
    metres[0, 0], metres[1, 1], metres[2, 2], metres[3, 3] = 0.0, np.nan, -1.0, np.inf
    np.save(tmp_path / "d.npy", metres[..., None])
    from_npy = read_depth(tmp_path / "d.npy")
    assert from_npy.shape == (20, 30) and from_npy.dtype == np.float32
    assert np.isnan(from_npy[[0, 1, 2, 3], [0, 1, 2, 3]]).all()
    assert np.isfinite(from_npy).sum() == 20 * 30 - 4
    cv2.imwrite(
        str(tmp_path / "d.png"), np.where(np.isfinite(metres), metres * 1000, 0).astype(np.uint16)
    )
    from_png = read_depth(tmp_path / "d.png")
    assert from_png[5, 5] == pytest.approx(0.75) and np.isnan(from_png[0, 0])
    deci = np.full((20, 30), 7500, np.uint16)
    cv2.imwrite(str(tmp_path / "deci.png"), deci)
    assert read_depth(tmp_path / "deci.png", 1e-4)[4, 4] == pytest.approx(0.75)
    cv2.imwrite(str(tmp_path / "rgb.png"), np.zeros((20, 30, 3), np.uint8))
    with pytest.raises(PlannerError, match="16-bit single-channel"):
        read_depth(tmp_path / "rgb.png")
    with pytest.raises(PlannerError, match="no such file"):
        read_depth(tmp_path / "nope.npy")
    with pytest.raises(PlannerError, match="no valid pixel"):
        as_depth(np.zeros((20, 30)))
    with pytest.raises(PlannerError, match=r"shape \(H, W\)"):
        as_depth(np.zeros((20, 30, 2)))


def test_ransac_finds_the_plane_among_outliers():
    rng = np.random.default_rng(3)
    normal = np.array([0.1, -0.4, -1.0])
    normal /= np.linalg.norm(normal)
    e1 = np.cross(normal, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    on = (
        -0.7 * normal
        + rng.uniform(-0.3, 0.3, (3000, 1)) * e1
        + rng.uniform(-0.3, 0.3, (3000, 1)) * e2
    )
    on += 0.001 * rng.standard_normal(on.shape) * normal
    off = rng.uniform([-0.3, -0.3, 0.3], [0.3, 0.3, 0.6], (1500, 3))  # 33 % clutter
    plane = fit_support_plane(np.vstack([on, off]), seed=0)
    assert np.degrees(np.arccos(plane.normal_opt @ normal)) < 0.2
    assert plane.offset_m == pytest.approx(0.7, abs=0.0005)
    assert plane.residual_m < 0.0015 and plane.inlier_fraction > 0.6
    again = fit_support_plane(np.vstack([on, off]), seed=0)
    assert np.array_equal(again.normal_opt, plane.normal_opt)
    np.testing.assert_allclose(plane.to_cam(plane.to_plane(on[:5])), on[:5], atol=1e-12)
    np.testing.assert_allclose(plane.heights(on), plane.to_plane(on)[:, 2], atol=1e-6)
