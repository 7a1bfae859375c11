"""Off-screen rendering of a `Scene`: the wrist camera (RGB, depth, segmentation) and the
scene camera, plus the wrist camera's pinhole model for the planner.

Rendering goes through EGL: importing `sim` sets ``MUJOCO_GL`` before mujoco loads.
Nothing renders unless asked. A process has one GL context, made on first use and kept
for its life, and keeps the ``MjrContext`` (a model's textures, meshes and off-screen
buffers on the GL side) of the last `CACHED_CONTEXTS` asset sets it rendered, keyed by a
digest of exactly what ``MjrContext`` reads from the model (`render_assets_key`): the
episodes a worker runs one after another on the same object reuse both instead of paying
0.2 s or more each for a new ``mujoco.Renderer``. Images follow
the convention of `planner/__init__.py`: row 0 is the top of the picture, (H, W, 3) uint8
RGB. Depth and segmentation are for tests and ground truth only: the planner sees RGB.

The wrist camera's resolution is its ``resolution`` attribute in ``adept1.xml``
(640 x 480), read from the compiled model; its intrinsics follow from ``fovy`` and that
resolution (`wrist_camera`).

Multisampling (MSAA) is chosen per renderer (`SceneRenderer(samples=...)`): the images the
planner sees are rendered without it (`PLANNER_SAMPLES`), films with 4 samples
(`VIDEO_SAMPLES`). Measured (`symgrasp bench --only rendering`, 27 built-ins at the
inspection height): 4 samples cost twice as much per 640 x 480 image on Mesa's software
rasteriser (2 samples are rendered as 4), and buy 0.03 px of mean outline error (0.24
against 0.27 px) and 0.24 mm of median parallax height error (0.37 against 0.61 mm, the
target 2 mm); no silhouette lost. A context per (asset set, samples) is cached.

A `Sensor` makes the wrist RGB images a real camera's: a defocus blur (Gaussian, sigma in
pixels) then additive Gaussian noise (sigma in grey levels) on every channel, rounded and
clipped to uint8 (`sensor_image`). It is a post-process of the rendered image, applied in
`SceneRenderer.wrist_rgb` only (never to the scene camera, depth or segmentation); its
noise comes from one generator per renderer, seeded by ``Sensor.seed``, so the k-th image
of an episode has the same noise on every run.
"""

from __future__ import annotations

import hashlib
import os
from collections import OrderedDict
from dataclasses import dataclass

import cv2
import mujoco
import numpy as np

from symgrasp.planner.camera import PinholeCamera
from symgrasp.sim import GL_BACKEND
from symgrasp.sim.errors import SimError
from symgrasp.sim.frames import pose_matrix
from symgrasp.sim.names import name_to_id
from symgrasp.sim.robot import WRIST_CAMERA
from symgrasp.sim.scene import Scene

SCENE_RESOLUTION = (1280, 720)  # (width, height) of scene-camera frames for videos [px]
NOISE_STREAM = 17  # second seed word of a sensor's noise generator
# MjrContexts a process keeps (asset sets x multisamplings), least recently used out
CACHED_CONTEXTS = 4
PLANNER_SAMPLES = 0  # multisampling of the images the planner sees (see the module docstring)
VIDEO_SAMPLES = 4  # multisampling of films
MAX_GEOMS = 10000  # geoms an MjvScene holds (``mujoco.Renderer``'s default)
# MjModel arrays that MjrContext uploads or sizes its buffers from
_ASSET_PREFIXES = ("tex_", "mesh_", "hfield_", "skin_", "flex_")
_ASSET_ARRAYS = ("geom_type", "geom_size", "geom_dataid", "light_castshadow")
# (light_castshadow: with no light casting one, a context has no shadow map, which is
# never drawn then: the same pixels, made in 28 instead of 71 ms; docs/RESULTS.md)
# Drawn for the scene camera only: the wrist camera looks down at the table from above it
# and never sees the floor (the one reflective geom, whose reflection is the whole scene
# drawn a second time, mirrored) or the sky; without them a wrist image costs about half
# as much, pixel for pixel the same (tests/test_render.py; docs/RESULTS.md, "Episode
# speed, fourth round").
WRIST_UNSEEN = (mujoco.mjtRndFlag.mjRND_REFLECTION, mujoco.mjtRndFlag.mjRND_SKYBOX)
# The floor's geom group (it alone, ``assets/adept1/scene.xml``), not drawn for the wrist
# camera either: its plane is a grid of lit quads, which cost four fifths of what was left
# of a 320 x 240 wrist image on Mesa's software rasteriser (docs/RESULTS.md, "Moving
# objects", session 4).
FLOOR_GROUP = 1


@dataclass(frozen=True)
class Sensor:
    """The wrist camera's sensor: defocus blur, then Gaussian noise.

    Attributes:
        noise_sigma: standard deviation of the additive noise [grey levels], >= 0.
        blur_sigma: standard deviation of the Gaussian defocus blur [px], >= 0 (0: none).
        seed: seed of the noise (the generator is ``default_rng([seed, NOISE_STREAM])``).
    """

    noise_sigma: float
    blur_sigma: float
    seed: int = 0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.noise_sigma) and self.noise_sigma >= 0):
            raise SimError(f"sensor noise must be >= 0 grey levels, got {self.noise_sigma}")
        if not (np.isfinite(self.blur_sigma) and self.blur_sigma >= 0):
            raise SimError(f"defocus blur must be >= 0 px, got {self.blur_sigma}")

    def generator(self) -> np.random.Generator:
        """A fresh noise generator (the same sequence of draws for the same seed)."""
        return np.random.default_rng([int(self.seed), NOISE_STREAM])


def sensor_image(rgb: np.ndarray, sensor: Sensor, rng: np.random.Generator) -> np.ndarray:
    """The image a sensor records of a rendered (sharp, noiseless) one.

    Args:
        rgb: rendered image, shape (H, W, 3) uint8.
        sensor: blur and noise.
        rng: noise generator (draws H x W x 3 normal values when noise_sigma > 0).

    Returns:
        Blurred (Gaussian, ``sensor.blur_sigma`` px, borders reflected), noisy
        (``sensor.noise_sigma`` grey levels), rounded and clipped image, (H, W, 3) uint8.
    """
    image = rgb.astype(np.float32)
    if sensor.blur_sigma > 0:
        image = cv2.GaussianBlur(image, (0, 0), sensor.blur_sigma)
    if sensor.noise_sigma > 0:
        image += rng.standard_normal(image.shape, dtype=np.float32) * sensor.noise_sigma
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def _gl_help() -> str:
    """What to do when no renderer can be made, naming the GL backend mujoco chose."""
    backend = getattr(mujoco.GLContext, "__module__", "?").rpartition(".")[2]
    if backend != GL_BACKEND:
        return (
            f"off-screen rendering failed: mujoco chose the {backend!r} GL backend; set "
            f"MUJOCO_GL={GL_BACKEND} before mujoco is first imported (import sim first, or "
            "export it)"
        )
    return (
        f"off-screen rendering failed (MUJOCO_GL={os.environ.get('MUJOCO_GL', 'unset')}): "
        "install libegl1 libgl1-mesa-dri (Debian)"
    )


def render_assets_key(model: mujoco.MjModel) -> bytes:
    """A digest of what ``mujoco.MjrContext(model)`` reads: textures, meshes, height
    fields, skins, flexes, the geoms' types and sizes (planes are uploaded by size),
    whether any light casts a shadow (`_mjr_context` makes no shadow map otherwise), the
    visual settings (``model.vis``: off-screen buffer, shadow map, quality) and the
    model's extent and centre (shadow and fog distances). Two models with the same key
    render identically through one context. 16 bytes."""
    digest = hashlib.blake2b(digest_size=16)
    for name in sorted(dir(model)):
        if name.startswith(_ASSET_PREFIXES) or name in _ASSET_ARRAYS:
            value = getattr(model, name)
            if isinstance(value, np.ndarray):
                digest.update(name.encode())
                digest.update(np.ascontiguousarray(value).tobytes())
    for part in ("global_", "quality", "headlight", "map", "scale", "rgba"):
        struct = getattr(model.vis, part)
        for name in sorted(dir(struct)):
            value = getattr(struct, name)
            if not name.startswith("_") and not callable(value):
                digest.update(name.encode())
                digest.update(np.asarray(value, dtype=float).tobytes())
    digest.update(np.asarray([model.stat.extent, *model.stat.center]).tobytes())
    return digest.digest()


class _Contexts:
    """This process's GL context and its cached MjrContexts (`CACHED_CONTEXTS`)."""

    def __init__(self) -> None:
        self.pid: int | None = None
        self.gl: object | None = None
        self.mjr: OrderedDict[bytes, mujoco.MjrContext] = OrderedDict()
        self.scenes: OrderedDict[bytes, mujoco.MjvScene] = OrderedDict()


_CONTEXTS = _Contexts()


def _mjr_context(model: mujoco.MjModel, key: bytes, samples: int) -> mujoco.MjrContext:
    """The MjrContext for a model whose `render_assets_key` is ``key``, its off-screen
    buffer multisampled ``samples`` times, with the process's GL context current; made
    (and the least recently used one freed) when not cached, without a shadow map when
    none of the model's lights casts a shadow."""
    if _CONTEXTS.pid != os.getpid():  # first use, or a forked child: the parent's are not ours
        _CONTEXTS.gl = mujoco.GLContext(*SCENE_RESOLUTION)  # the size is unused under EGL
        _CONTEXTS.mjr = OrderedDict()
        _CONTEXTS.scenes = OrderedDict()
        _CONTEXTS.pid = os.getpid()
    _CONTEXTS.gl.make_current()
    cached = key + bytes([samples])
    context = _CONTEXTS.mjr.get(cached)
    if context is None:
        quality = model.vis.quality
        own = quality.offsamples, quality.shadowsize
        # what MjrContext reads; no shadow map when no light casts a shadow (`_ASSET_ARRAYS`)
        quality.offsamples = samples
        quality.shadowsize = quality.shadowsize if model.light_castshadow.any() else 0
        try:
            context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        finally:
            quality.offsamples, quality.shadowsize = own
        context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        _CONTEXTS.mjr[cached] = context
        while len(_CONTEXTS.mjr) > CACHED_CONTEXTS:
            _CONTEXTS.mjr.popitem(last=False)[1].free()
    _CONTEXTS.mjr.move_to_end(cached)
    mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, context)  # its buffer
    return context


def scene_buffers_key(model: mujoco.MjModel) -> bytes:
    """What ``mjv_makeScene`` sizes an ``MjvScene``'s buffers from besides its geom count:
    the model's skins and flexes (their counts and sizes). Models with the same key draw
    through one scene."""
    sizes = ("nskin", "nskinvert", "nskinface", "nflex", "nflexvert", "nflexedge", "nflexelem")
    return np.array([getattr(model, name) for name in sizes], dtype=np.int64).tobytes()


def _mjv_scene(model: mujoco.MjModel) -> mujoco.MjvScene:
    """The process's ``MjvScene`` (`MAX_GEOMS` geoms) for models whose
    `scene_buffers_key` is the model's, made when not cached (the last `CACHED_CONTEXTS`).

    ``mjv_updateScene`` rewrites every geom, light and camera of it from the model and
    data it is given at each render, so every renderer of a process shares one (all of
    symgrasp's models have neither skins nor flexes): making one cost 44 ms at load 10
    (0.22 s at load 17), about an image, in the first episode of every compiled scene
    (docs/RESULTS.md, "Episode speed"). One renderer draws at a time, and
    ``mujoco.Renderer.render`` restores the flags it sets for depth and segmentation.
    """
    key = scene_buffers_key(model)
    scene = _CONTEXTS.scenes.get(key)
    if scene is None:
        scene = _CONTEXTS.scenes[key] = mujoco.MjvScene(model=model, maxgeom=MAX_GEOMS)
        while len(_CONTEXTS.scenes) > CACHED_CONTEXTS:
            _CONTEXTS.scenes.popitem(last=False)
    _CONTEXTS.scenes.move_to_end(key)
    return scene


class _SharedRenderer(mujoco.Renderer):
    """``mujoco.Renderer`` (its rgb, depth and segmentation modes and read-back) drawing
    through the process's shared GL context and the cached MjrContext of its model.

    It sets the attributes ``mujoco.Renderer.__init__`` would and fetches the MjrContext
    at every `render` (an evicted one is remade); `close` frees nothing (the contexts are
    the process's). tests/test_render.py checks its images against a fresh
    ``mujoco.Renderer``'s, pixel for pixel.
    """

    def __init__(self, model: mujoco.MjModel, key: bytes, width: int, height: int, samples: int):
        buffer = (model.vis.global_.offwidth, model.vis.global_.offheight)
        if width > buffer[0] or height > buffer[1]:
            raise ValueError(f"larger than the model's off-screen buffer {buffer[0]}x{buffer[1]}")
        self._model, self._key, self._samples = model, key, samples
        self._width, self._height = width, height
        self._mjr_context = _mjr_context(model, key, samples)  # the GL context first
        self._scene = _mjv_scene(model)
        self._scene_option = mujoco.MjvOption()
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._depth_rendering = self._segmentation_rendering = False
        self._gl_context = _CONTEXTS.gl

    def render(self, *, out: np.ndarray | None = None) -> np.ndarray:
        self._mjr_context = _mjr_context(self._model, self._key, self._samples)
        return super().render(out=out)

    def close(self) -> None:
        self._mjr_context = None


def wrist_resolution(model: mujoco.MjModel) -> tuple[int, int]:
    """(width, height) of the wrist camera's images [px], from the compiled model."""
    cam = name_to_id(model, "camera", WRIST_CAMERA)
    width, height = (int(x) for x in model.cam_resolution[cam])
    return width, height


def wrist_camera(scene: Scene, size: tuple[int, int] | None = None) -> PinholeCamera:
    """The wrist camera's pinhole model at the scene's current state.

    Intrinsics from the camera's ``fovy`` and resolution (or ``size``, (width, height)
    [px], of a smaller image, `SceneRenderer.wrist_rgb`); ``T_world_cam`` from its world
    pose (``cam_xpos``, ``cam_xmat``: MuJoCo's camera frame, looking along -z, +y up in the
    image), as of the last ``mj_forward`` or ``mj_step``.
    """
    m, d = scene.model, scene.data
    cam = scene.ids.wrist_cam
    T_world_cam = pose_matrix(d.cam_xmat[cam], d.cam_xpos[cam])
    width, height = wrist_resolution(m) if size is None else size
    return PinholeCamera.from_fovy(width, height, float(m.cam_fovy[cam]), T_world_cam)


class SceneRenderer:
    """Renders one scene's cameras off-screen, through the process's shared GL context.

    Args:
        scene: the scene rendered (its current `data`).
        sensor: blur and noise of the wrist RGB images (`sensor_image`), or None for the
            rendered image itself.
        samples: multisampling (MSAA) of every image: `PLANNER_SAMPLES` for what the
            planner sees, `VIDEO_SAMPLES` for films; None for the model's own
            (``visual/quality/offsamples``, MuJoCo's default 4).

    Attributes:
        scene: the scene rendered.
        sensor: the wrist sensor, or None.
        samples: the multisampling of its images.
    """

    def __init__(self, scene: Scene, sensor: Sensor | None = None, samples: int | None = None):
        self.scene = scene
        self.sensor = sensor
        own = int(scene.model.vis.quality.offsamples)
        self.samples = own if samples is None else int(samples)
        self._noise = None if sensor is None else sensor.generator()
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        self._assets = scene.assets_key or render_assets_key(scene.model)
        # the visualisation options of the wrist camera (False) and of the others (True)
        self._options = {True: mujoco.MjvOption(), False: mujoco.MjvOption()}
        self._options[False].geomgroup[FLOOR_GROUP] = 0
        # geom id -> object index (-1 for the robot, the table, the floor)
        self._geom_object = np.full(scene.model.ngeom, -1, dtype=np.int32)
        for k, geoms in enumerate(scene.ids.object_geoms):
            self._geom_object[geoms] = k

    def _renderer(self, width: int, height: int) -> mujoco.Renderer:
        key = (width, height)
        if key not in self._renderers:
            try:
                self._renderers[key] = _SharedRenderer(
                    self.scene.model, self._assets, width, height, self.samples
                )
            except ValueError as err:  # larger than the model's off-screen buffer
                raise SimError(f"cannot render {width}x{height}: {err}") from None
            except Exception as err:  # no GL: ImportError, RuntimeError, mujoco.FatalError
                raise SimError(f"{_gl_help()} ({type(err).__name__}: {err})") from None
        return self._renderers[key]

    def _render(
        self, camera: int | mujoco.MjvCamera, size: tuple[int, int], mode: str
    ) -> np.ndarray:
        r = self._renderer(*size)
        if mode == "depth":
            r.enable_depth_rendering()
        elif mode == "segmentation":
            r.enable_segmentation_rendering()
        else:
            r.disable_depth_rendering()
            r.disable_segmentation_rendering()
        drawn = not (isinstance(camera, int) and camera == self.scene.ids.wrist_cam)
        r.update_scene(self.scene.data, camera=camera, scene_option=self._options[drawn])
        for flag in WRIST_UNSEEN:
            r.scene.flags[flag] = drawn
        return r.render()

    def wrist_rgb(self, size: tuple[int, int] | None = None) -> np.ndarray:
        """Wrist camera colour image, shape (H, W, 3) uint8, row 0 at the top.

        Through the `sensor` (blur, then noise) when the renderer has one. ``size``:
        (width, height) [px] of a smaller image (the same field of view), None for the
        camera's resolution.
        """
        m = self.scene.model
        size = wrist_resolution(m) if size is None else size
        rgb = self._render(self.scene.ids.wrist_cam, size, "rgb")
        if self.sensor is None:
            return rgb
        return sensor_image(rgb, self.sensor, self._noise)

    def wrist_depth(self) -> np.ndarray:
        """Wrist camera depth along the optical axis [m], shape (H, W) float32."""
        m = self.scene.model
        return self._render(self.scene.ids.wrist_cam, wrist_resolution(m), "depth")

    def wrist_segmentation(self) -> np.ndarray:
        """Object index seen at each wrist-camera pixel, -1 for anything else, (H, W) int32.

        Object k is ``scene.names[k]``; visual geoms only (collision geoms are not drawn).
        """
        m = self.scene.model
        seg = self._render(self.scene.ids.wrist_cam, wrist_resolution(m), "segmentation")
        is_geom = seg[:, :, 1] == mujoco.mjtObj.mjOBJ_GEOM
        out = np.full(seg.shape[:2], -1, dtype=np.int32)
        out[is_geom] = self._geom_object[seg[:, :, 0][is_geom]]
        return out

    def scene_rgb(
        self, size: tuple[int, int] = SCENE_RESOLUTION, view: mujoco.MjvCamera | None = None
    ) -> np.ndarray:
        """Scene camera colour image (for videos), shape (H, W, 3) uint8.

        Args:
            size: (width, height) [px], at most the model's off-screen buffer (1280 x 960).
            view: a free camera (lookat, distance, azimuth, elevation) to render from
                instead of the model's fixed ``scene_cam``.
        """
        return self._render(self.scene.ids.scene_cam if view is None else view, size, "rgb")

    def close(self) -> None:
        """Drop this scene's renderers (the shared GL and MjrContexts stay for the next)."""
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()
