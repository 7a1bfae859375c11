"""Videos of episodes: `record_episode` runs one episode with a frame callback that films it.

The callback renders the scene camera and the wrist camera at the sequence's frame rate
(30 Hz of simulated time; with ``fps=30`` the video plays in real time), draws the planned
grasp's world contacts projected through the wrist camera model (`sim.overlay`), then holds
the last frame for one second with the outcome in the caption. The thumbnail (same name,
``.png``) is the first frame of the pre-grasp phase (the wrist camera still over the object
as it was inspected, the planned grasp drawn on it), or the last frame if the episode
ended earlier, captioned with the outcome. Nothing is rendered unless a video is recorded.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from controllers.sequence import WorldGrasp
from planner.errors import PlannerError
from scripts.experiments.episode import EpisodeConfig, EpisodeRecord, run_episode
from sim.mp4 import Mp4Writer, VideoError, thumbnail_path, write_thumbnail
from sim.overlay import GraspPixels, compose_frame
from sim.render import SceneRenderer, wrist_camera
from sim.scene import Scene


@dataclass
class _EpisodeFilm:
    """The frame callback of `record_episode`: renders, composes and writes each frame."""

    config: EpisodeConfig
    writer: Mp4Writer
    renderer: SceneRenderer | None = None
    last: tuple[np.ndarray, np.ndarray, GraspPixels | None, str] | None = None
    pre_grasp: tuple[np.ndarray, np.ndarray, GraspPixels | None, str] | None = None

    def __call__(self, scene: Scene, phase: str, grasp: WorldGrasp | None) -> None:
        if self.renderer is None:
            self.renderer = SceneRenderer(scene)
        scene_rgb = self.renderer.scene_rgb(self.writer.size)
        wrist_rgb = self.renderer.wrist_rgb()
        pixels = None if grasp is None else _grasp_pixels(scene, grasp)
        caption = f"{self.caption()}  {phase}  t={scene.data.time:5.2f} s"
        self.writer.write(compose_frame(scene_rgb, wrist_rgb, pixels, caption))
        self.last = (scene_rgb, wrist_rgb, pixels, caption)
        if phase == "pre_grasp" and self.pre_grasp is None:
            self.pre_grasp = self.last

    def caption(self) -> str:
        c = self.config
        return f"{c.object}  {c.planner}  mu={c.mu:g}"

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()


def record_episode(
    config: EpisodeConfig,
    out_path: str | Path,
    fps: float = 30.0,
    size: tuple[int, int] = (640, 480),
) -> EpisodeRecord:
    """Runs one episode and records it as an H.264 MP4 plus a PNG thumbnail beside it.

    Args:
        config: the episode.
        out_path: the ``.mp4`` file; the thumbnail is `thumbnail_path(out_path)`.
        fps: playback rate; frames come at 30 Hz of simulated time.
        size: (width, height) of the video [px], even, at most 1280 x 960.

    Returns:
        The episode's record (the same as `run_episode` gives without video).

    Raises:
        VideoError: ``out_path`` does not end in .mp4, or the episode gave no frames.
        SymgraspError: from the episode (a bad object, ...). On any error no video or
            thumbnail is left behind (`Mp4Writer` deletes its partial file).
    """
    with Mp4Writer(out_path, size, fps) as writer:
        film = _EpisodeFilm(config, writer)
        try:
            record = run_episode(config, on_frame=film)
        finally:
            film.close()
        outcome = "SUCCESS" if record.success else f"FAIL: {record.failure_reason}"
        if film.last is None:
            raise VideoError(f"the episode produced no frames ({outcome})")
        scene_rgb, wrist_rgb, pixels, _ = film.last
        final = compose_frame(scene_rgb, wrist_rgb, pixels, f"{film.caption()}  {outcome}")
        for _ in range(max(1, round(fps))):
            writer.write(final)
    scene_rgb, wrist_rgb, pixels, _ = film.pre_grasp or film.last
    thumb = compose_frame(scene_rgb, wrist_rgb, pixels, f"{film.caption()}  {outcome}")
    try:
        write_thumbnail(thumbnail_path(out_path), thumb)
    except BaseException:
        Path(out_path).unlink(missing_ok=True)
        raise
    return record


def _grasp_pixels(scene: Scene, grasp: WorldGrasp) -> GraspPixels | None:
    """The grasp's contacts in the wrist image now, or None if behind the camera."""
    try:
        px = wrist_camera(scene).project(np.stack([grasp.p1_world, grasp.p2_world]))
    except PlannerError:
        return None
    label = f"{grasp.kind}  mu_req {grasp.mu_required:.2f}"
    return GraspPixels(tuple(px[0]), tuple(px[1]), label)
