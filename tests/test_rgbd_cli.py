"""`symgrasp plan COLOR --depth DEPTH --intrinsics ...`: the JSON document's metric fields,
the gripper in metres, the neighbours' check with --all-objects, and one-line errors."""

import json

import cv2
import numpy as np
import pytest

from symgrasp.scripts.cli import main
from symgrasp.sim.synthetic_depth import Box, Cylinder, PlaneScene, render_rgbd

CYLINDER = Cylinder((-0.05, 0.0), 0.025, 0.06)
BOX = Box((0.012, 0.0), (0.07, 0.04), 0.04, 1.5708)  # 17 mm from the cylinder
SCENE = PlaneScene(objects=(CYLINDER, BOX), tilt_deg=10.0, height_m=0.5)
GRASP_METRIC = {"center_m": list, "axis": list, "width_m": float, "approach_depth_m": float}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rgbd")
    color, depth, _ = render_rgbd(SCENE, noise_m=0.001, seed=2, supersample=1)
    cv2.imwrite(str(folder / "color.png"), cv2.cvtColor(color, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(folder / "depth.png"), np.round(depth * 1e4).astype(np.uint16))  # 0.1 mm
    k = SCENE.intrinsics
    (folder / "camera.json").write_text(
        json.dumps({"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy})
    )
    return folder


def _plan(files, capsys, *extra):
    argv = ["plan", str(files / "color.png"), "--depth", str(files / "depth.png")]
    argv += ["--depth-scale", "1e-4", "--intrinsics", str(files / "camera.json"), "--json"]
    assert main([*argv, *extra]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_document_in_pixels_and_metres(files, capsys):
    doc = _plan(files, capsys, "--all-objects", "--jaw-depth", "0.02", "--max-opening", "0.08")
    assert doc["method"] == "depth" and doc["camera_frame"] == "optical"
    assert doc["gripper"]["jaw_depth"] == 0.02 and doc["gripper"]["jaw_thickness"] == 0.015
    assert doc["intrinsics"] == {"fx": 600.0, "fy": 600.0, "cx": 319.5, "cy": 239.5}
    assert doc["depth"]["scale_m"] == 1e-4 and doc["depth"]["valid_fraction"] == 1.0
    assert np.dot(doc["plane"]["normal"], SCENE.normal_opt) > np.cos(np.radians(0.2))
    assert doc["plane"]["offset_m"] == pytest.approx(0.5, abs=0.001)
    assert len(doc["objects"]) == 2
    for obj in doc["objects"]:
        assert isinstance(obj["height_m"], float)
        assert np.asarray(obj["contour"]["polyline"]).shape[1] == 2  # pixels
        for g in obj["grasps"]:
            for field, kind in GRASP_METRIC.items():
                assert isinstance(g[field], kind), field
            assert len(g["center_m"]) == len(g["axis"]) == 3 and len(g["p1"]) == 2
            assert g["width"] > 10 * g["width_m"]  # pixels, metres
    cylinder = min(doc["objects"], key=lambda o: abs(o["height_m"] - CYLINDER.height))
    best = cylinder["grasps"][0]
    assert best["accessible"] and best["width_m"] == pytest.approx(0.05, abs=0.0015)
    truth = (SCENE.T_cam_plane @ [*CYLINDER.centre, best["top_m"] / 2, 1.0])[:3]
    assert np.linalg.norm(np.asarray(best["center_m"]) - truth) < 0.003
    # jaws closing along the line of the two objects would hit the box 17 mm away
    blocked = [g for g in cylinder["grasps"] if "blocked by neighbour" in g["reason"]]
    assert blocked and all(abs(np.dot(g["axis"], [1.0, 0.0, 0.0])) > 0.7 for g in blocked)


def test_text_summary_and_the_single_object(files, capsys):
    argv = ["plan", str(files / "color.png"), "--depth", str(files / "depth.png")]
    assert main([*argv, "--depth-scale", "0.0001", "--intrinsics", "600,600,319.5,239.5"]) == 0
    out = capsys.readouterr().out
    assert "outline by depth" in out and "mm high" in out and "mm below the top" in out


def _error(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    return err


def test_rgbd_errors_are_one_line(files, capsys):
    color, depth = str(files / "color.png"), str(files / "depth.png")
    assert "needs --intrinsics" in _error(["plan", color, "--depth", depth], capsys)
    assert "go with --depth" in _error(["plan", color, "--intrinsics", "1,1,1,1"], capsys)
    snake = ["plan", color, "--depth", depth, "--intrinsics", "600,600,319.5,239.5", "--snake"]
    assert "--snake" in _error(snake, capsys)
    wrong = ["plan", color, "--depth", color, "--intrinsics", "600,600,319.5,239.5"]
    assert "16-bit" in _error(wrong, capsys)
    small = files / "small.npy"
    np.save(small, np.full((10, 10), 0.5))
    mismatch = ["plan", color, "--depth", str(small), "--intrinsics", "600,600,319.5,239.5"]
    assert "registered" in _error(mismatch, capsys)
