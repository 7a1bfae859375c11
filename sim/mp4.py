"""H.264 MP4 files and their PNG thumbnails.

The writer pipes RGB frames to the ffmpeg binary bundled with imageio-ffmpeg and encodes
them with libx264 in yuv420p with ``-movflags +faststart``, which is what browsers play.
Frame sizes must be even (yuv420p halves the chroma resolution in both directions).

Files must end in ``.mp4`` (`mp4_path`): that is the container written, whatever the name
says. The writer is atomic (`symgrasp.sim.atomic`): ffmpeg writes a hidden temporary file
beside the destination, renamed onto it only when the video is complete (`commit`), so a
render that fails or is interrupted leaves an existing file of that name as it was.
ffmpeg starts at the first frame, so a writer that never gets one leaves no file; a writer
left by an exception (the ``with`` block raised) deletes its temporary file; ffmpeg logs
errors only (no banner or statistics on stderr), and a failure of ffmpeg is one line.
"""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path
from types import TracebackType
from typing import IO

import cv2
import imageio_ffmpeg
import numpy as np

from symgrasp.sim.atomic import StagedFile, staged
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
    """Streams RGB frames of one fixed size into an H.264 MP4 file, atomically.

    Use as a context manager (the file is put in place when the block ends normally), or
    call `finish` and `commit` (to put it in place with other files) and `discard`;
    `write` takes uint8 arrays of shape (height, width, 3).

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
        self._staged: StagedFile | None = None
        self._log: IO[bytes] | None = None

    def _start(self) -> None:
        self._staged = StagedFile(self.path)
        self._log = tempfile.TemporaryFile()  # noqa: SIM115  (ffmpeg's stderr, read back)
        self._gen = imageio_ffmpeg.write_frames(
            str(self._staged.tmp),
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
        saved = os.dup(2)  # ffmpeg inherits stderr when it starts, here: give it the log
        os.dup2(self._log.fileno(), 2)
        try:
            self._ffmpeg(lambda: self._gen.send(None))
        finally:
            os.dup2(saved, 2)
            os.close(saved)

    def _ffmpeg(self, step) -> None:
        """Runs one step of ffmpeg; its failure is one line naming the file and the last
        thing ffmpeg said (its own log is kept off the terminal)."""
        try:
            step()
        except (OSError, RuntimeError, StopIteration) as err:
            said = [line for line in self._said() if line]
            first = str(err).strip().splitlines()
            reason = said[-1] if said else first[0] if first else type(err).__name__
            raise VideoError(f"cannot write video {self.path}: ffmpeg failed ({reason})") from None

    def _said(self) -> list[str]:
        """ffmpeg's log lines, each without its ``[muxer @ 0x...]`` prefix."""
        if self._log is None:
            return []
        self._log.seek(0)
        text = self._log.read().decode("utf-8", errors="replace")
        return [re.sub(r"^(\[[^]]*\]\s*)+", "", line).strip() for line in text.splitlines()]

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
        self._ffmpeg(lambda: self._gen.send(np.ascontiguousarray(frame_rgb)))
        self.frames_written += 1

    def finish(self) -> None:
        """Ends the encoding (ffmpeg writes the index at the front: faststart) into the
        temporary file; nothing is in place until `commit`."""
        if self._gen is not None:
            gen, self._gen = self._gen, None
            self._ffmpeg(gen.close)

    def commit(self) -> None:
        """Puts the finished video in place (replacing a file of that name); without a
        frame there is no file."""
        self.finish()
        if self._staged is not None:
            self._staged.commit()
            self._staged = None
        if self._log is not None:
            self._log.close()
            self._log = None

    def close(self) -> None:
        """Finishes the file and puts it in place (`finish`, then `commit`)."""
        self.commit()

    def discard(self) -> None:
        """Stops ffmpeg and deletes the temporary file (after an error); a file that was
        at the path before is left as it was."""
        try:
            self.finish()
        except Exception:  # the file is thrown away; the first error stands
            self._gen = None
        if self._staged is not None:
            self._staged.discard()
            self._staged = None
        if self._log is not None:
            self._log.close()
            self._log = None

    def __enter__(self) -> Mp4Writer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        try:
            if exc_type is None:
                self.close()
        finally:
            self.discard()  # nothing left to delete after a commit


def write_png(path: str | Path, frame_rgb: np.ndarray) -> None:
    """Writes one RGB frame as a PNG file at ``path`` as it is (no staging: for a staged
    temporary path, or through `write_thumbnail`)."""
    if not cv2.imwrite(str(path), cv2.cvtColor(frame_rgb, cv2.COLOR_RGB2BGR)):
        raise VideoError(f"cannot write the PNG file {path}")


def write_thumbnail(path: str | Path, frame_rgb: np.ndarray) -> Path:
    """Writes one RGB frame as a PNG file, atomically, and returns its path."""
    with staged(path) as tmp:
        write_png(tmp, frame_rgb)
    return Path(path)


def thumbnail_path(video_path: str | Path) -> Path:
    """The thumbnail belonging to a video: same name, ``.png``."""
    return Path(video_path).with_suffix(".png")
