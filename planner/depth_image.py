"""Depth images: read from a file, checked, converted to metres with the invalid pixels
marked.

Depth is the distance along the optical axis (z of the optical frame,
`symgrasp.planner.intrinsics`) [m], registered to the colour image (the same pixels).
Invalid readings -- zero (a sensor's "no return"), negative, NaN, infinite, or beyond
`MAX_DEPTH_M` -- become NaN, and stay NaN: nothing downstream averages them in.

Files: a ``.npy`` array of shape (H, W) or (H, W, 1) in metres (any float or integer dtype;
``depth_scale`` multiplies it when given), or a 16-bit PNG of integer units, millimetres
unless ``depth_scale`` [m per unit] says otherwise (RealSense: 0.001; 1e-4 for
deci-millimetres).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from symgrasp.planner.errors import PlannerError

PNG_SCALE_M = 1e-3  # a 16-bit PNG's unit without --depth-scale: millimetres
MAX_DEPTH_M = 20.0  # farther readings are invalid (no tabletop sensor reaches this)


def as_depth(depth: np.ndarray, shape: tuple[int, int] | None = None) -> np.ndarray:
    """A depth image (H, W) or (H, W, 1) [m] checked and converted: float32 (H, W) [m],
    NaN where invalid (module docstring); a new array.

    Args:
        depth: the depth image, any real dtype.
        shape: the colour image's (H, W), which the depth must match, or None.

    Raises:
        PlannerError: not a real-valued array of that shape, or no valid pixel.
    """
    if not isinstance(depth, np.ndarray) or depth.dtype.kind not in "uif":
        kind = depth.dtype if isinstance(depth, np.ndarray) else type(depth).__name__
        raise PlannerError(f"depth must be a real-valued NumPy array, got {kind}")
    if depth.ndim == 3 and depth.shape[2] == 1:
        depth = depth[..., 0]
    if depth.ndim != 2:
        raise PlannerError(f"depth must have shape (H, W) or (H, W, 1), got {depth.shape}")
    if shape is not None and depth.shape != tuple(shape):
        raise PlannerError(
            f"depth is {depth.shape[1]}x{depth.shape[0]} px but the colour image is "
            f"{shape[1]}x{shape[0]}: they must be registered, pixel for pixel"
        )
    out = depth.astype(np.float32)  # a copy
    with np.errstate(invalid="ignore"):
        out[~((out > 0) & (out <= MAX_DEPTH_M))] = np.nan
    if not np.isfinite(out).any():
        raise PlannerError("depth has no valid pixel (all zero, NaN or out of range)")
    return out


def read_depth(path: Path, depth_scale: float | None = None) -> np.ndarray:
    """A depth file (module docstring) as float32 (H, W) [m], NaN where invalid.

    Args:
        path: a ``.npy`` file [m] or a 16-bit PNG [units].
        depth_scale: metres per unit of the file (default: 1 for .npy, 0.001 for PNG).

    Raises:
        PlannerError: a missing or unreadable file, a PNG that is not 16-bit single
            channel, a bad scale, or a bad array (`as_depth`).
    """
    if depth_scale is not None and not (np.isfinite(depth_scale) and depth_scale > 0):
        raise PlannerError(f"depth scale must be a positive number, got {depth_scale}")
    name = str(path)
    if not path.is_file():
        raise PlannerError(f"cannot read depth {name!r}: no such file")
    if path.suffix.lower() == ".npy":
        try:
            raw = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as err:
            raise PlannerError(
                f"cannot read depth {name!r}: not a NumPy .npy file ({err})"
            ) from None
        scale = 1.0 if depth_scale is None else depth_scale
    else:
        raw = cv2.imread(name, cv2.IMREAD_UNCHANGED)
        if raw is None:
            raise PlannerError(f"cannot read depth {name!r}: not a .npy or an image file")
        if raw.dtype != np.uint16 or raw.ndim != 2:
            raise PlannerError(
                f"depth image {name!r} must be a 16-bit single-channel PNG, got {raw.dtype} "
                f"with shape {raw.shape}"
            )
        scale = PNG_SCALE_M if depth_scale is None else depth_scale
    if raw.dtype.kind not in "uif":
        raise PlannerError(f"depth {name!r} must hold real numbers, got dtype {raw.dtype}")
    return as_depth(raw.astype(np.float32) * np.float32(scale))
