"""The bin beside the workspace that a cleared table's objects are dropped into.

An open box standing on the table top, outside the survey views (they cover the
`symgrasp.sim.workspace.WORKSPACE` rectangle, y within about +-0.27 m) and within the arm's reach
(0.232 to 0.800 m from the joint-1 axis: `DEFAULT_BIN`'s corners are 0.35 to 0.65 m from
it). Its walls are lower than the raised quill's pad bottoms, so the arm carries an
object over them at its travelling height.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from dm_control import mjcf

BIN_BODY = "drop_bin"


@dataclass(frozen=True)
class DropBin:
    """An open box on the table top (world frame) [m].

    Attributes:
        centre: (x, y) of its centre.
        inner_half: half the inner extents (x, y).
        wall_height: height of its walls above the table top.
        wall_thickness: thickness of its walls.
        floor_thickness: thickness of its floor (thick: a flat piece dropped on a 6 mm
            floor went through it).
    """

    centre: tuple[float, float] = (0.30, 0.40)
    inner_half: tuple[float, float] = (0.10, 0.10)
    wall_height: float = 0.06
    wall_thickness: float = 0.006
    floor_thickness: float = 0.015

    def contains(self, position: np.ndarray, table_height: float) -> bool:
        """Whether a point (3,) [m] lies in the box: within its walls, at any height above
        its bottom (an object resting on another one in the box is in it too); a body's
        origin may lie below its object, hence the walls' height of slack below."""
        d = np.abs(np.asarray(position[:2], dtype=float) - np.asarray(self.centre))
        inside = bool(np.all(d <= np.asarray(self.inner_half)))
        return inside and float(position[2]) >= table_height - self.wall_height

    def add_to(self, root: mjcf.RootElement, table_height: float) -> None:
        """Add the box as a static body of five boxes (floor and four walls) to `root`."""
        body = root.worldbody.add("body", name=BIN_BODY, pos=[*self.centre, table_height])
        hx, hy = self.inner_half
        t, h, f = self.wall_thickness, self.wall_height, self.floor_thickness
        rgba = [0.75, 0.55, 0.25, 1.0]
        body.add("geom", type="box", size=[hx, hy, f / 2], pos=[0, 0, f / 2], rgba=rgba)
        for sx in (-1, 1):
            body.add(
                "geom",
                type="box",
                size=[t / 2, hy + t, h / 2],
                pos=[sx * (hx + t / 2), 0, h / 2],
                rgba=rgba,
            )
        for sy in (-1, 1):
            body.add(
                "geom",
                type="box",
                size=[hx, t / 2, h / 2],
                pos=[0, sy * (hy + t / 2), h / 2],
                rgba=rgba,
            )

    @property
    def drop_spots(self) -> np.ndarray:
        """Where the arm lets go over the box, in turn: the centres of its four quarters,
        shape (4, 2) [m]."""
        hx, hy = 0.5 * np.asarray(self.inner_half)
        signs = np.array([[1, 1], [-1, -1], [1, -1], [-1, 1]], dtype=float)
        return np.asarray(self.centre, dtype=float) + signs * np.array([hx, hy])


DEFAULT_BIN = DropBin()
