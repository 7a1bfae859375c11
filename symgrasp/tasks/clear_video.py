"""Videos of clear episodes: `record_clear` runs one with a frame callback that films it.

Each frame (`symgrasp.sim.overlay.compose_frame`): on the left a free camera over the workspace and
the bin (`TABLE_VIEW`), so every object, the jaws and the bin are in the picture; on the
right the wrist camera image whole (scaled, never cropped), live; along the bottom two
caption lines: the table (objects, planner, seed), then the pick number, the phase, the
simulated time and the score so far (objects in the bin), and at the end the outcome.
Frames come at 30 Hz of simulated time; the last frame is held for one second. The
thumbnail (same name, ``.png``) is the last frame. Nothing is rendered without a video.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from symgrasp.sim.drop_bin import DEFAULT_BIN
from symgrasp.sim.mp4 import Mp4Writer
from symgrasp.sim.overlay import FrameLayout, compose_frame
from symgrasp.sim.render import VIDEO_SAMPLES, SceneRenderer
from symgrasp.sim.scene import Scene
from symgrasp.sim.workspace import TABLE_HEIGHT, WORKSPACE
from symgrasp.tasks.clear_config import ClearConfig
from symgrasp.tasks.clear_record import ClearRecord
from symgrasp.tasks.clearing import ClearEpisode
from symgrasp.tasks.video import record_film

# The table view: the middle between the workspace and the bin, from the front right and
# low enough that the parked arm is behind the table, not over it.
VIEW_DISTANCE = 1.05  # [m]
VIEW_AZIMUTH = 150.0  # [deg]
VIEW_ELEVATION = -40.0  # [deg]


def table_view() -> mujoco.MjvCamera:
    """A free camera on the workspace and the bin together."""
    centre = np.array(
        [
            0.5 * (0.5 * (WORKSPACE.x_min + WORKSPACE.x_max) + DEFAULT_BIN.centre[0]),
            0.5 * (0.5 * (WORKSPACE.y_min + WORKSPACE.y_max) + DEFAULT_BIN.centre[1]),
            TABLE_HEIGHT,
        ]
    )
    view = mujoco.MjvCamera()
    view.type = mujoco.mjtCamera.mjCAMERA_FREE
    view.lookat[:] = centre
    view.distance = VIEW_DISTANCE
    view.azimuth = VIEW_AZIMUTH
    view.elevation = VIEW_ELEVATION
    return view


def outcome_caption(record: ClearRecord) -> str:
    """The last caption line: how many objects reached the bin, and what is left."""
    done, tried = record.pick_success
    text = f"{len(record.in_bin)}/{len(record.config.objects)} objects in the bin"
    text += f", {done}/{tried} picks, {record.picks_per_hour:.0f} picks/h"
    if record.left:
        text += f"; left: {', '.join(record.left)}"
    if record.knocked_off:
        text += f"; knocked off: {', '.join(record.knocked_off)}"
    return ("CLEARED: " if record.success else "NOT CLEARED: ") + text


@dataclass
class _ClearFilm:
    config: ClearConfig
    writer: Mp4Writer
    layout: FrameLayout
    episode: ClearEpisode | None = None
    renderer: SceneRenderer | None = None
    frames: int = 0
    last: tuple[np.ndarray, np.ndarray] | None = None
    picks: list[str] = field(default_factory=list)

    def caption(self) -> str:
        c = self.config
        return f"clear: {', '.join(c.objects)}   planner {c.planner}   mu {c.mu:g}   seed {c.seed}"

    def __call__(self, scene: Scene, phase: str) -> None:
        if self.renderer is None:
            self.renderer = SceneRenderer(scene, samples=VIDEO_SAMPLES)
        scene_rgb = self.renderer.scene_rgb(self.layout.scene_size, table_view())
        wrist = self.renderer.wrist_rgb()
        in_bin = sum(self.episode.where(k) == "bin" for k in range(len(scene.names)))
        status = f"{phase}   t = {scene.data.time:5.1f} s   in the bin {in_bin}/{len(scene.names)}"
        self.writer.write(self.compose(scene_rgb, wrist, status))
        self.last = (scene_rgb, wrist)

    def compose(self, scene_rgb: np.ndarray, wrist: np.ndarray, status: str) -> np.ndarray:
        return compose_frame(
            self.layout, scene_rgb, wrist, None, (self.caption(), status), ("wrist camera",)
        )

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()

    def run(self) -> ClearRecord:
        return self.episode.run()

    def outcome(self, record: ClearRecord) -> str:
        return outcome_caption(record)

    def final_frame(self, record: ClearRecord) -> np.ndarray:
        return self.compose(*self.last, outcome_caption(record))

    def thumbnail_frame(self, record: ClearRecord) -> np.ndarray:
        return self.final_frame(record)


def record_clear(
    config: ClearConfig,
    out_path: str | Path,
    fps: float = 30.0,
    size: tuple[int, int] = (960, 540),
) -> ClearRecord:
    """Runs one clear episode and records it as an H.264 MP4 plus a PNG thumbnail (the
    last frame) beside it (`symgrasp.tasks.video.record_film`).

    Raises:
        VideoError: ``out_path`` does not end in .mp4, a size out of range, or no frames.
        SymgraspError: from the episode. On any error no video or thumbnail is left.
    """

    def start(writer: Mp4Writer, layout: FrameLayout) -> _ClearFilm:
        film = _ClearFilm(config, writer, layout)
        film.episode = ClearEpisode(config, on_frame=film)
        return film

    return record_film(out_path, size, fps, start)
