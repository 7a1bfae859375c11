"""Colour alone on a bench (`symgrasp.planner.support_surface` through `plan_image`): a board
among clutter at the frame's edges holds the objects; without a board, or with the
objects only at its edge, the error says what was (not) found."""

import cv2
import numpy as np
import pytest

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.pipeline import plan_image
from symgrasp.scripts.cli import main
from symgrasp.sim import synthetic as syn

BOARD = np.array([[110.0, 90.0], [540.0, 70.0], [560.0, 400.0], [90.0, 410.0]])
ON_BOARD = [
    syn.ellipse_outline((250.0, 230.0), (70.0, 40.0), 0.4),
    syn.blob_outline((420.0, 260.0), 55.0, [(3, 0.08, 0.5)]),
]
STYLE = syn.SceneStyle(table_rgb=(70.0, 70.0, 75.0), noise_sigma=4.0, gradient=0.2)


def _clutter(seed: int = 4):
    """Blobs of random colours on every edge of the frame, cut by it."""
    rng = np.random.default_rng(seed)
    outlines, colours = [], []
    for k in range(16):
        t = rng.uniform(0, 1)
        centre = [(t * 640, 0), (640, t * 480), (t * 640, 480), (0, t * 480)][k % 4]
        harmonics = [(2, 0.1, rng.uniform(0, 6)), (3, 0.05, 1.0)]
        outlines.append(syn.blob_outline(centre, rng.uniform(50, 95), harmonics, rng.uniform(0, 6)))
        colours.append(tuple(rng.uniform(20, 235, 3)))
    return outlines, colours


def _scene(objects):
    outlines, colours = _clutter()
    outlines += [BOARD, *objects]
    colours += [(190, 160, 120), *[(40, 90, 200), (200, 50, 40)][: len(objects)]]
    return syn.render(outlines, colours, STYLE, seed=3)


def _png(folder, image):
    path = folder / "bench.png"
    cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    return path


def test_objects_on_a_board_among_clutter():
    result = plan_image(_scene(ON_BOARD), all_objects=True)
    assert result.method == "support"
    assert [o.partly_visible for o in result.objects] == [False, False]
    for obj in result.objects:
        errors = [syn.distance_to_outline(obj.silhouette.boundary, t).mean() for t in ON_BOARD]
        assert min(errors) < 1.0
        assert obj.grasps
    ellipse = min(result.objects, key=lambda o: abs(o.silhouette.area - np.pi * 70 * 40))
    assert ellipse.grasps[0].width == pytest.approx(80.0, abs=1.5)  # the minor axis


def test_it_says_when_no_support_holds_an_object(tmp_path, capsys):
    outlines, colours = _clutter()
    clutter = syn.render(outlines, colours, STYLE, seed=3)
    with pytest.raises(PlannerError, match="no support surface found"):
        plan_image(clutter)
    edge = [syn.ellipse_outline((110.0, 240.0), (60.0, 35.0), 0.0)]  # half off the board
    with pytest.raises(PlannerError, match=r"no colour region .* encloses an object"):
        plan_image(_scene(edge))
    assert main(["plan", str(_png(tmp_path, clutter))]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "touches the image border" in err
    assert "no support surface found" in err
