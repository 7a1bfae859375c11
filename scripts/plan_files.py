"""The files of `symgrasp plan`: the photo it reads and the pictures it writes.

The photo must be a regular file (a FIFO is refused unopened) of at most ``max_pixels``
pixels (from its header where Pillow reads it, so a huge file is not decoded first),
decoded by OpenCV as RGB. A picture's path is checked before planning (`png_path`) and the
picture written atomically (`write_png`, `symgrasp.sim.atomic`). Never imports mujoco.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from symgrasp.planner.errors import PlannerError
from symgrasp.sim.atomic import staged
from symgrasp.sim.paths import input_file, output_file

MAX_PIXELS = 40_000_000  # default --max-pixels: a 40-megapixel photo
MAX_PIXELS_LIMIT = 2**30  # OpenCV's own decoding limit


def read_image(path: Path, max_pixels: int = MAX_PIXELS) -> np.ndarray:
    """RGB uint8 image (H, W, 3) from a file; PlannerError naming the cause otherwise.

    Raises:
        PlannerError: no such file, not a regular file, more than ``max_pixels`` pixels
            (checked from the header before decoding where Pillow reads it), or not an
            image OpenCV decodes.
    """
    input_file(path, "image")
    size = _header_size(path)
    if size is not None:
        _check_pixels(path, *size, max_pixels)
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise PlannerError(f"cannot read image {str(path)!r}: not an image file OpenCV can decode")
    _check_pixels(path, bgr.shape[1], bgr.shape[0], max_pixels)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def _header_size(path: Path) -> tuple[int, int] | None:
    """(width, height) from the image's header (Pillow reads only that), or None."""
    try:
        from PIL import Image
    except ImportError:
        return None
    try:
        with Image.open(path) as image:
            return image.size
    except Exception:  # not a format Pillow knows, or a bomb it refuses: OpenCV decides
        return None


def _check_pixels(path: Path, width: int, height: int, max_pixels: int) -> None:
    if width * height > max_pixels:
        raise PlannerError(
            f"image {str(path)!r} is {width}x{height} = {width * height:,} pixels, over "
            f"--max-pixels {max_pixels:,}: scale it down or raise --max-pixels"
        )


def png_path(path: Path) -> Path:
    """``path`` checked: a PNG file name symgrasp can write (before planning)."""
    if path.suffix.lower() != ".png":
        raise PlannerError(f"pictures are written as PNG: {str(path)!r} does not end in .png")
    return output_file(path, "picture")


def write_png(path: Path, image_rgb: np.ndarray) -> None:
    with staged(png_path(path)) as tmp:
        if not cv2.imwrite(str(tmp), cv2.cvtColor(image_rgb, cv2.COLOR_RGB2BGR)):
            raise PlannerError(f"cannot write {str(path)!r}")
