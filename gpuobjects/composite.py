"""Depth plates: GPU Objects composited over any renderer's RGBA + Z frame.

A plate is an image OpenImageIO reads (OpenEXR from Blender, pyrender,
Arnold, ...) with colour channels R, G, B, optionally A, and a depth channel
Z (or one whose name ends in ``.Z``, as multi-layer EXRs name it). The
scene's objects are rendered with the scene's camera and, per pixel,
whichever of plate and GPU Object is nearer is kept. The plate's Z
convention (``--plate-depth``):

``camera``
    Depth along the viewing axis, world units (gpuobjects' own frames, pyrender).
``distance``
    Distance from the eye along the pixel's ray (Blender's Z pass, most path
    tracers); for an orthographic camera, from the image plane, so the same
    as ``camera``.
``ndc``
    Window depth in [0, 1] of OpenGL's standard projection with the scene's
    ``near`` and ``far`` (what ``glReadPixels`` of a depth buffer returns).

Empty plate pixels are those with Z NaN, +inf or <= 0 (``camera``,
``distance``), or Z = 1, NaN or +inf (``ndc``; other values outside [0, 1]
are refused as the wrong convention). Colour is linear. The output is an EXR
with R, G, B, A and Z (float32, :func:`gpuobjects.images.write_frame`), Z in
the plate's own convention (so it can be the
plate of the next step): plate pixels keep their Z bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .camera import Camera
from .errors import InputError
from .images import load_image

PLATE_DEPTHS = ("camera", "distance", "ndc")


def _ray_cosines(camera: Camera) -> np.ndarray:
    """(H, W) cosine between each pixel's ray and the viewing axis."""
    if camera.orthographic:
        return np.ones((camera.height, camera.width))
    _, dirs = camera.view_rays()
    return -dirs[..., 2]


def plate_to_camera_depth(z, camera: Camera, convention: str) -> np.ndarray:
    """Camera-space depth (float64, +inf where the plate is empty) of plate Z values."""
    z = np.asarray(z, dtype=np.float64)
    empty = plate_empty(z, convention)
    if convention == "ndc":
        opengl = replace(camera, depth_mapping="opengl")
        return np.where(empty, np.inf, opengl.view_depth(np.where(empty, 0.5, z)))
    depth = np.where(empty, np.inf, z)
    if convention == "distance":
        depth = depth * _ray_cosines(camera)
    elif convention != "camera":
        raise ValueError(f"plate depth convention must be one of {PLATE_DEPTHS}, got {convention!r}")
    return depth


def camera_to_plate_depth(depth, camera: Camera, convention: str) -> np.ndarray:
    """Plate Z (float64) of camera-space depths: the inverse of :func:`plate_to_camera_depth`
    (+inf, nothing, becomes +inf, or 1 for ``ndc``)."""
    depth = np.asarray(depth, dtype=np.float64)
    if convention == "camera":
        return depth.copy()
    if convention == "distance":
        return depth / _ray_cosines(camera)
    if convention == "ndc":
        z = replace(camera, depth_mapping="opengl").window_depth(depth)
        return np.where(np.isinf(depth), 1.0, z)
    raise ValueError(f"plate depth convention must be one of {PLATE_DEPTHS}, got {convention!r}")


@dataclass
class Plate:
    """A plate as read: linear RGBA (H, W, 4) float32 and the raw Z (H, W) float32."""

    color: np.ndarray
    z: np.ndarray
    path: Path
    z_channel: str


def read_plate(path, camera: Camera, convention: str) -> Plate:
    """Read and check a plate for ``camera``: its size, its channels, its Z range."""
    path = Path(path)
    pixels, spec = load_image(path, "the plate")
    names = list(spec.channelnames)
    if (spec.width, spec.height) != camera.resolution:
        raise InputError(f"the plate is {spec.width} x {spec.height} pixels but the scene's camera renders "
                         f"{camera.width} x {camera.height}; set the scene's [camera] resolution to the plate's",
                         file=path)

    def find(*candidates):
        for c in candidates:
            if c in names:
                return names.index(c)
        return None

    rgb = [find(c) for c in "RGB"]
    z_name = "Z" if "Z" in names else next((n for n in names if n.endswith(".Z")), None)
    missing = [c for c, i in zip("RGB", rgb) if i is None] + ([] if z_name else ["Z"])
    if missing:
        raise InputError(f"the plate lacks channel(s) {', '.join(missing)}; it has {', '.join(names) or 'none'} "
                         "(a plate needs R, G, B, optionally A, and a depth channel Z or '*.Z')", file=path)
    color = np.empty((spec.height, spec.width, 4), dtype=np.float32)
    color[..., :3] = pixels[..., rgb]
    a = find("A")
    color[..., 3] = pixels[..., a] if a is not None else 1.0
    z = pixels[..., names.index(z_name)].copy()
    if convention == "ndc":
        outside = (z < 0.0) | (np.isfinite(z) & (z > 1.0))
        bad = int(np.count_nonzero(outside))
        if bad:
            raise InputError(f"--plate-depth ndc: {bad} pixel(s) of channel {z_name} lie outside [0, 1] (window "
                             f"depth does; e.g. {float(z[outside][0]):g}); is the plate's depth another "
                             "convention?", file=path)
    return Plate(color, z, path, z_name)


def plate_empty(z, convention: str) -> np.ndarray:
    """Plate pixels that hold nothing (module docstring)."""
    z = np.asarray(z)
    with np.errstate(invalid="ignore"):
        if convention == "ndc":
            return ~(z < 1.0)
        return ~(z > 0.0) | np.isinf(z)


def composite(plate: Plate, frame, camera: Camera, convention: str):
    """Per pixel, the nearer of plate and ``frame`` (a :class:`~gpuobjects.gl.frame.Frame`):
    (colour (H, W, 4) float32, Z in the plate's convention (H, W) float32, mask of the frame's pixels).

    Compared in the plate's own float32 Z (every convention grows with depth),
    so a tie, such as the plate's own surface rendered again, keeps the plate.
    """
    z_frame = camera_to_plate_depth(frame.depth, camera, convention).astype(np.float32)
    ours = frame.coverage & (plate_empty(plate.z, convention) | (z_frame < plate.z))
    color = np.where(ours[..., None], frame.color, plate.color).astype(np.float32)
    z = np.where(ours, z_frame, plate.z)
    return color, z, ours


def composite_samples(renderer, scene, plate: Plate, camera: Camera, convention: str):
    """:func:`composite` at ``camera.samples`` N > 1: per sample, the nearer of plate and GPU
    Object (each sample its own ray and depth, against the plate's one depth per pixel), then
    the box filter, on the GPU (``passes/samples_composite.frag``); Z and the mask are the pixel
    centre's, as :func:`composite` gives them. A pixel no sample of ours wins keeps the plate's
    colour bit for bit."""
    from .gl.samples import Plate as GpuPlate

    depth = plate_to_camera_depth(plate.z, camera, convention)
    window = np.where(np.isinf(depth), camera.depth_clear, camera.window_depth(np.where(np.isinf(depth), 1.0, depth)))
    gpu_plate = GpuPlate(renderer.ctx, plate.color, window.astype(np.float32))
    try:
        frame = renderer.render(scene, camera, plate=gpu_plate)
    finally:
        gpu_plate.release()
    _, z, ours = composite(plate, frame, camera, convention)
    return frame.color.copy(), z, ours


def check_output(path) -> Path:
    path = Path(path)
    if path.suffix.lower() != ".exr":
        raise InputError(f"the composite is written as OpenEXR (RGBA + Z): use a .exr name, not "
                         f"'{path.suffix or path.name}'", file=path)
    if not path.parent.resolve().is_dir():
        raise InputError(f"output folder does not exist: {path.parent.resolve()}", file=path)
    return path
