"""Synthetic camera images with exactly known object outlines (shared by the vision tests).

Objects are closed polygons in pixel coordinates (u, v) (pixel centres at integers, see
`planner/camera.py`). Coverage is rendered by 8x8 supersampling with ``cv2.fillPoly``, so
a pixel's value is the area fraction of it inside the outline (to 1/64), and the outline
is the ground truth to well under 0.1 px.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

SUPERSAMPLE = 8
_SHIFT = 4  # fractional bits of cv2.fillPoly coordinates


def ellipse_outline(center, axes, angle, n=1500) -> np.ndarray:
    """Dense ellipse polygon (n, 2) [px]: semi-axes (a, b), major axis at ``angle`` [rad]."""
    th = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    local = np.column_stack([axes[0] * np.cos(th), axes[1] * np.sin(th)])
    c, s = np.cos(angle), np.sin(angle)
    return local @ np.array([[c, s], [-s, c]]) + np.asarray(center, dtype=float)


def blob_outline(center, radius, harmonics, angle=0.0, n=1500) -> np.ndarray:
    """Star-shaped smooth blob r(th) = R (1 + sum a_k cos(k th + phi_k)), (n, 2) [px].

    Args:
        harmonics: sequence of (k, a_k, phi_k).
    """
    th = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    r = np.ones_like(th)
    for k, a, phi in harmonics:
        r += a * np.cos(k * th + phi)
    r *= radius
    return np.column_stack([r * np.cos(th + angle), r * np.sin(th + angle)]) + np.asarray(
        center, dtype=float
    )


def random_blob(rng: np.random.Generator, width=640, height=480, scale=(50, 110)) -> np.ndarray:
    """A random smooth blob well inside a width x height image."""
    radius = rng.uniform(*scale)
    harmonics = [(k, rng.uniform(0.0, 0.12 / k), rng.uniform(0, 2 * np.pi)) for k in (2, 3, 4)]
    margin = radius * 1.45 + 10
    center = rng.uniform([margin, margin], [width - margin, height - margin])
    return blob_outline(center, radius, harmonics, rng.uniform(0, 2 * np.pi))


def coverage(outline: np.ndarray, width: int, height: int) -> np.ndarray:
    """Fraction of each pixel inside the polygon, float32 array (height, width) in [0, 1]."""
    lo = np.maximum(np.floor(outline.min(axis=0)).astype(int) - 2, 0)
    hi = np.minimum(np.ceil(outline.max(axis=0)).astype(int) + 3, [width, height])
    size = hi - lo
    hires = np.zeros((size[1] * SUPERSAMPLE, size[0] * SUPERSAMPLE), np.uint8)
    points = ((outline - lo + 0.5) * SUPERSAMPLE - 0.5) * (1 << _SHIFT)
    cv2.fillPoly(hires, [np.round(points).astype(np.int32)], 255, cv2.LINE_8, _SHIFT)
    low = cv2.resize(hires, tuple(size), interpolation=cv2.INTER_AREA).astype(np.float32) / 255
    out = np.zeros((height, width), np.float32)
    out[lo[1] : hi[1], lo[0] : hi[0]] = low
    return out


@dataclass(frozen=True)
class SceneStyle:
    """Appearance of a synthetic scene.

    Attributes:
        table_rgb: table colour (0..255).
        gradient: relative brightness change of the lighting across the image diagonal.
        texture: amplitude of a blurred random texture on the table [grey levels].
        shadow: darkening of the table in the objects' soft shadow (0 = none, 0.4 = 40 %).
        blur_sigma: optical blur [px] (0 = none).
        noise_sigma: additive Gaussian sensor noise [grey levels].
    """

    table_rgb: tuple[float, float, float] = (150.0, 140.0, 120.0)
    gradient: float = 0.0
    texture: float = 0.0
    shadow: float = 0.0
    blur_sigma: float = 0.0
    noise_sigma: float = 0.0


def render(
    outlines: list[np.ndarray],
    colours: list[tuple[float, float, float]],
    style: SceneStyle = SceneStyle(),
    width: int = 640,
    height: int = 480,
    seed: int = 0,
) -> np.ndarray:
    """RGB uint8 image (height, width, 3) of flat-coloured objects on a table."""
    rng = np.random.default_rng(seed)
    vv, uu = np.mgrid[0:height, 0:width].astype(np.float32)
    light = 1.0 + style.gradient * ((uu / width + vv / height) - 1.0)
    table = np.asarray(style.table_rgb, np.float32) * light[..., None]
    if style.texture > 0:
        grain = cv2.GaussianBlur(rng.standard_normal((height, width)).astype(np.float32), (0, 0), 2)
        table = table + (style.texture / grain.std()) * grain[..., None]
    image = table
    covers = [coverage(o, width, height) for o in outlines]
    if style.shadow > 0:
        shade = np.zeros((height, width), np.float32)
        for cov in covers:
            shifted = np.roll(cov, (9, 12), axis=(0, 1))
            shade = np.maximum(shade, cv2.GaussianBlur(shifted, (0, 0), 6))
        image = image * (1.0 - style.shadow * shade)[..., None]
    for cov, rgb in zip(covers, colours, strict=True):
        obj = np.asarray(rgb, np.float32) * light[..., None]
        image = image * (1 - cov[..., None]) + obj * cov[..., None]
    if style.blur_sigma > 0:
        image = cv2.GaussianBlur(image, (0, 0), style.blur_sigma)
    image = image + style.noise_sigma * rng.standard_normal(image.shape).astype(np.float32)
    return np.clip(np.round(image), 0, 255).astype(np.uint8)


def distance_to_outline(points: np.ndarray, outline: np.ndarray) -> np.ndarray:
    """Distance of each point (N, 2) to the closed polygon ``outline`` (M, 2), shape (N,)."""
    a = outline
    ab = np.roll(outline, -1, axis=0) - a
    best = np.full(len(points), np.inf)
    for start in range(0, len(points), 256):
        p = points[start : start + 256, None, :]
        t = np.clip(np.sum((p - a) * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0.0, 1.0)
        d = np.linalg.norm(p - (a + t[..., None] * ab), axis=-1).min(axis=1)
        best[start : start + 256] = d
    return best
