"""The table top and the workspace rectangle on it where objects are placed (world frame:
z up, the robot base at the origin; the table top is the plane z = `TABLE_HEIGHT`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Height of the table top above the floor [m] (table_top geom in scene.xml).
TABLE_HEIGHT = 0.5


@dataclass(frozen=True)
class Workspace:
    """Axis-aligned rectangle on the table top where objects are placed (world frame) [m].

    The default `WORKSPACE` lies well inside the arm's reach (0.232 .. 0.800 m from the
    joint-1 axis) with room for the wrist camera's 0.08 m offset: its corners are between
    0.40 m and 0.67 m from the base.
    """

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    @property
    def x_range(self) -> tuple[float, float]:
        """(x_min, x_max) [m]."""
        return (self.x_min, self.x_max)

    @property
    def y_range(self) -> tuple[float, float]:
        """(y_min, y_max) [m]."""
        return (self.y_min, self.y_max)

    @property
    def table_height(self) -> float:
        """Height of the table top the rectangle lies on [m]."""
        return TABLE_HEIGHT

    def contains(self, xy: np.ndarray) -> bool:
        """Whether the point xy, shape (2,) [m], lies in the rectangle."""
        return bool(self.x_min <= xy[0] <= self.x_max and self.y_min <= xy[1] <= self.y_max)


WORKSPACE = Workspace(x_min=0.40, x_max=0.62, y_min=-0.25, y_max=0.25)
# The table top's extent (table_top geom in scene.xml) [m]: an object outside it has fallen.
TABLE_TOP = Workspace(x_min=0.175, x_max=0.975, y_min=-0.6, y_max=0.6)
