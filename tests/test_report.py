"""The HTML report and the failure gallery: synthetic results files checked against their
own counts, and a real failed episode's pictures."""

from __future__ import annotations

import json
import math
from html.parser import HTMLParser

import cv2
import numpy as np
import pytest

from symgrasp.reporting.html_report import write_html_report
from symgrasp.scripts.cli import main
from symgrasp.tasks.gallery import (
    THUMB_WIDTH,
    FailureGallery,
    decode_jpeg,
    encode_jpeg,
    gallery_images,
    grasp_pixels,
)

Z = 1.959963984540054


def _wilson_cell(k: int, n: int) -> str:
    """The table cell of k successes in n, from the count form of the Wilson interval
    (k + z^2/2 -+ z sqrt(k (n - k) / n + z^2 / 4)) / (n + z^2), computed here."""
    half = Z * math.sqrt(k * (n - k) / n + Z * Z / 4)
    low = max(0.0, (k + Z * Z / 2 - half) / (n + Z * Z))
    high = min(1.0, (k + Z * Z / 2 + half) / (n + Z * Z))
    return f"{100 * k / n:.0f}% [{100 * low:.0f}-{100 * high:.0f}] ({k}/{n})"


COLOURS = {"wrist": (200, 40, 40), "frame": (40, 40, 200)}


def _synthetic_records(seed: int = 3) -> list[dict]:
    """Episodes over 3 objects x 2 planners x 2 masses x 4 trials, success drawn from the
    seed; each failure has a gallery of two solid-colour JPEGs."""
    rng = np.random.default_rng(seed)
    records = []
    for obj in ("egg", "smile", "box"):
        for trial in range(4):
            for mass in (0.1, 0.4):
                for planner in ("symmetry", "pca"):
                    success = bool(rng.random() < (0.8 if planner == "symmetry" else 0.5))
                    r = {
                        "object": obj,
                        "seed": trial,
                        "mu": 0.5,
                        "planner": planner,
                        "mass": mass,
                        "grip_force": 10.0,
                        "success": success,
                        "concave": obj == "smile",
                    }
                    if not success:
                        r["failure"] = {
                            "kind": "slip",
                            "detail": f"{trial + 1}.0 mm",
                            "phase": "hold",
                            "values": {},
                        }
                        r["failure_reason"] = f"slip: {trial + 1}.0 mm"
                        images = {
                            name: encode_jpeg(np.full((180, 240, 3), rgb, np.uint8))
                            for name, rgb in COLOURS.items()
                        }
                        r["gallery"] = FailureGallery(
                            images["wrist"], "inspection", images["frame"], "hold"
                        ).to_dict()
                    records.append(r)
    return records


class _Tables(HTMLParser):
    """Every table of a page as rows of cell texts, keyed by the heading before it; every
    element id; every img src."""

    def __init__(self):
        super().__init__()
        self.tables: dict[str, list[list[str]]] = {}
        self.ids: list[str] = []
        self.images: list[str] = []
        self._heading = ""
        self._in = None
        self._text = ""

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.append(attrs["id"])
        if tag == "img":
            self.images.append(attrs["src"])
        if tag in ("h1", "h2", "td", "th"):
            self._in, self._text = tag, ""
        if tag == "table":
            self.tables[self._heading] = []
        if tag == "tr":
            self.tables[self._heading].append([])

    def handle_endtag(self, tag):
        if tag in ("h1", "h2"):
            self._heading = self._text
        if tag in ("td", "th"):
            self.tables[self._heading][-1].append(self._text)
        if tag == self._in:
            self._in = None

    def handle_data(self, data):
        if self._in:
            self._text += data


def _write(tmp_path, records):
    path = tmp_path / "results.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")
    return path


def test_report_tables_match_counts_and_every_failure_has_its_pictures(tmp_path):
    records = _synthetic_records()
    results = _write(tmp_path, records)
    index = write_html_report(records, results, tmp_path / "report")
    page = _Tables()
    page.feed(index.read_text(encoding="utf-8"))
    # Per planner, all objects: the cell computed here from the records' counts.
    overall = {row[0]: row[1] for row in page.tables["All objects (3 objects)"][1:]}
    by_mass = page.tables["By object mass [kg]"]
    assert by_mass[0] == ["planner", "0.1", "0.4"]
    per_object = page.tables["Per object (all mu pooled; * = concave)"]
    assert per_object[0] == ["object", "symmetry", "pca"]
    for j, planner in enumerate(("symmetry", "pca")):
        mine = [r for r in records if r["planner"] == planner]
        assert overall[planner] == _wilson_cell(sum(r["success"] for r in mine), len(mine))
        row = next(row for row in by_mass if row[0] == planner)
        for i, mass in enumerate((0.1, 0.4)):
            group = [r for r in mine if r["mass"] == mass]
            assert row[1 + i] == _wilson_cell(sum(r["success"] for r in group), len(group))
        for row in per_object[1:]:
            name = row[0].rstrip(" *")
            group = [r for r in mine if r["object"] == name]
            assert row[1 + j] == _wilson_cell(sum(r["success"] for r in group), len(group))
    # The plots, with the varied mass, are files beside the page.
    for name in ("success_vs_mu.png", "per_object.png", "success_vs_mass.png"):
        assert name in page.images
        assert (tmp_path / "report" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # One gallery entry per failure (its results line), with both pictures decoded.
    failed = [n for n, r in enumerate(records, start=1) if not r["success"]]
    assert 0 < len(failed) < len(records)
    assert [i for i in page.ids if i.startswith("failure-")] == [f"failure-{n}" for n in failed]
    for n in failed:
        for name, rgb in COLOURS.items():
            src = f"gallery/{n:05d}_{name}.jpg"
            assert src in page.images
            image = decode_jpeg((tmp_path / "report" / src).read_bytes())
            assert image.shape == (180, 240, 3)
            np.testing.assert_allclose(image.mean(axis=(0, 1)), rgb, atol=3)
    assert len(list((tmp_path / "report" / "gallery").glob("*.jpg"))) == 2 * len(failed)


def test_report_command_writes_the_page_and_refuses_bad_files(tmp_path, capsys):
    records = _synthetic_records()
    results = _write(tmp_path, records)
    assert main(["report", str(results), "--out", str(tmp_path / "r")]) == 0
    assert (tmp_path / "r" / "index.html").is_file()
    assert "failures: wrote" in capsys.readouterr().out
    cut = tmp_path / "cut.jsonl"  # an interrupted run's last line: skipped, named
    cut.write_text(json.dumps(records[0]) + "\n" + json.dumps(records[1])[:30], encoding="utf-8")
    assert main(["report", str(cut), "--out", str(tmp_path / "c")]) == 0
    assert "cut.jsonl: skipped 1 malformed line: line 2 (a truncated" in capsys.readouterr().err
    bad = {
        "missing.jsonl": None,
        "other.jsonl": '{"a": 1}\n',
        "list.jsonl": "[1, 2]\n",
        "empty.jsonl": "\n",
        "binary.jsonl": b"\xff\xfe\x00garbage",
    }
    for name, content in bad.items():
        path = tmp_path / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        elif content is not None:
            path.write_text(content, encoding="utf-8")
        assert main(["report", str(path), "--out", str(tmp_path / "x")]) == 2, name
        err = capsys.readouterr().err
        assert err.startswith("symgrasp report: ") and err.count("\n") == 1, (name, err)
        assert name in err


def test_a_corrupt_gallery_image_is_noted_not_fatal(tmp_path):
    records = _synthetic_records()
    n = next(i for i, r in enumerate(records) if not r["success"])
    records[n]["gallery"]["wrist"] = "not base64!"
    with pytest.raises(ValueError):
        gallery_images(records[n])
    index = write_html_report(records, _write(tmp_path, records), tmp_path / "report")
    assert "(gallery images unreadable)" in index.read_text(encoding="utf-8")


def test_grasp_pixels_against_the_pinhole_formula():
    from symgrasp.controllers.state import WorldGrasp
    from symgrasp.planner.camera import PinholeCamera

    # A camera 0.3 m above the table looking straight down (MuJoCo convention: -z forward,
    # +y up in the image), its x axis along the world x axis.
    T = np.eye(4)
    T[:3, 3] = [0.5, 0.0, 0.8]
    camera = PinholeCamera.from_fovy(640, 480, 45.0, T)
    f = 240 / math.tan(math.radians(22.5))
    grasp = WorldGrasp(
        "1", np.array([0.48, 0.01, 0.5]), np.array([0.53, 0.01, 0.5]), 0.05, 0.0, 1.0, 0.0
    )
    px = grasp_pixels(camera, grasp)
    depth = 0.3
    for p, (u, v) in ((grasp.p1_world, px.p1_px), (grasp.p2_world, px.p2_px)):
        assert u == pytest.approx(319.5 + f * (p[0] - 0.5) / depth, abs=0.6)
        assert v == pytest.approx(239.5 - f * (p[1] - 0.0) / depth, abs=0.6)
    np.testing.assert_allclose(px.closing_px, (1.0, 0.0), atol=1e-9)


def test_a_failed_episode_keeps_its_pictures_in_its_record():
    from symgrasp.sim.overlay import CONTACT_RGB
    from symgrasp.tasks.episode import EpisodeConfig, GraspEpisode

    # A 1 N grip cannot close the jaws on a 0.5 kg egg: the episode fails after planning.
    episode = GraspEpisode(EpisodeConfig(object="egg", seed=0, mass=0.5, grip_force=1.0))
    record = episode.run()
    assert not record.success
    line = json.loads(json.dumps(record.to_dict()))
    gallery = line["gallery"]
    assert gallery["wrist_source"] == "inspection"
    assert gallery["frame_phase"] == record.failure.phase
    assert len(json.dumps(gallery)) < 30_000  # two small JPEGs
    images = {name: decode_jpeg(data) for name, data in gallery_images(line).items()}
    assert images["wrist"].shape == (THUMB_WIDTH * 3 // 4, THUMB_WIDTH, 3)
    assert images["frame"].shape == (THUMB_WIDTH * 3 // 4, THUMB_WIDTH, 3)
    # The thumbnail is the inspection view, downsampled, with the planned contacts drawn
    # where the planner's camera model puts them.
    state = episode.sequence.state
    scale = THUMB_WIDTH / state.view_image.shape[1]
    pixels = grasp_pixels(state.view[1], state.grasp)
    for u, v in (pixels.p1_px, pixels.p2_px):
        drawn = images["wrist"][round(v * scale), round(u * scale)].astype(int)
        assert np.all(np.abs(drawn - CONTACT_RGB) < 60), drawn
    small = images["wrist"].astype(float)
    expected = cv2.resize(state.view_image, (240, 180), interpolation=cv2.INTER_AREA)
    assert np.median(np.abs(small - expected)) < 3  # the same picture away from the grasp


def test_failures_link_their_recorded_videos(tmp_path):
    records = _synthetic_records()
    videos = tmp_path / "videos"
    videos.mkdir()
    failed = [r for r in records if not r["success"]]
    (videos / f"{failed[0]['object']}_seed{failed[0]['seed']}.mp4").write_bytes(b"")
    index = write_html_report(records, _write(tmp_path, records), tmp_path / "r", videos)
    text = index.read_text(encoding="utf-8")
    link = f'href="../videos/{failed[0]["object"]}_seed{failed[0]["seed"]}.mp4"'
    linked = [
        r for r in failed if (r["object"], r["seed"]) == (failed[0]["object"], failed[0]["seed"])
    ]
    assert text.count(link) == len(linked) and text.count(">video</a>") == len(linked)
