"""Atomic outputs: every file symgrasp writes is staged beside its destination and renamed
into place only when complete.

A `StagedFile` is a temporary name in the destination's folder (hidden, the same suffix, so
that writers choosing the format by extension, OpenCV, matplotlib and ffmpeg, write the
right one); `commit` fsyncs it and renames it onto the destination (``os.replace``: atomic
on one file system), `discard` deletes it. `staged` and `staged_files` are the context
managers the writers use: whatever leaves the block early (an error, Ctrl-C, SIGTERM)
discards the staged files, so the destination is either the previous file, untouched, or
the new one, whole. Nothing here imports mujoco: `symgrasp plan` writes through it too.

A process killed outright (SIGKILL, power loss) can leave a hidden ``.NAME.PID.XXXX.tmp``
file beside the destination; the destination itself is never half-written.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

TMP_MARK = ".tmp"  # in every staged name: ".<stem>.<pid>.<token>.tmp<suffix>"


class StagedFile:
    """A file written under a temporary name beside ``path``, renamed onto it on `commit`.

    Args:
        path: the destination; its folder is created when missing.

    Attributes:
        path: the destination.
        tmp: the temporary file to write (in the same folder, hidden, same suffix).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        token = f"{os.getpid()}.{secrets.token_hex(3)}"
        self.tmp = self.path.with_name(f".{self.path.stem}.{token}{TMP_MARK}{self.path.suffix}")

    def commit(self) -> Path:
        """Flushes the staged file to disk and renames it onto the destination.

        Raises:
            FileNotFoundError: nothing was written to `tmp`.
        """
        fd = os.open(self.tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(self.tmp, self.path)
        return self.path

    def discard(self) -> None:
        """Deletes the staged file (the destination is left as it was)."""
        with contextlib.suppress(OSError):
            self.tmp.unlink(missing_ok=True)


@contextlib.contextmanager
def staged(path: str | Path) -> Iterator[Path]:
    """A temporary path to write ``path``'s new content to, renamed onto it when the block
    ends normally and deleted when anything (an exception, an interrupt) leaves it early."""
    with staged_files(path) as (tmp,):
        yield tmp


@contextlib.contextmanager
def staged_files(*paths: str | Path) -> Iterator[tuple[Path, ...]]:
    """Several files written together (a video and its thumbnail): the temporary paths, all
    renamed into place when the block ends normally, all deleted when it does not."""
    files = [StagedFile(path) for path in paths]
    try:
        yield tuple(f.tmp for f in files)
        for f in files:
            f.commit()
    finally:
        for f in files:
            f.discard()  # after a commit there is nothing left to delete


def write_text(path: str | Path, text: str) -> Path:
    """Writes ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with staged(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Writes ``data`` to ``path`` atomically; returns the path."""
    with staged(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)
