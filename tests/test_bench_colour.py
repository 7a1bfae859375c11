"""Colour alone on a bench (`symgrasp.planner.support_surface` through `plan_image`): a board
among clutter at the frame's edges holds the objects; without a board, or with the
objects only at its edge, the error says what was (not) found."""

import cv2
import numpy as np
import pytest

from symgrasp.planner.pipeline import plan_image
from symgrasp.scripts.cli import main
from symgrasp.sim import synthetic as syn
from symgrasp.sim.synthetic_bench import ON_BOARD, bench_photo


def _png(folder, image):
    path = folder / "bench.png"
    cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    return path


def test_objects_on_a_board_among_clutter():
    result = plan_image(bench_photo(), all_objects=True)
    assert result.method == "support"
    assert [o.partly_visible for o in result.objects] == [False, False]
    for obj in result.objects:
        errors = [syn.distance_to_outline(obj.silhouette.boundary, t).mean() for t in ON_BOARD]
        assert min(errors) < 1.0
        assert obj.grasps
    ellipse = min(result.objects, key=lambda o: abs(o.silhouette.area - np.pi * 70 * 40))
    assert ellipse.grasps[0].width == pytest.approx(80.0, abs=1.5)  # the minor axis


def test_it_says_when_no_support_holds_an_object(tmp_path, capsys):
    # the objects only half on the board: no region encloses one
    edge = [syn.ellipse_outline((110.0, 240.0), (60.0, 35.0), 0.0)]
    assert main(["plan", str(_png(tmp_path, bench_photo(edge)))]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("symgrasp plan: no object found")
    assert "no support surface found: no colour region" in err and "encloses an object" in err
