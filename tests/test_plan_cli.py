"""`symgrasp plan`: output, JSON document, figures, and exit status 2 on each bad input."""

import json

import cv2
import numpy as np
import pytest

from symgrasp.scripts.cli import main
from symgrasp.sim import synthetic as syn

GRASP_FIELDS = {
    "rank": int,
    "kind": str,
    "p1": list,
    "p2": list,
    "s1": float,
    "s2": float,
    "width": float,
    "mu_required": float,
    "accessible": bool,
    "reason": str,
    "compressive": bool,
}
OBJECT_FIELDS = {
    "index": int,
    "partly_visible": bool,
    "area_px": float,
    "centroid_px": list,
    "contour": dict,
    "grasps": list,
    "holes": list,
}


def _write(path, outlines, colours):
    image = syn.render(outlines, colours, syn.SceneStyle(noise_sigma=5.0, gradient=0.2), seed=7)
    cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    return path


@pytest.fixture
def ellipse_png(tmp_path):
    outline = syn.ellipse_outline((320.0, 240.0), (120.0, 75.0), 0.3)
    return _write(tmp_path / "ellipse.png", [outline], [(40, 90, 210)])


def _validate(doc):
    assert set(doc) == {"image", "method", "mu", "gripper", "objects"}
    assert isinstance(doc["image"]["width"], int) and isinstance(doc["image"]["height"], int)
    assert doc["method"] in ("silhouette", "snake")
    for obj in doc["objects"]:
        for field, kind in OBJECT_FIELDS.items():
            assert isinstance(obj[field], kind), field
        contour = obj["contour"]
        cps = np.asarray(contour["control_points"])
        assert cps.shape == (contour["n_spans"], 2)
        assert np.asarray(contour["polyline"]).shape[1] == 2
        grasps = obj["grasps"] + [g for hole in obj["holes"] for g in hole["grasps"]]
        for hole in obj["holes"]:
            assert set(hole) == {"contour", "grasps"}
            assert np.asarray(hole["contour"]["polyline"]).shape[1] == 2
        for grasp in grasps:
            for field, kind in GRASP_FIELDS.items():
                assert isinstance(grasp[field], kind), field
            assert grasp["kind"] in ("1", "2a", "2s")
            assert len(grasp["p1"]) == len(grasp["p2"]) == 2
            assert grasp["stability"] is None or isinstance(grasp["stability"], float)


def test_json_document(ellipse_png, capsys):
    assert main(["plan", str(ellipse_png), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    _validate(doc)
    assert doc["image"] == {"path": str(ellipse_png), "width": 640, "height": 480}
    (obj,) = doc["objects"]
    assert obj["area_px"] == pytest.approx(np.pi * 120 * 75, rel=0.01)
    np.testing.assert_allclose(obj["centroid_px"], [320.0, 240.0], atol=0.5)
    best = obj["grasps"][0]
    assert best["kind"] == "1" and best["width"] == pytest.approx(150.0, abs=1.0)
    # The polyline lies on the outline.
    truth = syn.ellipse_outline((320.0, 240.0), (120.0, 75.0), 0.3)
    assert syn.distance_to_outline(np.asarray(obj["contour"]["polyline"]), truth).mean() < 0.5


def test_snake_gripper_and_figures(tmp_path, capsys):
    outlines = [
        syn.ellipse_outline((200.0, 240.0), (90.0, 60.0), 0.0),
        syn.ellipse_outline((470.0, 240.0), (60.0, 40.0), 1.0),
    ]
    png = _write(tmp_path / "two.png", outlines, [(40, 90, 210), (230, 230, 230)])
    overlay, cspace = tmp_path / "out" / "overlay.png", tmp_path / "cspace.png"
    argv = ["plan", str(png), "--snake", "--all-objects", "--json", "--mu", "0.3"]
    argv += ["--jaw-thickness", "6", "--max-opening", "150", "--overlay", str(overlay)]
    argv += ["--cspace", str(cspace)]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    _validate(doc)
    assert doc["method"] == "snake" and doc["mu"] == 0.3
    assert doc["gripper"]["jaw_thickness"] == 6.0 and doc["gripper"]["max_opening"] == 150.0
    big, small = doc["objects"]
    # The big ellipse's major axis (180 px) does not fit a 150 px opening; its minor does.
    assert any(not g["accessible"] and "too wide" in g["reason"] for g in big["grasps"])
    assert big["grasps"][0]["accessible"] and small["grasps"][0]["accessible"]
    drawn = cv2.imread(str(overlay))
    assert drawn.shape == (480, 640, 3)
    assert not np.array_equal(drawn, cv2.imread(str(png)))
    assert cv2.imread(str(cspace)) is not None


def test_text_summary(ellipse_png, capsys):
    assert main(["plan", str(ellipse_png)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("640x480 px, outline by silhouette")
    assert "type 1" in out


def _error(argv, capsys):
    status = main(argv)
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert len(err.splitlines()) == 1 and err.startswith("symgrasp plan: ")
    return err


def test_missing_and_unreadable_files(tmp_path, capsys):
    assert "no such file" in _error(["plan", str(tmp_path / "nope.png")], capsys)
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"this is not a PNG")
    assert "not an image file" in _error(["plan", str(junk)], capsys)


def test_image_without_object(tmp_path, capsys):
    png = _write(tmp_path / "table.png", [], [])
    assert "no object found in the image" in _error(["plan", str(png)], capsys)
    assert "no object found in the image" in _error(["plan", str(png), "--snake"], capsys)


def test_object_without_grasp(ellipse_png, capsys):
    err = _error(["plan", str(ellipse_png), "--mu", "0"], capsys)
    assert "no grasp on the object" in err and "mu = 0" in err
    err = _error(["plan", str(ellipse_png), "--max-opening", "100"], capsys)
    assert "none accessible" in err and "too wide" in err


def test_only_partly_visible_object(tmp_path, capsys):
    png = _write(
        tmp_path / "cut.png", [syn.ellipse_outline((10.0, 240.0), (90.0, 60.0), 0.0)], [(9, 9, 9)]
    )
    assert "touches the image border" in _error(["plan", str(png)], capsys)


def test_bad_gripper_option(ellipse_png, capsys):
    err = _error(["plan", str(ellipse_png), "--jaw-thickness", "-1"], capsys)
    assert "--jaw-thickness: must be a positive number" in err


@pytest.fixture
def ring_png(tmp_path):
    outlines = [syn.ellipse_outline((320.0, 240.0), (r, r), 0.0) for r in (150.0, 90.0)]
    image = syn.render(outlines, [(30, 30, 200), syn.SceneStyle().table_rgb])
    path = tmp_path / "ring.png"
    cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    return path


def test_ring_hole_in_json_text_and_overlay(ring_png, ellipse_png, tmp_path, capsys):
    assert main(["plan", str(ring_png), "--json", "--jaw-depth", "8"]) == 0
    doc = json.loads(capsys.readouterr().out)
    _validate(doc)
    (obj,) = doc["objects"]
    assert obj["grasps"] and all(g["compressive"] for g in obj["grasps"])
    (hole,) = obj["holes"]
    polyline = np.asarray(hole["contour"]["polyline"])
    np.testing.assert_allclose(np.linalg.norm(polyline - [320, 240], axis=1), 90.0, atol=0.2)
    assert hole["grasps"]
    for g in hole["grasps"]:
        assert not g["compressive"] and g["kind"] == "1"
        assert g["width"] == pytest.approx(180.0, abs=0.3)
        # 8 px pads: sagitta 0.09 px, within the 0.16 px tolerance: on the contacts
        assert g["accessible"], g["reason"]
    overlay = tmp_path / "ring_overlay.png"
    assert main(["plan", str(ring_png), "--overlay", str(overlay)]) == 0
    assert "hole 0: 12 expansive grasp(s)" in capsys.readouterr().out
    drawn = cv2.cvtColor(cv2.imread(str(overlay)), cv2.COLOR_BGR2RGB).astype(int)
    magenta = np.all(np.abs(drawn - [230, 0, 230]) < 40, axis=2)
    assert magenta[150:331, 230:411].sum() > 200  # the expansive grasps inside the hole
    assert magenta.sum() == magenta[140:341, 220:421].sum()  # and nowhere else
    assert main(["plan", str(ellipse_png), "--json"]) == 0
    (obj,) = json.loads(capsys.readouterr().out)["objects"]
    assert obj["holes"] == []


def test_plan_loads_no_simulator_scipy_or_matplotlib(ellipse_png):
    """`symgrasp plan` on a 640 x 480 image imports only what planning needs: no mujoco,
    dm_control or matplotlib, and no scipy (scipy.signal, .spatial and .ndimage cost the
    process 0.6 s of imports; the planner does their few jobs in NumPy)."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from symgrasp.scripts.cli import main\n"
        f"assert main(['plan', {str(ellipse_png)!r}]) == 0\n"
        "heavy = ('mujoco', 'dm_control', 'matplotlib', 'scipy')\n"
        "print(sorted(m for m in heavy if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"
