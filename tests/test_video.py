"""Video writer and frame composition: H.264 output probed with the bundled ffmpeg."""

from __future__ import annotations

import subprocess

import cv2
import imageio_ffmpeg
import numpy as np
import pytest

from sim.mp4 import Mp4Writer, VideoError, thumbnail_path, write_thumbnail
from sim.overlay import CONTACT_RGB, INSET_FRACTION, INSET_MARGIN_PX, GraspPixels, compose_frame


def _probe(path) -> str:
    result = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(path)],
        capture_output=True,
        text=True,
        check=False,
    )
    return result.stderr


def test_synthetic_video_is_h264_with_every_frame(tmp_path):
    path = tmp_path / "clip.mp4"
    n_frames = 24
    with Mp4Writer(path, (320, 240), fps=30) as writer:
        for i in range(n_frames):
            frame = np.zeros((240, 320, 3), np.uint8)
            frame[:, : 10 * i + 10] = (200, 40, 40)
            writer.write(frame)
    assert writer.frames_written == n_frames
    info = _probe(path)
    assert "Video: h264" in info
    assert "yuv420p" in info and "320x240" in info
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert frames == n_frames
    assert seconds == pytest.approx(n_frames / 30, abs=0.05)
    # faststart: the index ('moov') comes before the media data ('mdat').
    data = path.read_bytes()
    assert 0 < data.find(b"moov") < data.find(b"mdat")
    thumb = write_thumbnail(thumbnail_path(path), frame)
    assert thumb == tmp_path / "clip.png"
    back = cv2.cvtColor(cv2.imread(str(thumb)), cv2.COLOR_BGR2RGB)
    np.testing.assert_array_equal(back, frame)


@pytest.mark.parametrize("size", [(321, 240), (320, 241), (0, 240)])
def test_odd_or_empty_size_is_refused(tmp_path, size):
    with pytest.raises(VideoError, match="even"):
        Mp4Writer(tmp_path / "x.mp4", size)


def test_wrong_frame_shape_is_refused(tmp_path):
    with Mp4Writer(tmp_path / "x.mp4", (64, 48)) as writer:
        with pytest.raises(VideoError, match=r"\(48, 64, 3\)"):
            writer.write(np.zeros((64, 48, 3), np.uint8))
        writer.write(np.zeros((48, 64, 3), np.uint8))


def test_compose_places_inset_and_grasp_contacts():
    scene = np.full((480, 640, 3), 30, np.uint8)
    wrist = np.full((480, 640, 3), 128, np.uint8)
    grasp = GraspPixels((160.0, 240.0), (480.0, 240.0))
    frame = compose_frame(scene, wrist, grasp, "egg  close  t=1.00 s")
    assert frame.shape == scene.shape and frame.dtype == np.uint8
    # The inset sits in the top-right corner, scaled by INSET_FRACTION.
    inset_w = round(640 * INSET_FRACTION)
    scale = inset_w / 640
    x0, y0 = 640 - inset_w - INSET_MARGIN_PX, INSET_MARGIN_PX
    assert tuple(frame[y0 + 5, x0 + 5]) == (128, 128, 128)
    assert tuple(frame[y0 + 5, x0 - 5]) == (30, 30, 30)
    # Each contact is drawn (contact colour) where the scaled wrist pixel maps to.
    for u, v in (grasp.p1_px, grasp.p2_px):
        pixel = frame[y0 + round(v * scale), x0 + round(u * scale)]
        np.testing.assert_allclose(pixel, CONTACT_RGB, atol=40)
    # The caption strip is darkened and carries text.
    strip = frame[-28:]
    assert strip.max() == 255 and np.median(strip) < 30


def test_compose_without_inset_or_grasp_keeps_the_scene():
    scene = np.random.default_rng(0).integers(0, 256, (120, 160, 3), dtype=np.uint8)
    frame = compose_frame(scene, None, None, "")
    np.testing.assert_array_equal(frame[:-28], scene[:-28])


@pytest.mark.slow
def test_recorded_episode_is_h264_with_thumbnail(tmp_path):
    from scripts.experiments.episode import EpisodeConfig
    from scripts.experiments.video import record_episode

    out = tmp_path / "egg.mp4"
    record = record_episode(EpisodeConfig(object="egg", seed=1), out, size=(320, 240))
    info = _probe(out)
    assert "Video: h264" in info and "320x240" in info
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    # 30 frames per simulated second of the sequence plus one second holding the outcome.
    assert seconds == pytest.approx(record.sim_time + 1.0, abs=0.5)
    assert frames == pytest.approx(30 * (record.sim_time + 1.0), abs=15)
    thumb = cv2.imread(str(thumbnail_path(out)))
    assert thumb.shape == (240, 320, 3)


@pytest.mark.parametrize("name", ["x.avi", "x.mkv", "x", "x.mp4.tmp"])
def test_only_mp4_files(tmp_path, name):
    with pytest.raises(VideoError, match=r"does not end in \.mp4"):
        Mp4Writer(tmp_path / name, (64, 48))
    assert list(tmp_path.iterdir()) == []
    Mp4Writer(tmp_path / "upper.MP4", (64, 48)).close()  # any case


def test_no_frame_no_file(tmp_path, capfd):
    path = tmp_path / "sub" / "empty.mp4"
    with Mp4Writer(path, (64, 48)):
        pass
    assert not path.exists()
    with pytest.raises(RuntimeError, match="before any frame"), Mp4Writer(path, (64, 48)):
        raise RuntimeError("before any frame")
    assert not path.exists()
    assert capfd.readouterr().err == ""  # no ffmpeg noise


def test_error_after_frames_deletes_the_partial_file(tmp_path, capfd):
    path = tmp_path / "partial.mp4"
    with pytest.raises(RuntimeError, match="mid-episode"), Mp4Writer(path, (64, 48)) as writer:
        for _ in range(5):
            writer.write(np.zeros((48, 64, 3), np.uint8))
        assert writer.frames_written == 5  # ffmpeg is running (it may not have a file yet)
        raise RuntimeError("mid-episode")
    assert not path.exists()
    assert capfd.readouterr().err == ""
