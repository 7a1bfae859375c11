"""The photo's size read from its header (`symgrasp.scripts.plan_files._header_size`)
against the decoded image's shape."""

import cv2
import numpy as np
import pytest

from symgrasp.scripts.plan_files import _header_size


@pytest.mark.parametrize(
    ("suffix", "params"),
    [(".png", []), (".jpg", []), (".jpg", [cv2.IMWRITE_JPEG_PROGRESSIVE, 1]), (".bmp", [])],
)
def test_the_header_gives_the_decoded_size(tmp_path, suffix, params):
    rng = np.random.default_rng(3)
    for k, (h, w) in enumerate([(1, 1), (37, 1203), (480, 640), (1999, 17)]):
        path = tmp_path / f"{k}{suffix}"
        cv2.imwrite(str(path), rng.integers(0, 255, (h, w, 3), dtype=np.uint8), params)
        decoded = cv2.imread(str(path))
        assert _header_size(path) == (decoded.shape[1], decoded.shape[0])


def test_a_jpeg_header_behind_a_large_segment_and_a_truncated_one(tmp_path):
    """The frame header after a 6 kB application segment is found; a file that ends before
    any frame header gives None (OpenCV then decides)."""
    ok, jpeg = cv2.imencode(".jpg", np.zeros((45, 123, 3), np.uint8))
    assert ok
    jpeg = jpeg.tobytes()
    app = b"\xff\xe1" + (6002).to_bytes(2, "big") + b"x" * 6000
    (tmp_path / "app.jpg").write_bytes(jpeg[:2] + app + jpeg[2:])
    assert _header_size(tmp_path / "app.jpg") == (123, 45)
    (tmp_path / "cut.jpg").write_bytes(jpeg[:2] + app[:100])
    assert _header_size(tmp_path / "cut.jpg") is None
