"""Video writer and frame composition: H.264 output probed with the bundled ffmpeg."""

from __future__ import annotations

import subprocess

import cv2
import imageio_ffmpeg
import numpy as np
import pytest

from symgrasp.sim.mp4 import Mp4Writer, VideoError, thumbnail_path, write_thumbnail
from symgrasp.sim.overlay import (
    CONTACT_RGB,
    GRASP_RGB,
    FrameLayout,
    GraspPixels,
    compose_frame,
    draw_grasp,
)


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


def _wrist_with_corners() -> np.ndarray:
    """A 640 x 480 wrist image, grey, with a distinct colour block in each corner."""
    wrist = np.full((480, 640, 3), 128, np.uint8)
    wrist[:40, :40] = (255, 0, 0)
    wrist[:40, -40:] = (0, 255, 0)
    wrist[-40:, :40] = (0, 0, 255)
    wrist[-40:, -40:] = (255, 255, 0)
    return wrist


def test_compose_shows_the_whole_wrist_image_with_the_contacts():
    layout = FrameLayout.of((960, 540))
    scene_w, scene_h = layout.scene_size
    scene = np.full((scene_h, scene_w, 3), 30, np.uint8)
    grasp = GraspPixels((160.0, 240.0), (480.0, 240.0))
    frame = compose_frame(layout, scene, _wrist_with_corners(), grasp, ("egg", "close"))
    assert frame.shape == (540, 960, 3) and frame.dtype == np.uint8
    np.testing.assert_array_equal(frame[:scene_h, :scene_w], scene)
    # The wrist image fills the panel's width, scaled, and all four corners are in it.
    panel_w = 960 - layout.panel_x
    scale = panel_w / 640
    x0 = layout.panel_x
    inset_h = round(480 * scale)
    for (row, col), rgb in {
        (5, 5): (255, 0, 0),
        (5, panel_w - 6): (0, 255, 0),
        (inset_h - 6, 5): (0, 0, 255),
        (inset_h - 6, panel_w - 6): (255, 255, 0),
    }.items():
        assert tuple(frame[row, x0 + col]) == rgb
    # Each contact is drawn (contact colour) where its wrist pixel maps to.
    for u, v in (grasp.p1_px, grasp.p2_px):
        pixel = frame[round(v * scale), x0 + round(u * scale)]
        np.testing.assert_allclose(pixel, CONTACT_RGB, atol=40)
    # The caption lines are text on the dark strip below the scene.
    strip = frame[layout.caption_y :, :scene_w]
    assert strip.max() == 255 and np.median(strip) < 40


def test_compose_fits_a_tall_wrist_image_whole_in_the_panel():
    layout = FrameLayout.of((640, 360))
    tall = np.full((480, 200, 3), 200, np.uint8)
    frame = compose_frame(layout, np.zeros((10, 10, 3), np.uint8), tall, None, ("a",))
    panel = frame[:, layout.panel_x :]
    rows = np.flatnonzero((panel == 200).all(axis=2).any(axis=1))
    # scaled to the height above the caption (less one text line), not cut by the strip
    assert rows[0] == 0 and rows[-1] < layout.caption_y - layout.line_px + 1


def test_pad_bars_are_drawn_across_the_closing_direction():
    image = np.zeros((100, 100, 3), np.uint8)
    # A diagonal chord, the jaws closing along +u: the pad bars are vertical.
    draw_grasp(image, GraspPixels((30.0, 40.0), (70.0, 60.0), "", (1.0, 0.0)))
    for u, v in ((30, 40), (70, 60)):
        for dv in (-5, 5):
            assert tuple(image[v + dv, u]) == GRASP_RGB
    # Without a closing direction the bars are across the chord: not vertical here.
    image = np.zeros((100, 100, 3), np.uint8)
    draw_grasp(image, GraspPixels((30.0, 40.0), (70.0, 60.0)))
    assert not image[46, 30].any() and not image[34, 30].any()


def test_small_videos_are_refused(tmp_path):
    from symgrasp.tasks.episode import EpisodeConfig
    from symgrasp.tasks.video import record_episode

    with pytest.raises(VideoError, match="from 320x240 to 1280x960"):
        record_episode(EpisodeConfig(object="egg"), tmp_path / "x.mp4", size=(160, 120))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_recorded_episode_is_h264_with_thumbnail(tmp_path):
    from symgrasp.tasks.episode import EpisodeConfig
    from symgrasp.tasks.video import record_episode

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
