"""What the closed loop (`symgrasp.controllers.servo`) measured in one episode."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class TrackingLog:
    """What the loop measured (JSON through `to_dict`).

    Attributes:
        frames: wrist frames rendered; tracked: registered and accepted.
        frame_ms: wall time of each registered frame's find + track (after its render) [ms].
        close_time: simulated time of the close's start after the plan [s], or None.
        error_mm: tracked grasp centre to its true position at the close [mm].
        servo_mm: jaw centre to the tracked grasp centre at the close [mm].
        speed: tracked speed of the object at the close [m/s].
        last_rms_mm: the last accepted registration's residual [mm].
        retracks: times a surprise (a push seen during the strike) sent the camera back.
    """

    frames: int = 0
    tracked: int = 0
    frame_ms: list[float] = field(default_factory=list)
    close_time: float | None = None
    error_mm: float | None = None
    servo_mm: float | None = None
    speed: float | None = None
    last_rms_mm: float | None = None
    retracks: int = 0

    def to_dict(self) -> dict:
        ms = self.frame_ms
        return {
            "frames": self.frames,
            "tracked": self.tracked,
            "frame_ms_median": float(np.median(ms)) if ms else None,
            "close_time": self.close_time,
            "error_mm": self.error_mm,
            "servo_mm": self.servo_mm,
            "speed": self.speed,
            "last_rms_mm": self.last_rms_mm,
            "retracks": self.retracks,
        }
