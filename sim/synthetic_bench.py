"""A synthetic bench photo (shared by the colour-alone tests and the bench): a board on a
dark bench with clutter cut by every edge of the frame, objects on the board, known
outlines (`symgrasp.sim.synthetic`)."""

from __future__ import annotations

import numpy as np

from symgrasp.sim import synthetic as syn

BOARD = np.array([[110.0, 90.0], [540.0, 70.0], [560.0, 400.0], [90.0, 410.0]])
BOARD_RGB = (190.0, 160.0, 120.0)
OBJECT_RGB = ((40.0, 90.0, 200.0), (200.0, 50.0, 40.0))
STYLE = syn.SceneStyle(table_rgb=(70.0, 70.0, 75.0), noise_sigma=4.0, gradient=0.2)
ON_BOARD = (
    syn.ellipse_outline((250.0, 230.0), (70.0, 40.0), 0.4),
    syn.blob_outline((420.0, 260.0), 55.0, [(3, 0.08, 0.5)]),
)


def clutter(seed: int = 4) -> tuple[list[np.ndarray], list[tuple[float, float, float]]]:
    """Sixteen blobs of random colours on the frame's four edges, cut by them: outlines
    (N, 2) [px] and colours."""
    rng = np.random.default_rng(seed)
    outlines, colours = [], []
    for k in range(16):
        t = rng.uniform(0, 1)
        centre = [(t * 640, 0), (640, t * 480), (t * 640, 480), (0, t * 480)][k % 4]
        harmonics = [(2, 0.1, rng.uniform(0, 6)), (3, 0.05, 1.0)]
        outlines.append(syn.blob_outline(centre, rng.uniform(50, 95), harmonics, rng.uniform(0, 6)))
        colours.append(tuple(rng.uniform(20, 235, 3)))
    return outlines, colours


def bench_photo(objects=ON_BOARD, board: bool = True, seed: int = 3) -> np.ndarray:
    """RGB uint8 (480, 640, 3): the clutter, the board (unless ``board`` is False) and the
    objects on it (at most two, blue then red)."""
    outlines, colours = clutter()
    if board:
        outlines.append(BOARD)
        colours.append(BOARD_RGB)
    outlines += list(objects)
    colours += list(OBJECT_RGB[: len(objects)])
    return syn.render(outlines, colours, STYLE, seed=seed)
