"""sRGB to CIE L*a*b* (`symgrasp.planner.colour_lab`) against published values of the sRGB
primaries under D65 and against OpenCV's table-interpolated conversion."""

import cv2
import numpy as np
import pytest

from symgrasp.planner.colour_lab import rgb_to_lab

# sRGB colours and their L*a*b* (D65), as tabulated by B. Lindbloom's colour calculator
KNOWN = {
    (0.0, 0.0, 0.0): (0.0, 0.0, 0.0),
    (1.0, 1.0, 1.0): (100.0, 0.0, 0.0),
    (1.0, 0.0, 0.0): (53.2408, 80.0925, 67.2032),
    (0.0, 1.0, 0.0): (87.7347, -86.1827, 83.1793),
    (0.0, 0.0, 1.0): (32.2970, 79.1875, -107.8602),
    (0.5, 0.5, 0.5): (53.3890, 0.0, 0.0),
}


def test_primaries_and_greys_have_their_published_lab():
    rgb = np.array(list(KNOWN), dtype=np.float32).reshape(1, -1, 3)
    lab = rgb_to_lab(rgb)[0]
    assert lab == pytest.approx(np.array(list(KNOWN.values())), abs=0.01)


def test_random_colours_agree_with_opencv_within_its_table_interpolation():
    rgb = np.random.default_rng(0).random((60, 80, 3)).astype(np.float32)
    difference = np.abs(rgb_to_lab(rgb) - cv2.cvtColor(rgb, cv2.COLOR_RGB2Lab)).reshape(-1, 3)
    assert difference.max(axis=0) == pytest.approx([0.0, 0.0, 0.0], abs=0.8)
    assert np.median(difference) < 0.1
