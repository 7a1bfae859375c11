"""Synthetic RGB-D frames with exactly known support plane, objects and intrinsics (shared
by the RGB-D tests and the bench).

A pinhole camera (`symgrasp.planner.intrinsics.Intrinsics`, optical frame: x right, y
down, z forward) looks at a support plane tilted by ``tilt_deg`` about the optical x axis
from ``height_m`` above it. Objects are boxes and upright cylinders standing on it, given
in the plane's frame (`PlaneScene.T_cam_plane`: z up towards the camera, x, y in the
plane). Each pixel's ray is cast exactly (slabs for boxes, the quadratic for cylinders),
so the depth is exact at the pixel centre, and the colour is supersampled (`SUPERSAMPLE`
rays a side) with the objects' tops a little brighter than their sides.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from symgrasp.planner.intrinsics import Intrinsics

SUPERSAMPLE = 2  # colour rays per pixel side


@dataclass(frozen=True)
class Box:
    """A box on the plane: centre (x, y) [m], size (a along its yaw, b across) [m],
    height [m], yaw about the plane's z [rad], RGB colour."""

    centre: tuple[float, float]
    size: tuple[float, float]
    height: float
    yaw: float = 0.0
    rgb: tuple[float, float, float] = (40.0, 90.0, 210.0)


@dataclass(frozen=True)
class Cylinder:
    """An upright cylinder on the plane: centre (x, y) [m], radius, height [m], colour."""

    centre: tuple[float, float]
    radius: float
    height: float
    rgb: tuple[float, float, float] = (200.0, 60.0, 40.0)


@dataclass(frozen=True)
class PlaneScene:
    """A camera, a support plane and what stands on it.

    Attributes:
        intrinsics: the camera's; image size ``width`` x ``height`` [px].
        height_m: the camera's height above the plane [m].
        tilt_deg: the optical axis' angle from the plane's downward normal [deg].
        objects: boxes and cylinders, in the plane frame.
        table_rgb: the support's colour.
    """

    intrinsics: Intrinsics = field(default_factory=lambda: Intrinsics(600.0, 600.0, 319.5, 239.5))
    width: int = 640
    height: int = 480
    height_m: float = 0.6
    tilt_deg: float = 20.0
    objects: tuple[Box | Cylinder, ...] = ()
    table_rgb: tuple[float, float, float] = (150.0, 140.0, 120.0)

    @property
    def T_cam_plane(self) -> np.ndarray:
        """The plane frame in the optical frame, (4, 4): z the normal towards the camera,
        x along the optical x axis, origin where the optical axis meets the plane."""
        t = np.deg2rad(self.tilt_deg)
        z = np.array([0.0, np.sin(t), -np.cos(t)])  # towards the camera: -forward, tilted
        x = np.array([1.0, 0.0, 0.0])
        T = np.eye(4)
        T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
        T[:3, 3] = [0.0, 0.0, self.height_m / np.cos(t)]
        return T

    @property
    def normal_opt(self) -> np.ndarray:
        """The plane's unit normal towards the camera, optical frame, (3,)."""
        return self.T_cam_plane[:3, 2].copy()

    @property
    def offset_m(self) -> float:
        """d of ``normal . p + d = 0`` [m]: the camera's height above the plane."""
        return float(self.height_m)


def _hits(scene: PlaneScene, rays_opt: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t (N,) along rays with z = 1, i.e. the depth [m], object index (N,) (-1: plane),
    top (N,) bool: the hit is an object's top face)."""
    T = scene.T_cam_plane
    R = T[:3, :3]
    origin = R.T @ (-T[:3, 3])  # the camera centre in the plane frame
    d = rays_opt @ R  # directions in the plane frame (N, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        best = np.where(d[:, 2] < 0, -origin[2] / d[:, 2], np.inf)
    which = np.full(len(d), -1)
    top = np.zeros(len(d), bool)
    for k, obj in enumerate(scene.objects):
        o = origin - np.array([*obj.centre, 0.0])
        if isinstance(obj, Box):
            c, s = np.cos(obj.yaw), np.sin(obj.yaw)
            rot = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # plane -> box
            ol, dl = rot @ o, d @ rot.T
            lo = np.array([-obj.size[0] / 2, -obj.size[1] / 2, 0.0])
            hi = np.array([obj.size[0] / 2, obj.size[1] / 2, obj.height])
            with np.errstate(divide="ignore", invalid="ignore"):
                t1, t2 = (lo - ol) / dl, (hi - ol) / dl
            near = np.nanmax(np.minimum(t1, t2), axis=1)
            far = np.nanmin(np.maximum(t1, t2), axis=1)
            hit = (near <= far) & (near > 0)
            on_top = np.abs(ol[2] + near * dl[:, 2] - obj.height) < 1e-9
        else:
            a = d[:, 0] ** 2 + d[:, 1] ** 2
            b = 2 * (o[0] * d[:, 0] + o[1] * d[:, 1])
            cc = o[0] ** 2 + o[1] ** 2 - obj.radius**2
            disc = b * b - 4 * a * cc
            with np.errstate(invalid="ignore", divide="ignore"):
                side = (-b - np.sqrt(disc)) / (2 * a)
                cap = (obj.height - o[2]) / d[:, 2]
            z_side = o[2] + side * d[:, 2]
            side_ok = (disc >= 0) & (side > 0) & (z_side >= 0) & (z_side <= obj.height)
            pc = o[:2] + cap[:, None] * d[:, :2]
            cap_ok = (cap > 0) & (np.sum(pc * pc, axis=1) <= obj.radius**2)
            near = np.where(cap_ok, cap, np.where(side_ok, side, np.inf))
            hit = cap_ok | side_ok
            on_top = cap_ok
        closer = hit & (near < best)
        best = np.where(closer, near, best)
        which = np.where(closer, k, which)
        top = np.where(closer, on_top, top)
    return best, which, top


def _rays(scene: PlaneScene, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return scene.intrinsics.rays(np.column_stack([u.ravel(), v.ravel()]))


def render_rgbd(
    scene: PlaneScene,
    noise_m: float = 0.0,
    noise_rgb: float = 3.0,
    seed: int = 0,
    supersample: int = SUPERSAMPLE,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(colour RGB uint8 (H, W, 3), depth float32 (H, W) [m], labels int (H, W): the
    object index hit at each pixel centre, -1 for the plane).

    Args:
        noise_m: Gaussian noise added to the depth [m].
        noise_rgb: Gaussian noise added to the colour [grey levels].
        seed: the noise's seed.
        supersample: colour rays per pixel side (1: the pixel centre's, as the depth).
    """
    rng = np.random.default_rng(seed)
    vv, uu = np.mgrid[0 : scene.height, 0 : scene.width].astype(float)
    depth, which, top = _hits(scene, _rays(scene, uu, vv))
    colours = np.array([o.rgb for o in scene.objects] + [scene.table_rgb], float)
    image = np.zeros((scene.height * scene.width, 3))
    n = supersample
    for du in (np.arange(n) + 0.5) / n - 0.5:
        for dv in (np.arange(n) + 0.5) / n - 0.5:
            w, on_top = (which, top) if n == 1 else _hits(scene, _rays(scene, uu + du, vv + dv))[1:]
            shade = np.where(w < 0, 1.0, np.where(on_top, 1.0, 0.8))
            image += colours[w] * shade[:, None]
    image /= n * n
    image = image.reshape(scene.height, scene.width, 3) + noise_rgb * rng.standard_normal(
        (scene.height, scene.width, 3)
    )
    depth = depth.reshape(scene.height, scene.width)
    depth = depth + noise_m * rng.standard_normal(depth.shape)
    depth[~np.isfinite(depth)] = 0.0
    colour = np.clip(np.round(image), 0, 255).astype(np.uint8)
    return colour, depth.astype(np.float32), which.reshape(scene.height, scene.width)
