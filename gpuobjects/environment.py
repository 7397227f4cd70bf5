"""The environment: radiance arriving from infinitely far away, by direction.

An :class:`Environment` is an equirectangular (latitude-longitude) image in
linear RGB, read by OpenImageIO from EXR, HDR or PNG/JPEG (8- and 16-bit
files are taken as sRGB-encoded and decoded to linear). It is the background
behind the objects (unless ``background = false``) and what mirrors and
refractions see. A scene without one sees its background colour in every
direction.

Mapping (world space, +y up), the same in ``shaders/lighting/environment.glsl``::

    u = 0.5 + atan2(w.x, -w.z) / (2 pi)     # -z at the image centre, +x at u = 0.75
    v = acos(w.y) / pi                      # +y at the top row

Lookups are bilinear between texel centres, repeating in u and clamped in v,
as the GL texture unit filters; :meth:`Environment.radiance` is the float64
twin of that lookup.

:func:`studio` is the environment the project ships (``scenes/env/``,
written by ``scenes/env/make_studio.py``): a graded sky, two soft boxes, a
warm horizon and a checkered floor, all analytic.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError
from .fields import Fields


def direction_to_uv(dirs) -> tuple[np.ndarray, np.ndarray]:
    """Equirectangular (u, v) in [0, 1] of unit world directions (R, 3)."""
    d = np.asarray(dirs, dtype=np.float64)
    u = 0.5 + np.arctan2(d[:, 0], -d[:, 2]) / (2.0 * np.pi)
    v = np.arctan2(np.hypot(d[:, 0], d[:, 2]), d[:, 1]) / np.pi
    return u, v


def uv_to_direction(u, v) -> np.ndarray:
    """Inverse of :func:`direction_to_uv`: (..., 3) unit directions."""
    phi = (np.asarray(u) - 0.5) * 2.0 * np.pi
    theta = np.asarray(v) * np.pi
    s = np.sin(theta)
    return np.stack([s * np.sin(phi), np.cos(theta), -s * np.cos(phi)], axis=-1)


def texel_directions(width: int, height: int) -> np.ndarray:
    """(H, W, 3) directions through the texel centres of an equirectangular image."""
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(height) + 0.5) / height
    return uv_to_direction(*np.meshgrid(u, v))


def sample_bilinear(pixels: np.ndarray, u, v) -> np.ndarray:
    """GL_LINEAR lookup of ``pixels`` (H, W, C): repeat in u, clamp to edge in v."""
    h, w = pixels.shape[:2]
    x = (np.asarray(u) - np.floor(u)) * w - 0.5
    y = np.asarray(v) * h - 0.5
    x0 = np.floor(x)
    y0 = np.floor(y)
    fx = (x - x0)[:, None]
    fy = (y - y0)[:, None]
    i0 = x0.astype(np.int64) % w
    i1 = (i0 + 1) % w
    j0 = np.clip(y0.astype(np.int64), 0, h - 1)
    j1 = np.clip(y0.astype(np.int64) + 1, 0, h - 1)
    p = pixels.astype(np.float64, copy=False)
    top = (1.0 - fx) * p[j0, i0] + fx * p[j0, i1]
    bottom = (1.0 - fx) * p[j1, i0] + fx * p[j1, i1]
    return (1.0 - fy) * top + fy * bottom


@dataclass(frozen=True, eq=False)
class Environment:
    """An equirectangular environment image.

    pixels : (H, W, 3) float32 linear RGB, row 0 = straight up
    intensity : scale applied to every lookup
    background : shown behind the objects (else the scene's background colour is)
    """

    pixels: np.ndarray
    intensity: float = 1.0
    background: bool = True
    path: Path | None = None

    def __post_init__(self):
        p = np.ascontiguousarray(self.pixels, dtype=np.float32)
        if p.ndim != 3 or p.shape[2] != 3 or p.shape[0] < 1 or p.shape[1] < 2:
            raise InputError(f"an environment needs an (H, W, 3) image with W >= 2, got shape {p.shape}",
                             file=self.path, key="file")
        if not np.all(np.isfinite(p)) or p.min() < 0.0:
            raise InputError("environment pixels must be finite and >= 0", file=self.path, key="file")
        object.__setattr__(self, "pixels", p)

    @property
    def size(self) -> tuple[int, int]:
        return self.pixels.shape[1], self.pixels.shape[0]

    def radiance(self, dirs) -> np.ndarray:
        """(R, 3) float64 radiance arriving from unit world directions ``dirs``."""
        u, v = direction_to_uv(dirs)
        return self.intensity * sample_bilinear(self.pixels, u, v)

    @classmethod
    def from_fields(cls, f: Fields) -> "Environment":
        from .images import read_environment

        path = f.path("file")
        intensity = f.number("intensity", 1.0, minimum=0.0)
        background = f.boolean("background", True)
        try:
            pixels = read_environment(path)
            return cls(pixels, float(intensity), bool(background), path)
        except InputError as exc:
            raise f.error("file", f"{path.name}: {exc.message}") from None


# -- the shipped environment ----------------------------------------------------
def studio_radiance(dirs) -> np.ndarray:
    """Analytic studio environment: radiance (R, 3) for unit world directions.

    A sky graded from a pale horizon to blue at the zenith, two soft boxes
    (radiance up to 6) and a warm band at the horizon; below the horizon a
    checkered floor (squares of half a unit seen from one unit above it),
    fading into a haze at the horizon; three coloured panels stand on the
    horizon."""
    d = np.asarray(dirs, dtype=np.float64)
    y = d[:, 1]
    up = np.clip(y, 0.0, 1.0)[:, None]
    sky = (1.0 - up) * np.array([0.85, 0.88, 0.95]) + up * np.array([0.18, 0.35, 0.75])
    warm = np.exp(-(y / 0.06) ** 2)[:, None] * np.array([0.9, 0.55, 0.25])
    color = sky + warm

    def soft_box(center, half_angle, level):
        c = np.asarray(center, dtype=np.float64)
        c = c / np.linalg.norm(c)
        angle = np.arccos(np.clip(d @ c, -1.0, 1.0))
        edge = np.clip((half_angle - angle) / 0.03 + 0.5, 0.0, 1.0)
        return edge[:, None] * level

    color = color + soft_box([-0.6, 0.7, 0.4], 0.22, np.array([6.0, 5.8, 5.4]))
    color = color + soft_box([0.8, 0.45, -0.3], 0.15, np.array([2.5, 3.0, 4.0]))
    # Coloured panels standing on the horizon, so that what a refraction or
    # a mirror shows can be told apart by direction.
    azimuth = np.arctan2(d[:, 0], -d[:, 2])
    for center, hue in ((1.2, [0.8, 0.12, 0.08]), (-1.9, [0.1, 0.55, 0.2]), (2.8, [0.9, 0.75, 0.1])):
        da = np.angle(np.exp(1j * (azimuth - center)))
        panel = (np.clip((0.18 - np.abs(da)) / 0.02 + 0.5, 0.0, 1.0)
                 * np.clip((0.35 - y) / 0.02 + 0.5, 0.0, 1.0) * (y > 0.0))
        color = color * (1.0 - panel[:, None]) + panel[:, None] * np.array(hue)

    below = y < 0.0
    if below.any():
        db = d[below]
        with np.errstate(divide="ignore"):
            scale = 1.0 / np.maximum(-db[:, 1], 1e-6)
        gx, gz = db[:, 0] * scale, db[:, 2] * scale
        # A checker at one unit, smoothed over a band so it stays filterable.
        s = np.sin(2.0 * np.pi * gx) * np.sin(2.0 * np.pi * gz)
        check = 0.5 + 0.5 * np.tanh(6.0 * s)
        floor = (0.08 + 0.7 * check)[:, None] * np.array([0.95, 0.9, 0.85])
        haze = np.exp(-8.0 * -db[:, 1])[:, None]
        color[below] = haze * (0.85 * np.array([0.75, 0.72, 0.7])) + (1.0 - haze) * floor + warm[below]
    return color


def studio(width: int = 512, height: int = 256) -> np.ndarray:
    """The studio environment sampled at texel centres: (H, W, 3) float32."""
    dirs = texel_directions(width, height).reshape(-1, 3)
    return studio_radiance(dirs).reshape(height, width, 3).astype(np.float32)
