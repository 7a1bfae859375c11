"""Atomic outputs and owned outputs (issue 22): a failure or a signal leaves the user's
previous file as it was; symgrasp replaces and removes only the files it wrote."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pytest

from symgrasp.reporting.owned_files import MANIFEST, OwnedFolder, OwnershipError
from symgrasp.reporting.report import discard_summary
from symgrasp.scripts.cli import main
from symgrasp.sim import atomic
from symgrasp.sim.mp4 import Mp4Writer
from symgrasp.tasks.gallery import FailureGallery, encode_jpeg


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.mark.parametrize("error", [RuntimeError("disk on fire"), KeyboardInterrupt()])
def test_a_failed_or_interrupted_write_leaves_the_old_file(tmp_path, error):
    path = tmp_path / "out.txt"
    path.write_text("the user's")
    with pytest.raises(type(error)), atomic.staged(path) as tmp:
        tmp.write_text("half of the new")
        raise error
    assert path.read_text() == "the user's" and _listing(tmp_path) == ["out.txt"]
    atomic.write_text(path, "new")
    assert path.read_text() == "new" and _listing(tmp_path) == ["out.txt"]


def test_files_staged_together_are_all_or_nothing(tmp_path):
    a, b = tmp_path / "v.mp4", tmp_path / "v.png"
    a.write_text("old video")
    with pytest.raises(ValueError), atomic.staged_files(a, b) as (ta, tb):
        ta.write_text("new video")
        tb.write_text("new thumb")
        raise ValueError
    assert a.read_text() == "old video" and not b.exists()
    with atomic.staged_files(a, b) as (ta, tb):
        assert ta.suffix == ".mp4" and tb.suffix == ".png" and ta.parent == tmp_path
        ta.write_text("new video")
        tb.write_text("new thumb")
    assert (a.read_text(), b.read_text()) == ("new video", "new thumb")
    assert _listing(tmp_path) == ["v.mp4", "v.png"]


def test_a_video_that_fails_mid_film_leaves_the_users_file(tmp_path):
    path = tmp_path / "user.mp4"
    path.write_bytes(b"the user's own video")
    before = _sha(path)
    with pytest.raises(RuntimeError), Mp4Writer(path, (64, 48)) as writer:
        for _ in range(5):
            writer.write(np.zeros((48, 64, 3), np.uint8))
        raise RuntimeError("the render failed")
    assert _sha(path) == before and _listing(tmp_path) == ["user.mp4"]
    with Mp4Writer(path, (64, 48)) as writer:  # a finished video replaces it
        writer.write(np.zeros((48, 64, 3), np.uint8))
    assert _sha(path) != before and _listing(tmp_path) == ["user.mp4"]


def test_an_owned_folder_replaces_and_removes_only_its_own_files(tmp_path):
    owned = OwnedFolder(tmp_path, "--out")
    (tmp_path / "mine.txt").write_text("the user's")
    with owned.updating() as update:
        update.write_text("a.txt", "1")
        update.write_text("gallery/1.jpg", "jpeg 1")
        update.write_text("gallery/2.jpg", "jpeg 2")
    with pytest.raises(OwnershipError, match=r"mine\.txt is not a file symgrasp wrote"):
        owned.check(["a.txt", "mine.txt"])
    with pytest.raises(OwnershipError), owned.updating() as update:
        update.write_text("mine.txt", "overwritten")
    assert (tmp_path / "mine.txt").read_text() == "the user's"
    (tmp_path / "gallery" / "2.jpg").write_text("edited by the user")  # no longer ours
    (tmp_path / "gallery" / "holiday.jpg").write_text("the user's picture")
    with owned.updating() as update:
        update.write_text("a.txt", "2")
        update.remove_stale("gallery/")
        assert not update.remove("mine.txt")
    assert _listing(tmp_path) == [
        MANIFEST,
        "a.txt",
        "gallery",
        "gallery/2.jpg",
        "gallery/holiday.jpg",
        "mine.txt",
    ]
    assert (tmp_path / "a.txt").read_text() == "2"
    (tmp_path / MANIFEST).write_text("not json")  # a lost manifest: nothing is ours
    with pytest.raises(OwnershipError):
        owned.check(["a.txt"])


def _failed_records(n: int) -> list[dict]:
    jpeg = encode_jpeg(np.full((18, 24, 3), 90, np.uint8))
    gallery = FailureGallery(jpeg, "inspection", jpeg, "hold").to_dict()
    return [
        {"object": "box", "planner": "pca", "mu": 1.0, "success": False, "seed": k,
         "failure": {"kind": "slip", "detail": "", "phase": "hold", "values": {}},
         "gallery": gallery}
        for k in range(n)
    ]  # fmt: skip


def _results(path: Path, records: list[dict]) -> Path:
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    return path


def test_report_out_dir_removes_only_the_files_it_wrote(tmp_path, capsys, monkeypatch):
    from symgrasp.reporting import html_report

    monkeypatch.setattr(html_report, "write_plots", lambda records, write: [])  # not the point
    out = tmp_path / "report"
    (out / "gallery").mkdir(parents=True)
    (out / "gallery" / "holiday.jpg").write_bytes(b"the user's picture")
    (out / "notes.txt").write_text("the user's notes")
    assert (
        main(["report", str(_results(tmp_path / "r.jsonl", _failed_records(3))), "--out", str(out)])
        == 0
    )
    assert len(list((out / "gallery").glob("0000*.jpg"))) == 6
    assert (
        main(["report", str(_results(tmp_path / "r.jsonl", _failed_records(1))), "--out", str(out)])
        == 0
    )
    assert sorted(p.name for p in (out / "gallery").iterdir()) == [
        "00001_frame.jpg",
        "00001_wrist.jpg",
        "holiday.jpg",
    ]  # the earlier report's images 2 and 3 removed; the user's kept
    assert (out / "gallery" / "holiday.jpg").read_bytes() == b"the user's picture"
    assert (out / "notes.txt").read_text() == "the user's notes"
    other = tmp_path / "other"
    other.mkdir()
    (other / "index.html").write_text("<p>the user's page</p>")
    capsys.readouterr()
    assert main(["report", str(tmp_path / "r.jsonl"), "--out", str(other)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "index.html is not a file symgrasp wrote" in err
    assert (other / "index.html").read_text() == "<p>the user's page</p>"


def test_a_summary_never_replaces_or_removes_the_users_file_of_its_name(tmp_path, capsys):
    results = _results(tmp_path / "r.jsonl", _failed_records(1))
    mine = tmp_path / "r.summary.md"
    mine.write_text("my own summary")
    discard_summary(results)
    assert mine.read_text() == "my own summary"
    assert main(["evaluate", "--summary-of", str(results)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "r.summary.md is not a file symgrasp wrote" in err
    assert mine.read_text() == "my own summary"


def test_a_results_file_that_is_not_ours_is_never_written(tmp_path, capsys):
    notes = tmp_path / "notes.txt"
    notes.write_text("my notes\nnot results\n")
    before = _sha(notes)
    for restart in ([], ["--restart"]):
        argv = ["evaluate", "--objects", "box", "--trials", "1", "--out", str(notes), *restart]
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "notes.txt is not a results file" in err
        assert _sha(notes) == before
    assert sorted(os.listdir(tmp_path)) == ["notes.txt"]
