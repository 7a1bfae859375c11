"""Videos of episodes: `record_episode` runs one episode with a frame callback that films it.

Each frame (`symgrasp.sim.overlay.compose_frame`) has three parts:

- the scene view on the left: the object's close view (`gallery.object_view`), a free
  camera aimed at where the object settled, so the object and the jaws fill the picture
  rather than a patch of the whole workspace;
- the wrist panel on the right, the wrist image whole (scaled, never cropped): the live
  wrist camera while the robot surveys and inspects, then the inspection view the planner
  saw, with the planned grasp drawn on it once planned (projected through the camera model
  the planner was given). During the approach the live wrist camera shows the object cut
  by its top edge (the camera sits beside the jaws), so the panel keeps the view the grasp
  was planned on; in the closed loop (`symgrasp.controllers.servo`) the last live frame
  it tracked, with the tracked grasp;
- a two-line caption: the object and the episode's conditions (planner, mu, mass, grip
  force, camera error, look), then the phase and the simulated time, and at the end the
  outcome (success, or the failure's kind, detail and phase).

Frames come at the sequence's frame rate (30 Hz of simulated time; with ``fps=30`` the video
plays in real time), then the last frame is held for one second with the outcome. The
thumbnail (same name, ``.png``) is the first frame of the pre-grasp phase (the planned
grasp drawn on the inspection view), or the last frame if the episode ended earlier,
captioned with the outcome. Nothing is rendered unless a video is recorded; the film has its
own renderer, so the episode's wrist images (and their sensor noise) are those of the same
episode without a video.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from symgrasp.controllers.sequence import WorldGrasp
from symgrasp.controllers.state import GraspPlanner
from symgrasp.sim.atomic import StagedFile
from symgrasp.sim.mp4 import Mp4Writer, VideoError, thumbnail_path, write_png
from symgrasp.sim.overlay import FrameLayout, GraspPixels, compose_frame
from symgrasp.sim.render import VIDEO_SAMPLES, SceneRenderer
from symgrasp.sim.scene import Scene
from symgrasp.tasks.episode import EpisodeConfig, EpisodeRecord, GraspEpisode
from symgrasp.tasks.gallery import grasp_pixels, object_view

MIN_SIZE = (320, 240)  # smallest video (width, height) [px]
MAX_SIZE = (1280, 960)  # largest: the scene's off-screen buffer (scene.xml offwidth, offheight)


@dataclass
class _Shot:
    """What one frame shows, kept to compose the held last frame and the thumbnail."""

    scene_rgb: np.ndarray
    wrist_rgb: np.ndarray | None
    pixels: GraspPixels | None
    panel_lines: tuple[str, ...]
    status: str


@dataclass
class _EpisodeFilm:
    """The frame callback of `record_episode`: renders, composes and writes each frame."""

    config: EpisodeConfig
    writer: Mp4Writer
    layout: FrameLayout
    episode: GraspEpisode | None = None
    renderer: SceneRenderer | None = None
    target: np.ndarray | None = None
    last: _Shot | None = None
    pre_grasp: _Shot | None = None

    def __call__(self, scene: Scene, phase: str, grasp: WorldGrasp | None) -> None:
        if self.renderer is None:
            self.renderer = SceneRenderer(scene, samples=VIDEO_SAMPLES)
            self.target = scene.data.xpos[self.episode.body].copy()  # where it settled
        if self.episode.dynamics and self.episode.dynamics.motion:  # follow a moving object
            self.target = scene.data.xpos[self.episode.body].copy()
        scene_rgb = self.renderer.scene_rgb(self.layout.scene_size, object_view(self.target))
        state = self.episode.sequence.state
        if state.view_image is None:
            wrist, pixels, lines = self.renderer.wrist_rgb(), None, ("wrist camera (live)",)
        else:
            wrist, camera = state.view_image, state.view[1]
            pixels = None if grasp is None else grasp_pixels(camera, grasp)
            closed = self.episode.dynamics and self.episode.dynamics.closed
            title = "inspection view (the image planned on)"
            if closed and closed.live is not None:
                title = "live wrist image (30 Hz), the tracked grasp"
            lines = (title, *grasp_lines(grasp))
        shot = _Shot(scene_rgb, wrist, pixels, lines, f"{phase}   t = {scene.data.time:5.2f} s")
        self.writer.write(self.compose(shot))
        self.last = shot
        if phase == "pre_grasp" and self.pre_grasp is None:
            self.pre_grasp = shot

    def compose(self, shot: _Shot, status: str | None = None) -> np.ndarray:
        captions = (conditions_caption(self.config), status or shot.status)
        return compose_frame(
            self.layout, shot.scene_rgb, shot.wrist_rgb, shot.pixels, captions, shot.panel_lines
        )

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()

    def run(self) -> EpisodeRecord:
        return self.episode.run()

    def outcome(self, record: EpisodeRecord) -> str:
        return outcome_caption(record)

    def final_frame(self, record: EpisodeRecord) -> np.ndarray:
        return self.compose(self.last, outcome_caption(record))

    def thumbnail_frame(self, record: EpisodeRecord) -> np.ndarray:
        return self.compose(self.pre_grasp or self.last, outcome_caption(record))


def grasp_lines(grasp: WorldGrasp | None) -> tuple[str, ...]:
    """The wrist panel's lines on the planned grasp (none before planning)."""
    if grasp is None:
        return ()
    lines = [f"planned grasp: type {grasp.kind}, width {1e3 * grasp.width:.1f} mm"]
    lines.append(f"mu required {grasp.mu_required:.2f}")
    if grasp.stability is not None:
        lines[-1] += f", stability {grasp.stability:.2f}"
    return tuple(lines)


def conditions_caption(config: EpisodeConfig) -> str:
    """The first caption line: the object and the conditions the episode runs under."""
    c = config
    parts = [c.object, f"planner {c.planner}", f"mu {c.mu:g}"]
    if c.mass is not None:
        parts.append(f"mass {c.mass:g} kg")
    if c.grip_force is not None:
        parts.append(f"grip {c.grip_force:g} N")
    if c.camera_error is not None:
        mm, deg = 1e3 * c.camera_error[0], float(np.rad2deg(c.camera_error[1]))
        parts.append(f"camera error {mm:g} mm {deg:g} deg")
    if c.visual != "default":
        parts.append(f"visual {c.visual}")
    parts.append(f"seed {c.seed}")
    return "   ".join(parts)


def outcome_caption(record: EpisodeRecord) -> str:
    """The last caption line: SUCCESS, or the failure and the phase it happened in."""
    if record.success:
        return "SUCCESS"
    failure = record.failure
    where = f" (in {failure.phase})" if failure is not None and failure.phase else ""
    return f"FAILED: {record.failure_reason}{where}"


def record_episode(
    config: EpisodeConfig,
    out_path: str | Path,
    fps: float = 30.0,
    size: tuple[int, int] = (960, 540),
    planner: GraspPlanner | None = None,
) -> EpisodeRecord:
    """Runs one episode and records it as an H.264 MP4 plus a PNG thumbnail beside it.

    Args:
        config: the episode.
        out_path: the ``.mp4`` file; the thumbnail is `thumbnail_path(out_path)`.
        fps: playback rate; frames come at 30 Hz of simulated time.
        size: (width, height) of the video [px], even, from `MIN_SIZE` to `MAX_SIZE`.
        planner: the planner to run (`GraspEpisode`'s), None for ``config.planner``'s.

    Returns:
        The episode's record (the same as `run_episode` gives without video).

    Raises:
        VideoError: ``out_path`` does not end in .mp4, a size out of range, or the
            episode gave no frames.
        SymgraspError: from the episode (a bad object, ...). On any error or signal no
            video or thumbnail is left behind, and files of those names are left as they
            were (both are written atomically, together).
    """

    def start(writer: Mp4Writer, layout: FrameLayout) -> _EpisodeFilm:
        film = _EpisodeFilm(config, writer, layout)
        film.episode = GraspEpisode(config, planner=planner, on_frame=film)
        return film

    return record_film(out_path, size, fps, start)


class Film(Protocol):
    """What `record_film` needs of a film: its frame callback writes the frames."""

    last: Any  # the last frame's shot, None before the first frame

    def run(self) -> Any:
        """Runs the filmed episode; returns its record."""

    def close(self) -> None:
        """Frees the film's renderer."""

    def outcome(self, record: Any) -> str:
        """The final caption line."""

    def final_frame(self, record: Any) -> np.ndarray:
        """The last frame, held for one second, with the outcome."""

    def thumbnail_frame(self, record: Any) -> np.ndarray:
        """The thumbnail's frame."""


def record_film(
    out_path: str | Path,
    size: tuple[int, int],
    fps: float,
    start: Callable[[Mp4Writer, FrameLayout], Film],
) -> Any:
    """Films an episode into an MP4 with a PNG thumbnail beside it (episodes and clears).

    Args:
        out_path: the ``.mp4`` file; the thumbnail is `thumbnail_path(out_path)`.
        size: (width, height) of the video [px].
        fps: playback rate.
        start: (writer, layout) -> the film, its episode built with the film as its frame
            callback.

    Returns:
        The episode's record.

    Raises:
        VideoError: a size out of range, a path not ending in .mp4, or no frames. On any
            error or signal no video or thumbnail is left behind, and files of those names
            are left as they were: both are staged (`symgrasp.sim.atomic`) and put in
            place together at the end.
    """
    check_size(size)
    writer = Mp4Writer(out_path, size, fps)
    thumb = StagedFile(thumbnail_path(out_path))
    try:
        film = start(writer, FrameLayout.of(size))
        try:
            record = film.run()
        finally:
            film.close()
        if film.last is None:
            raise VideoError(f"the episode produced no frames ({film.outcome(record)})")
        final = film.final_frame(record)
        for _ in range(max(1, round(fps))):
            writer.write(final)
        writer.finish()
        write_png(thumb.tmp, film.thumbnail_frame(record))
        writer.commit()
        thumb.commit()
    finally:
        writer.discard()
        thumb.discard()
    return record


def check_size(size: tuple[int, int]) -> None:
    """Refuses a video size (width, height) [px] outside [`MIN_SIZE`, `MAX_SIZE`] or odd.

    Raises:
        VideoError: one line with the range.
    """
    (w0, h0), (w1, h1) = MIN_SIZE, MAX_SIZE
    width, height = size
    if not (w0 <= width <= w1 and h0 <= height <= h1) or width % 2 or height % 2:
        raise VideoError(
            f"video size must be even, from {w0}x{h0} to {w1}x{h1}, got {width}x{height}"
        )
