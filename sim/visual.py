"""Visual randomisation of a scene from a seed: lights, shadows, table texture, object colour.

`random_visual(seed)` draws a `VisualSpec` from ``np.random.default_rng([seed,
VISUAL_STREAM])`` (a stream of its own, independent of the pose draws); `VisualSpec.apply`
writes it into the scene's MJCF before it is compiled (`symgrasp.sim.compose.build_scene(...,
visual=spec)`). No spec (``visual=None``) is the look of ``assets/adept1/scene.xml``. The
sensor part (noise, defocus blur) is a post-process of the wrist image, not of the scene:
`symgrasp.sim.render.Sensor` with this spec's ``noise_sigma`` and ``blur_sigma``.

What is drawn, and the constraints that keep the object visible to
`symgrasp.planner.silhouette.find_silhouettes` (each measured over random seeds, see the README):

- Lights: the two spotlights of scene.xml (``key``, ``fill``) aimed at the middle of the
  workspace from a random direction (tilt from the vertical up to `MAX_TILT`, any
  azimuth), at `LIGHT_DISTANCE`, both casting shadows, and the headlight. Their
  intensities are drawn as an exposure (the sum of all of them, `EXPOSURE`: at most 1.2,
  so a table colour of 0.8 does not saturate), a shadow ratio (`SHADOW_RATIO`: the
  headlight's ambient plus diffuse part of it, which is all a point in both spotlights'
  shadow keeps), the key light's share of the spotlights and the ambient's share of the
  headlight. Constraint: the shadow ratio is at least 0.55, because the silhouette counts
  a pixel whose colour is the table colour scaled by 0.45 .. 1.12 as table (its
  ``shadow_ratio``); a darker shadow (the arm's, the object's own) would be an object.
  Measured in rendered views: a shadow keeps 0.68 to 0.75 of the lit table's grey levels
  at drawn ratios 0.55 to 0.6 (the spotlights' cone attenuation dims the lit side).
- Table: a MuJoCo builtin 2-D texture, ``checker``, ``gradient`` or ``flat``, of a random
  colour (each channel in `TABLE_RGB`) whose second colour is the first scaled by a
  brightness factor in `TABLE_SHADE` plus a small hue jitter (`TABLE_HUE_JITTER` per
  channel): a pattern of brightness, which the silhouette's shadow-tolerant distance
  reads as table, with a small colour change that its threshold absorbs. The table is
  matte (`TABLE_SPECULAR`: a specular highlight where it is lit is white added outside
  the shadows, and such a shadow edge read as an object). Checker squares
  are `CHECKER_SQUARE` wide (about 4 px in the inspection view, averaged out by the
  silhouette's low-pass); a gradient spans the table once (smooth across any one view,
  absorbed by the silhouette's quadratic table model).
- Object: a random colour (each channel uniform in [0, 1]) redrawn until its contrast
  with both table colours is at least `MIN_CONTRAST`. Contrast is the silhouette's own
  measure on the reflectances: |c - k t| with k = clip(c.t / t.t, 0.45, 1.12), the
  distance of the object colour c from the best shaded copy of the table colour t; an
  object that is the table colour darker or lighter (a grey box on a grey table) has
  none and vanishes, whatever the lighting. 0.25 is 0.25 x 255 x 0.8 x 0.55 = 28 grey
  levels in the deepest shadow at the lowest exposure, above the silhouette's 18-level
  floor. Measured without the constraint: 1 seed in 30 (22, contrast 0.04) made every
  object vanish; with it none of 300 views (10 objects x 30 seeds) lost its object.

What the silhouette still gets wrong under random looks (300 views, `tests/test_visual.py`):
the largest silhouette is always the object, its IoU with the segmentation has a median of
0.985 to 0.999 per object, 4 views are under 0.96 (a concave object's own shadow in its
concavity joins the outline: u_shape 0.927 and 0.950, banana 0.955 and 0.958), and 3
seeds in 30 add small spurious regions along the arm's strong shadow edges (the
silhouette's quadratic table model, fitted over a view half in shadow, leaves the lit
table above its 1.12 brightness ratio there).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from dm_control import mjcf

from symgrasp.planner.silhouette import SilhouetteConfig
from symgrasp.sim.errors import SimError

VISUAL_STREAM = 13  # second seed word of the visual draws (independent of the pose seed)
# Where the lights aim (the middle of symgrasp.sim.workspace.WORKSPACE on the table top) [m].
LIGHT_TARGET = (0.51, 0.0, 0.5)
LIGHT_DISTANCE = 1.7  # [m] (scene.xml's key light is 1.7 m above the table)
MAX_TILT = np.deg2rad(40.0)  # largest angle of a light from the vertical [rad]
# Illumination, head-on, of a lit point (the sum of every light's intensity).
EXPOSURE = (0.8, 1.2)
# Brightness kept where both spotlights are blocked (ambient plus headlight over the total);
# the silhouette counts down to 0.45 of the table colour as table.
SHADOW_RATIO = (0.55, 0.8)
KEY_SHARE = (0.6, 0.9)  # the key light's share of the spotlights' intensity
AMBIENT_SHARE = (0.5, 0.9)  # the headlight ambient's share of the unshadowed part
SHADOW_SIZE = 1024  # shadow map [texels]: ~3 mm at the table (2048 costs 25 % more)
TEXTURES = ("checker", "gradient", "flat")
TABLE_RGB = (0.2, 0.8)  # range of each channel of the table's first colour
TABLE_SHADE = (0.75, 0.95)  # second colour = first x this factor (+ jitter)
TABLE_HUE_JITTER = 0.03  # largest change of a channel of the second colour
CHECKER_SQUARE = 0.002  # [m]
# A matte table: a specular reflection adds white where the table is lit and not in the
# shadows, so a shadow would not be the table colour scaled (MuJoCo's default is 0.5).
TABLE_SPECULAR = 0.0
TABLE_SIZE = (0.8, 1.2)  # the table top's extent (table_top geom in scene.xml) [m]
MIN_CONTRAST = 0.25  # object-table contrast (reflectance units; x 255 grey levels)
COLOUR_ATTEMPTS = 1000
# The sensor of `--visual random` (symgrasp.sim.render.Sensor): Gaussian noise and defocus blur.
NOISE_SIGMA = 3.0  # [grey levels]
BLUR_SIGMA = 0.7  # [px]


@dataclass(frozen=True)
class Light:
    """One spotlight aimed at `LIGHT_TARGET`.

    Attributes:
        direction: unit vector the light shines along (z < 0), shape (3,).
        diffuse: diffuse intensity (the same on every channel).
    """

    direction: tuple[float, float, float]
    diffuse: float

    @property
    def position(self) -> np.ndarray:
        """Where the light is: `LIGHT_DISTANCE` back from the target [m], shape (3,)."""
        return np.asarray(LIGHT_TARGET) - LIGHT_DISTANCE * np.asarray(self.direction)


@dataclass(frozen=True)
class VisualSpec:
    """The look of one scene (see the module docstring for the ranges).

    Attributes:
        seed: the seed it was drawn from.
        key: the key light; fill: the fill light (both cast shadows).
        ambient: headlight ambient intensity; headlight: headlight diffuse intensity.
        texture: the table's builtin texture, one of `TEXTURES`.
        table_rgb1: the table's first colour (RGB in [0, 1]); table_rgb2: its second.
        object_rgb: every object's colour (RGB in [0, 1]).
        noise_sigma: sensor noise of the wrist images [grey levels].
        blur_sigma: defocus blur of the wrist images (Gaussian) [px].
    """

    seed: int
    key: Light
    fill: Light
    ambient: float
    headlight: float
    texture: str
    table_rgb1: tuple[float, float, float]
    table_rgb2: tuple[float, float, float]
    object_rgb: tuple[float, float, float]
    noise_sigma: float = NOISE_SIGMA
    blur_sigma: float = BLUR_SIGMA

    def __post_init__(self) -> None:
        if self.texture not in TEXTURES:
            raise SimError(f"unknown table texture {self.texture!r}; choose from {TEXTURES}")
        if self.noise_sigma < 0 or self.blur_sigma < 0:
            raise SimError("sensor noise and blur must be >= 0")

    @property
    def shadow_ratio(self) -> float:
        """Brightness kept where both spotlights are blocked (lights head-on)."""
        unshadowed = self.ambient + self.headlight
        return unshadowed / (unshadowed + self.key.diffuse + self.fill.diffuse)

    def to_dict(self) -> dict[str, Any]:
        """The spec as plain JSON types (for the episode record)."""
        out = asdict(self)
        out["key"]["position"] = [round(float(x), 6) for x in self.key.position]
        out["fill"]["position"] = [round(float(x), 6) for x in self.fill.position]
        return out

    def apply(self, root: mjcf.RootElement, objects: list[mjcf.RootElement]) -> None:
        """Write the spec into the scene's MJCF (before compiling).

        Args:
            root: the scene (``assets/adept1/scene.xml`` with its lights ``key`` and
                ``fill`` and its material ``tabletop``).
            objects: the attached object models, whose geoms get ``object_rgb``.
        """
        root.visual.quality.shadowsize = SHADOW_SIZE
        root.visual.headlight.ambient = [self.ambient] * 3
        root.visual.headlight.diffuse = [self.headlight] * 3
        for name, light in (("key", self.key), ("fill", self.fill)):
            element = root.find("light", name)
            element.pos = light.position
            element.dir = light.direction
            element.diffuse = [light.diffuse] * 3
            element.castshadow = True
        # A builtin checker texture is one tile of 2 x 2 squares, repeated over the top.
        checker = self.texture == "checker"
        width = 32 if checker else 256
        repeat = [size / (2 * CHECKER_SQUARE) if checker else 1.0 for size in TABLE_SIZE]
        texture = root.asset.add(
            "texture",
            name="table_random",
            type="2d",
            builtin=self.texture,
            rgb1=self.table_rgb1,
            rgb2=self.table_rgb2,
            width=width,
            height=width,
        )
        table = root.find("material", "tabletop")
        table.texture = texture
        table.texrepeat = repeat
        table.texuniform = False
        table.rgba = [1, 1, 1, 1]
        table.specular = TABLE_SPECULAR
        for model in objects:
            for geom in model.find_all("geom"):
                geom.rgba = [*self.object_rgb, 1.0]


def contrast(colour: np.ndarray, table: np.ndarray) -> float:
    """The silhouette's shadow-tolerant distance of a colour from a table colour.

    Args:
        colour, table: RGB reflectances in [0, 1], shape (3,).

    Returns:
        |c - k t| with k = c.t / t.t clipped to the silhouette's ``shadow_ratio`` range.
    """
    c, t = np.asarray(colour, float), np.asarray(table, float)
    k = np.clip(c @ t / max(t @ t, 1e-12), *SilhouetteConfig().shadow_ratio)
    return float(np.linalg.norm(c - k * t))


def _light(rng: np.random.Generator, diffuse: float) -> Light:
    tilt = MAX_TILT * np.sqrt(rng.uniform())  # uniform over the cap's disc
    azimuth = rng.uniform(0, 2 * np.pi)
    direction = np.array(
        [np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth), -np.cos(tilt)]
    )
    return Light(tuple(round(float(x), 6) for x in direction), round(float(diffuse), 4))


def _draw(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return round(float(rng.uniform(*bounds)), 4)


def _rgb(values: np.ndarray) -> tuple[float, float, float]:
    return tuple(round(float(x), 4) for x in np.clip(values, 0.0, 1.0))


def random_visual(seed: int) -> VisualSpec:
    """The look of episode ``seed``: every draw from ``default_rng([seed, VISUAL_STREAM])``.

    Raises:
        SimError: seed is not a non-negative integer.
    """
    if int(seed) != seed or seed < 0:
        raise SimError(f"visual seed must be a non-negative integer, got {seed}")
    rng = np.random.default_rng([int(seed), VISUAL_STREAM])
    exposure, shadow = _draw(rng, EXPOSURE), _draw(rng, SHADOW_RATIO)
    key_share, ambient_share = _draw(rng, KEY_SHARE), _draw(rng, AMBIENT_SHARE)
    spot = exposure * (1 - shadow)
    key = _light(rng, spot * key_share)
    fill = _light(rng, spot * (1 - key_share))
    ambient = round(exposure * shadow * ambient_share, 4)
    headlight = round(exposure * shadow * (1 - ambient_share), 4)
    texture = TEXTURES[int(rng.integers(len(TEXTURES)))]
    rgb1 = rng.uniform(*TABLE_RGB, size=3)
    rgb2 = rgb1 * rng.uniform(*TABLE_SHADE) + rng.uniform(
        -TABLE_HUE_JITTER, TABLE_HUE_JITTER, size=3
    )
    table_rgb1, table_rgb2 = _rgb(rgb1), _rgb(rgb2)
    for _ in range(COLOUR_ATTEMPTS):
        colour = _rgb(rng.uniform(0.0, 1.0, size=3))
        if min(contrast(colour, table_rgb1), contrast(colour, table_rgb2)) >= MIN_CONTRAST:
            break
    else:  # pragma: no cover (a table colour in TABLE_RGB always leaves room)
        raise SimError(f"no object colour with contrast {MIN_CONTRAST} to the table")
    return VisualSpec(
        seed=int(seed),
        key=key,
        fill=fill,
        ambient=ambient,
        headlight=headlight,
        texture=texture,
        table_rgb1=table_rgb1,
        table_rgb2=table_rgb2,
        object_rgb=colour,
    )
