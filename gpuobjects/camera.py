"""The camera: float64 matrices on the CPU, camera-relative data for the GPU.

Conventions (docs/architecture.md, "The frame contract"):

* view space: eye at the origin, looking down -z, +y up; the *view depth* of a
  point is ``d = -z_view`` (positive in front of the camera, world units);
* pixel (row i, column j), row 0 at the top, has its primary ray through
  NDC ``x = 2 (j + 0.5) / W - 1``, ``y = 1 - 2 (i + 0.5) / H``;
* depth buffer: **reversed Z** in a 32-bit float buffer with
  ``glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE)``. Perspective uses an
  infinite-far projection, window depth ``z = near / d`` (far is enforced by a
  clip distance and by the ray casters), so the float's relative precision is
  the depth's relative precision at every distance; cleared to 0 (nothing /
  infinitely far), depth test GREATER. Orthographic depth is affine (meshes
  interpolate it linearly), and a float is precise near 0, so it runs the
  other way: ``z = (d - near) / (far - near)``, cleared to 1, depth test
  LESS; its error is then 2^-24 (d - near), relative precision again (the
  reversed affine form erred by 2^-24 far / d near the camera: 6e-2 at
  near/far = 1e7). :attr:`Camera.depth_clear` and :attr:`Camera.depth_test`.

``depth_mapping = "opengl"`` is OpenGL's default perspective mapping instead,
the one pyrender and most mesh renderers use, for drawing into their
framebuffers and reading their depth (:mod:`gpuobjects.pyrender`,
``gpuobjects composite --plate-depth ndc``): ``z = s (1 - near / d)`` with
``s = far / (far - near)`` (window depth of the standard projection matrix
with depth range [0, 1]), cleared to 1, depth test LESS. Orthographic depth is
the same forward mapping in both.

Every matrix is float64 and named by what it maps: ``view_from_world``,
``clip_from_view``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .errors import InputError


def look_at(eye, target, up) -> np.ndarray:
    """``view_from_world`` (4, 4) float64 for a camera at ``eye`` looking at ``target``."""
    eye = np.asarray(eye, dtype=np.float64)
    forward = np.asarray(target, dtype=np.float64) - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, np.asarray(up, dtype=np.float64))
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    rotation = np.stack([right, true_up, -forward])
    m = np.eye(4)
    m[:3, :3] = rotation
    m[:3, 3] = -rotation @ eye
    return m


@dataclass(frozen=True)
class Camera:
    """A pinhole (perspective) or orthographic camera.

    Parameters
    ----------
    eye, target, up : (3,) float64
        Look-at frame in world units.
    projection : {"perspective", "orthographic"}
    fov_y : float
        Vertical field of view in degrees (perspective).
    view_height : float
        Height of the view in world units (orthographic; scene key ``height``).
    near, far : float
        Clip distances along the viewing axis, ``0 < near < far``.
    resolution : (int, int)
        Width, height in pixels.
    depth_mapping : {"reversed", "opengl"}
        The window depth mapping (module docstring); ``reversed`` is the
        renderer's own, ``opengl`` another renderer's standard one.
    samples : int
        Rays per pixel: 1, or a multisample count of the GL context (colour
        antialiased, every sample its own ray; gpuobjects/gl/samples.py).
    """

    eye: np.ndarray
    target: np.ndarray
    up: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    projection: str = "perspective"
    fov_y: float = 45.0
    view_height: float = 2.0
    near: float = 0.1
    far: float = 100.0
    resolution: tuple[int, int] = (512, 512)
    depth_mapping: str = "reversed"
    samples: int = 1

    DEPTH_MAPPINGS = ("reversed", "opengl")

    def __post_init__(self):
        for name in ("eye", "target", "up"):
            v = np.asarray(getattr(self, name), dtype=np.float64).reshape(3)
            if not np.all(np.isfinite(v)):
                raise InputError(f"must be finite, got {v.tolist()}", where="camera", key=name)
            object.__setattr__(self, name, v)
        if self.projection not in ("perspective", "orthographic"):
            raise InputError("must be 'perspective' or 'orthographic'", where="camera", key="projection")
        forward = self.target - self.eye
        if np.linalg.norm(forward) <= 1e-12 * max(1.0, np.abs(self.eye).max()):
            raise InputError("eye and target are the same point", where="camera", key="target")
        if np.linalg.norm(np.cross(forward, self.up)) <= 1e-12 * np.linalg.norm(forward) * np.linalg.norm(self.up):
            raise InputError("up is zero or parallel to the viewing direction", where="camera", key="up")
        if self.projection == "perspective" and not (0.0 < self.fov_y < 180.0):
            raise InputError(f"must be in (0, 180) degrees, got {self.fov_y:g}", where="camera", key="fov_y")
        if self.projection == "orthographic" and not (self.view_height > 0.0 and np.isfinite(self.view_height)):
            raise InputError(f"must be > 0, got {self.view_height:g}", where="camera", key="height")
        if not (self.near > 0.0 and np.isfinite(self.near)):
            raise InputError(f"must be > 0, got {self.near:g}", where="camera", key="near")
        if not (self.far > self.near and np.isfinite(self.far)):
            raise InputError(f"far ({self.far:g}) must be greater than near ({self.near:g})",
                             where="camera", key="far")
        if self.depth_mapping not in self.DEPTH_MAPPINGS:
            raise ValueError(f"depth_mapping must be one of {self.DEPTH_MAPPINGS}, got {self.depth_mapping!r}")
        w, h = (int(x) for x in self.resolution)
        if w < 1 or h < 1:
            raise InputError(f"must be at least 1 x 1 pixels, got {w} x {h}", where="camera", key="resolution")
        object.__setattr__(self, "resolution", (w, h))
        if int(self.samples) != self.samples or self.samples < 1:
            raise InputError(f"must be a whole number >= 1, got {self.samples!r}", where="camera", key="samples")
        object.__setattr__(self, "samples", int(self.samples))

    # -- shape ----------------------------------------------------------------
    @property
    def width(self) -> int:
        return self.resolution[0]

    @property
    def height(self) -> int:
        return self.resolution[1]

    @property
    def aspect(self) -> float:
        return self.width / self.height

    @property
    def orthographic(self) -> bool:
        return self.projection == "orthographic"

    def with_resolution(self, width: int, height: int) -> "Camera":
        return replace(self, resolution=(width, height))

    def with_samples(self, samples: int) -> "Camera":
        return replace(self, samples=samples)

    @property
    def half_extent(self) -> np.ndarray:
        """(2,) float64: tan of the half angles (perspective) or half sizes (orthographic).

        The view-space ray through NDC (x, y) is ``(x * hx, y * hy, -1)``
        (perspective, from the eye) or starts at ``(x * hx, y * hy, 0)`` and
        goes along -z (orthographic).
        """
        if self.orthographic:
            hy = 0.5 * self.view_height
        else:
            hy = np.tan(np.radians(self.fov_y) * 0.5)
        return np.array([hy * self.aspect, hy])

    # -- matrices (float64) ---------------------------------------------------
    def view_from_world(self) -> np.ndarray:
        return look_at(self.eye, self.target, self.up)

    def world_from_view(self) -> np.ndarray:
        return np.linalg.inv(self.view_from_world())

    def clip_from_view(self) -> np.ndarray:
        """The projection, (4, 4) float64, window depth in [0, 1]: reversed Z for
        perspective (near -> 1), forward for orthographic (near -> 0)."""
        hx, hy = self.half_extent
        n, f = self.near, self.far
        m = np.zeros((4, 4))
        if self.orthographic:
            m[0, 0] = 1.0 / hx
            m[1, 1] = 1.0 / hy
            m[2, 2] = -1.0 / (f - n)     # z_window = (d - near) / (far - near), d = -z_view
            m[2, 3] = -n / (f - n)
            m[3, 3] = 1.0
        else:
            m[0, 0] = 1.0 / hx
            m[1, 1] = 1.0 / hy
            m[2, 3] = n          # clip z = near, clip w = d: z_window = near / d
            m[3, 2] = -1.0
        return m

    # -- depth mapping (must match shaders/common/camera.glsl) ----------------
    @property
    def depth_forward(self) -> bool:
        """Window depth grows with distance (orthographic, or the ``opengl`` mapping)."""
        return self.orthographic or self.depth_mapping == "opengl"

    @property
    def depth_scale(self) -> float:
        """``far / (far - near)``: the ``opengl`` perspective mapping's scale."""
        return self.far / (self.far - self.near)

    def window_depth(self, view_depth):
        d = np.asarray(view_depth, dtype=np.float64)
        if self.orthographic:
            return (d - self.near) / (self.far - self.near)
        with np.errstate(divide="ignore"):
            if self.depth_mapping == "opengl":
                return self.depth_scale * (1.0 - self.near / d)
            return self.near / d

    def view_depth(self, window_depth):
        """Inverse of :meth:`window_depth`; +inf where the buffer holds its cleared value."""
        z = np.asarray(window_depth, dtype=np.float64)
        if self.orthographic:
            return np.where(z < 1.0, self.near + z * (self.far - self.near), np.inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            if self.depth_mapping == "opengl":
                return np.where(z < 1.0, self.near / (1.0 - z / self.depth_scale), np.inf)
            # in place, one float64 array and a mask: a frame's read-back is its largest use
            cleared = ~(z > 0.0)
            d = np.divide(self.near, z, out=z if z is not window_depth else None)
        d[cleared] = np.inf
        return d

    @property
    def depth_clear(self) -> float:
        """The depth buffer's cleared value: nothing drawn (see the module docstring)."""
        return 1.0 if self.depth_forward else 0.0

    @property
    def depth_test(self) -> str:
        """The depth comparison that keeps the nearer fragment (moderngl's spelling)."""
        return "<" if self.depth_forward else ">"

    # -- rays (float64, world space) ------------------------------------------
    def pixel_ndc(self, offset=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """NDC of every pixel centre (+ ``offset`` in pixels), each (H, W) float64."""
        w, h = self.resolution
        j = np.arange(w, dtype=np.float64) + 0.5 + offset[0]
        i = np.arange(h, dtype=np.float64) + 0.5 + offset[1]
        x = 2.0 * j / w - 1.0
        y = 1.0 - 2.0 * i / h
        return np.meshgrid(x, y)

    def view_rays(self, offset=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """Primary rays in view space: origins and unit directions, (H, W, 3) float64."""
        x, y = self.pixel_ndc(offset)
        hx, hy = self.half_extent
        if self.orthographic:
            origins = np.stack([x * hx, y * hy, np.zeros_like(x)], axis=-1)
            dirs = np.broadcast_to(np.array([0.0, 0.0, -1.0]), origins.shape).copy()
        else:
            dirs = np.stack([x * hx, y * hy, -np.ones_like(x)], axis=-1)
            dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
            origins = np.zeros_like(dirs)
        return origins, dirs

    def world_rays(self, offset=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """Primary rays in world space, float64 (H, W, 3) each.

        ``t`` along these rays is distance in world units; the view depth of
        ``origin + t dir`` is ``t * dot(dir, forward)`` plus the origin's (0).
        """
        o, d = self.view_rays(offset)
        world_from_view = self.world_from_view()
        r = world_from_view[:3, :3]
        return o @ r.T + self.eye, d @ r.T

    @property
    def forward(self) -> np.ndarray:
        f = self.target - self.eye
        return f / np.linalg.norm(f)
