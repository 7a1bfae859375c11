"""Paths a user gives, checked before any work: their kind, their suffix, writability.

Commands call these first, before the first episode, render or plan, so that a bad path
is one line and exit 2 at once instead of an error after minutes of work:

- `input_file`: an existing regular file that can be read. A directory, a FIFO (reading
  one blocks until a writer comes), a device or a socket is refused without opening it.
- `output_file`: a file symgrasp may write: when it exists, a regular file (never a
  directory, FIFO or device: the atomic rename of `symgrasp.sim.atomic` would replace the
  node itself); its folder, or the nearest folder above it that exists, must be a
  directory symgrasp can create files in (probed by creating and removing a hidden file:
  permissions, read-only mounts and ACLs all show).
- `output_dir`: the same for a folder of outputs.

Nothing here imports mujoco.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from symgrasp.sim.errors import SimError


class PathError(SimError):
    """A path the user gave cannot be used: missing, of the wrong kind, not writable."""


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def input_file(path: str | Path, what: str = "input file") -> Path:
    """``path`` if it is an existing, readable regular file.

    Args:
        path: the file.
        what: how the message names it ("results file", "image", ...).

    Raises:
        PathError: missing, a directory, a FIFO, a device, a socket, or unreadable.
    """
    path = Path(path)
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise PathError(f"{what} {path}: no such file") from None
    except OSError as err:
        raise PathError(f"{what} {path}: {err.strerror}") from None
    if not stat.S_ISREG(mode):
        raise PathError(f"{what} {path} is {_kind(mode)}, not a regular file")
    if not os.access(path, os.R_OK):
        raise PathError(f"{what} {path}: no permission to read it")
    return path


def output_file(path: str | Path, what: str = "output", suffix: str | None = None) -> Path:
    """``path`` if symgrasp can write a file there (module doc).

    Args:
        path: the file to write (it may exist: it is replaced when the work is done).
        what: how the message names it ("--out", "--record", ...).
        suffix: the suffix it must end in (any case), e.g. ".mp4"; None for any.

    Raises:
        PathError: a wrong suffix, an existing non-regular file, a folder that is a file,
            or a folder symgrasp cannot create files in.
    """
    path = Path(path)
    if suffix is not None and path.suffix.lower() != suffix.lower():
        raise PathError(f"{what} {str(path)!r} does not end in {suffix}")
    try:
        mode = path.stat().st_mode
    except (FileNotFoundError, NotADirectoryError):  # the folder check names the cause
        mode = None
    except OSError as err:
        raise PathError(f"{what} {path}: {err.strerror}") from None
    if mode is not None and not stat.S_ISREG(mode):
        raise PathError(f"{what} {path} is {_kind(mode)}, not a file symgrasp can write")
    _check_folder(path.parent, what, path)
    return path


def output_dir(path: str | Path, what: str = "output folder") -> Path:
    """``path`` if symgrasp can create it (or files in it, when it exists).

    Raises:
        PathError: an existing path that is not a directory, or a folder symgrasp cannot
            create files in.
    """
    path = Path(path)
    try:
        mode = path.stat().st_mode
    except (FileNotFoundError, NotADirectoryError):
        mode = None
    except OSError as err:
        raise PathError(f"{what} {path}: {err.strerror}") from None
    if mode is not None and not stat.S_ISDIR(mode):
        kind = "a file" if stat.S_ISREG(mode) else _kind(mode)
        raise PathError(f"{what} {path} is {kind}, not a folder")
    _check_folder(path if mode is not None else path.parent, what, path)
    return path


def _check_folder(folder: Path, what: str, target: Path) -> None:
    """The nearest existing folder at or above ``folder`` must take new files."""
    folder = Path(os.path.abspath(folder))
    while True:
        try:
            mode = folder.stat().st_mode
            break
        except (FileNotFoundError, NotADirectoryError):
            if folder.parent == folder:
                raise PathError(f"{what} {target}: no folder to write it in") from None
            folder = folder.parent
        except OSError as err:
            raise PathError(f"{what} {target}: {err.strerror} ({folder})") from None
    if not stat.S_ISDIR(mode):
        raise PathError(f"{what} {target}: {folder} is a file, not a folder")
    probe = folder / f".symgrasp-probe.{os.getpid()}"
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        return  # a probe of ours from a moment ago: the folder takes files
    except OSError as err:
        raise PathError(f"{what} {target}: cannot write in {folder} ({err.strerror})") from None
    os.close(fd)
    os.unlink(probe)
