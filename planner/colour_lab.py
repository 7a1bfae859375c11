"""CIE 1976 L*a*b* of sRGB colours, in NumPy.

OpenCV's `cv2.COLOR_RGB2Lab` documents the same conversion but interpolates it from a
table of colours (within 0.3 of L, a and b of the formulas on random colours, 0.07 typically),
and its first call in a process builds that table: 120 to 200 ms, most of a `symgrasp
plan` on a photo of a bench. Here the formulas themselves (IEC 61966-2-1 for the gamma):

    linear = v / 12.92 if v <= 0.04045 else ((v + 0.055) / 1.055) ** 2.4, per channel
    (X, Y, Z) = M linear, M the sRGB primaries under D65; X /= 0.950456, Z /= 1.088754
    f(t) = t ** (1/3) if t > 0.008856 else 7.787 t + 16 / 116
    L = 116 Y ** (1/3) - 16 if Y > 0.008856 else 903.3 Y
    a = 500 (f(X) - f(Y)), b = 200 (f(Y) - f(Z))
"""

from __future__ import annotations

import numpy as np

_RGB_TO_XYZ = np.array(
    [
        [0.412453, 0.357580, 0.180423],
        [0.212671, 0.715160, 0.072169],
        [0.019334, 0.119193, 0.950227],
    ]
) / np.array([[0.950456], [1.0], [1.088754]])  # rows scaled by the D65 white point


def rgb_to_lab(rgb: np.ndarray) -> np.ndarray:
    """L*a*b* (H, W, 3) float32 of an sRGB image (H, W, 3) with channels in [0, 1]:
    L in [0, 100], a and b about [-128, 127]."""
    v = np.asarray(rgb, dtype=np.float32)
    linear = np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)
    xyz = linear @ _RGB_TO_XYZ.T.astype(np.float32)
    f = np.where(xyz > 0.008856, np.cbrt(xyz), 7.787 * xyz + 16.0 / 116.0)
    y = xyz[..., 1]
    lightness = np.where(y > 0.008856, 116.0 * f[..., 1] - 16.0, 903.3 * y)
    lab = np.stack(
        [lightness, 500.0 * (f[..., 0] - f[..., 1]), 200.0 * (f[..., 1] - f[..., 2])], axis=-1
    )
    return lab.astype(np.float32)
