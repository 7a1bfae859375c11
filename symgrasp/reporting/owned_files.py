"""Owned outputs: the files symgrasp wrote in a folder, so that it replaces or removes only
those, never a file of the user's.

Outputs whose names symgrasp derives (a results file's summary and plots beside it, a
report folder's index, plots and gallery) are written through `OwnedFolder`. Its manifest,
`MANIFEST` in the folder, names every file symgrasp wrote there with the SHA-256 of what
it wrote. A file is symgrasp's when the manifest names it and it still holds those bytes;
any other existing file (the user's, or one the user edited since) is never overwritten
or deleted: writing it is refused with one line (`OwnershipError`), and `check` says so
before any work.

Writes are atomic as a group (`symgrasp.sim.atomic`): every file of an update is staged
first; the manifest then accepts both the old and the new bytes of each, the staged
files are renamed into place, stale files of ours are removed, and the manifest is
written with the new bytes alone. A failure or a signal at any point leaves every file
either as it was or whole and new, and the manifest still recognises them. Updates of one
folder are serialised by an advisory lock on the folder (``fcntl.flock``).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path

from symgrasp.sim import atomic
from symgrasp.sim.errors import SimError

MANIFEST = ".symgrasp-files.json"


class OwnershipError(SimError):
    """A file symgrasp would replace or remove is not one it wrote."""


def _digest(path: Path) -> str | None:
    """SHA-256 of a regular file, None when there is none."""
    try:
        with path.open("rb") as f:
            return hashlib.file_digest(f, "sha256").hexdigest()
    except (FileNotFoundError, IsADirectoryError, NotADirectoryError):
        return None


class OwnedFolder:
    """A folder of outputs and the manifest of the files symgrasp wrote in it.

    Args:
        folder: the folder (created on the first update).
        what: how messages name it ("report folder", "results folder").
    """

    def __init__(self, folder: str | Path, what: str = "folder") -> None:
        self.folder = Path(folder)
        self.what = what

    @property
    def manifest_path(self) -> Path:
        return self.folder / MANIFEST

    def manifest(self) -> dict[str, list[str]]:
        """name -> the SHA-256 digests a file of ours there may have (empty when the
        manifest is missing or unreadable: then nothing there is ours)."""
        try:
            data = json.loads(self.manifest_path.read_text(encoding="utf-8"))
            files = data["files"]
            return {
                str(name): [str(d) for d in digests]
                for name, digests in files.items()
                if isinstance(digests, list)
            }
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            return {}

    def is_ours(self, name: str, manifest: dict[str, list[str]] | None = None) -> bool:
        """Whether ``name`` (relative to the folder) may be replaced or removed: there is
        no such file, or the manifest names it with its current bytes."""
        path = self.folder / name
        if not os.path.lexists(path):
            return True
        manifest = self.manifest() if manifest is None else manifest
        return name in manifest and _digest(path) in manifest[name]

    def check(self, names: Iterable[str]) -> None:
        """Refuses, before any work, to write files over ones that are not ours.

        Raises:
            OwnershipError: the first of ``names`` that exists and is not ours.
        """
        manifest = self.manifest()
        for name in names:
            if not self.is_ours(name, manifest):
                raise _not_ours(self.folder / name, self.what)

    @contextlib.contextmanager
    def updating(self) -> Iterator[FolderUpdate]:
        """An update of the folder (module doc): files written through it are put in place
        together when the block ends normally, and none when it does not."""
        self.folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.folder, os.O_RDONLY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            update = FolderUpdate(self, self.manifest())
            try:
                yield update
                update.commit()
            finally:
                update.discard()
        finally:
            os.close(fd)


class FolderUpdate:
    """The files of one update of an `OwnedFolder` (from `OwnedFolder.updating`)."""

    def __init__(self, owner: OwnedFolder, manifest: dict[str, list[str]]) -> None:
        self.owner = owner
        self.manifest = manifest
        self.staged: dict[str, atomic.StagedFile] = {}
        self.removed: list[str] = []

    def _claim(self, name: str) -> Path:
        if not self.owner.is_ours(name, self.manifest):
            raise _not_ours(self.owner.folder / name, self.owner.what)
        return self.owner.folder / name

    def write(self, name: str, produce: Callable[[Path], object]) -> Path:
        """Stages file ``name`` (relative to the folder), written by ``produce(tmp_path)``;
        returns its final path.

        Raises:
            OwnershipError: a file of that name exists and is not ours.
        """
        path = self._claim(name)
        staged = atomic.StagedFile(path)
        self.staged[name] = staged
        produce(staged.tmp)
        return path

    def write_text(self, name: str, text: str) -> Path:
        return self.write(name, lambda tmp: tmp.write_text(text, encoding="utf-8"))

    def write_bytes(self, name: str, data: bytes) -> Path:
        return self.write(name, lambda tmp: tmp.write_bytes(data))

    def remove(self, name: str) -> bool:
        """Removes file ``name`` at the end of the update if it is ours (a user's file of
        that name is left as it is); returns whether it will be removed."""
        if name in self.manifest and self.owner.is_ours(name, self.manifest):
            self.removed.append(name)
            return True
        return False

    def remove_stale(self, prefix: str = "") -> None:
        """Removes every file of ours whose name starts with ``prefix`` that this update
        does not write (a previous report's gallery images)."""
        for name in list(self.manifest):
            if name.startswith(prefix) and name not in self.staged:
                self.remove(name)

    def commit(self) -> None:
        if not self.staged and not self.removed:
            return  # nothing written or removed: the manifest stays as it is
        new = {name: _digest(staged.tmp) for name, staged in self.staged.items()}
        both = {name: [*self.manifest.get(name, []), digest] for name, digest in new.items()}
        self._save({**self.manifest, **both})
        for staged in self.staged.values():
            staged.commit()
        for name in self.removed:
            (self.owner.folder / name).unlink(missing_ok=True)
            self.manifest.pop(name, None)
        self.manifest.update({name: [digest] for name, digest in new.items()})
        self._save(self.manifest)

    def discard(self) -> None:
        for staged in self.staged.values():
            staged.discard()

    def _save(self, manifest: dict[str, list[str]]) -> None:
        document = {"written_by": "symgrasp", "files": dict(sorted(manifest.items()))}
        atomic.write_text(self.owner.manifest_path, json.dumps(document, indent=1) + "\n")


def _not_ours(path: Path, what: str) -> OwnershipError:
    return OwnershipError(
        f"{path} is not a file symgrasp wrote (or it was changed since): it is left as it "
        f"is; move it or choose another {what}"
    )
