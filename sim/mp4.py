"""H.264 MP4 files and their PNG thumbnails.

The writer pipes RGB frames to the ffmpeg binary bundled with imageio-ffmpeg and encodes
them with libx264 in yuv420p with ``-movflags +faststart``, which is what browsers play.
Frame sizes must be even (yuv420p halves the chroma resolution in both directions).

Files must end in ``.mp4`` (`mp4_path`): that is the container written, whatever the name
says. ffmpeg starts at the first frame, so a writer that never gets one leaves no file;
a writer left by an exception (the ``with`` block raised) deletes its partial file, and
ffmpeg logs errors only (no banner or statistics on stderr).
"""

from __future__ import annotations

from pathlib import Path
from types import TracebackType

import cv2
import imageio_ffmpeg
import numpy as np

from symgrasp.sim.errors import SimError


class VideoError(SimError):
    """A video cannot be written: bad frame size or shape, or ffmpeg failed."""


def mp4_path(path: str | Path) -> Path:
    """The path, checked to end in ``.mp4`` (any case).

    Raises:
        VideoError: for any other suffix (one line naming the path).
    """
    path = Path(path)
    if path.suffix.lower() != ".mp4":
        raise VideoError(f"videos are written as H.264 MP4: {str(path)!r} does not end in .mp4")
    return path


class Mp4Writer:
    """Streams RGB frames of one fixed size into an H.264 MP4 file.

    Use as a context manager; `write` takes uint8 arrays of shape (height, width, 3).

    Args:
        path: output file ending in ``.mp4`` (its folder is created).
        size: (width, height) [px], both even.
        fps: frames per second.
    """

    def __init__(self, path: str | Path, size: tuple[int, int], fps: float = 30.0) -> None:
        width, height = size
        if width <= 0 or height <= 0 or width % 2 or height % 2:
            raise VideoError(f"video size must be positive and even, got {width}x{height}")
        if not fps > 0:
            raise VideoError(f"video fps must be positive, got {fps}")
        self.path = mp4_path(path)
        self.size = (int(width), int(height))
        self.fps = float(fps)
        self.frames_written = 0
        self._gen = None

    def _start(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._gen = imageio_ffmpeg.write_frames(
            str(self.path),
            self.size,
            fps=self.fps,
            codec="libx264",
            pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p",
            macro_block_size=2,
            quality=None,
            ffmpeg_log_level="error",
            output_params=["-crf", "23", "-preset", "veryfast", "-movflags", "+faststart"],
        )
        self._gen.send(None)

    def write(self, frame_rgb: np.ndarray) -> None:
        """Appends one frame, uint8 array of shape (height, width, 3)."""
        width, height = self.size
        if frame_rgb.shape != (height, width, 3) or frame_rgb.dtype != np.uint8:
            raise VideoError(
                f"frame must be uint8 of shape ({height}, {width}, 3), got "
                f"{frame_rgb.dtype} {frame_rgb.shape}"
            )
        if self._gen is None:
            self._start()
        self._gen.send(np.ascontiguousarray(frame_rgb))
        self.frames_written += 1

    def close(self) -> None:
        """Finishes the file (ffmpeg writes the index at the front: faststart); without a
        frame there is no file."""
        if self._gen is not None:
            self._gen.close()
            self._gen = None

    def discard(self) -> None:
        """Stops ffmpeg and deletes the partial file (after an error)."""
        try:
            self.close()
        except Exception:  # the file is thrown away; the first error stands
            self._gen = None
        self.path.unlink(missing_ok=True)

    def __enter__(self) -> Mp4Writer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.discard()


def write_thumbnail(path: str | Path, frame_rgb: np.ndarray) -> Path:
    """Writes one RGB frame as a PNG file and returns its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), cv2.cvtColor(frame_rgb, cv2.COLOR_RGB2BGR)):
        raise VideoError(f"cannot write thumbnail {path}")
    return path


def thumbnail_path(video_path: str | Path) -> Path:
    """The thumbnail belonging to a video: same name, ``.png``."""
    return Path(video_path).with_suffix(".png")
