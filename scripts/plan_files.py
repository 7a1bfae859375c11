"""The files of `symgrasp plan`: the photo it reads and the pictures it writes.

The photo must be a regular file (a FIFO is refused unopened) of at most ``max_pixels``
pixels (from its header where we or Pillow read it, so a huge file is not decoded first),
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
    """(width, height) from the image's header, or None (OpenCV decides): PNG and JPEG read
    here (importing Pillow costs a `symgrasp plan` process 40 to 80 ms), other formats by
    Pillow, which reads only the header."""
    with open(path, "rb") as file:
        head = file.read(24)
        if head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR":
            return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
        if head[:2] == b"\xff\xd8":
            return _jpeg_size(file)
    try:
        from PIL import Image
    except ImportError:
        return None
    try:
        with Image.open(path) as image:
            return image.size
    except Exception:  # not a format Pillow knows, or a bomb it refuses: OpenCV decides
        return None


_JPEG_FRAMES = {0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF}


def _jpeg_size(file) -> tuple[int, int] | None:
    """(width, height) of the JPEG's first frame header (SOFn), walking its segments."""
    file.seek(2)
    while True:
        byte = file.read(1)
        while byte == b"\xff":  # fill bytes before a marker
            byte = file.read(1)
        if not byte:
            return None
        marker = byte[0]
        if marker == 0x01 or 0xD0 <= marker <= 0xD8:  # markers without a length
            continue
        length = file.read(2)
        if len(length) < 2 or marker == 0xDA:  # the scan starts: no frame header before it
            return None
        if marker in _JPEG_FRAMES:
            frame = file.read(5)  # precision, height, width
            if len(frame) < 5:
                return None
            return int.from_bytes(frame[3:5], "big"), int.from_bytes(frame[1:3], "big")
        file.seek(int.from_bytes(length, "big") - 2, 1)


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
