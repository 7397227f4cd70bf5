"""Image files through OpenImageIO, written atomically.

``.exr``: channels R, G, B, A (float32, linear) and Z (float32 camera-space
depth, +inf where nothing was drawn). ``.png``/``.jpg``: sRGB-encoded 8-bit
RGB. Every write goes to a temporary file beside the target and is renamed
over it only once complete, so a failed run never leaves a partial file
nor clobbers an existing one.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from .errors import InputError
from .outputs import atomic_path

COLOR_FORMATS = (".png", ".jpg", ".jpeg")
FORMATS = (".exr",) + COLOR_FORMATS


def check_output_path(path) -> Path:
    """Validate an output path before any work is done (format, folder)."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise InputError(f"unsupported output format '{path.suffix}' (use one of {', '.join(FORMATS)})",
                         file=path)
    if not path.parent.resolve().is_dir():
        raise InputError(f"output folder does not exist: {path.parent.resolve()}", file=path)
    return path


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1 transfer function on linear values clamped to [0, 1]."""
    c = np.clip(c, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def to_srgb8(color: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 sRGB of linear RGB(A), as PNG and JPEG files are written."""
    return np.round(linear_to_srgb(color[..., :3]) * 255.0).astype(np.uint8)


def write_srgb8(path, pixels: np.ndarray) -> Path:
    """Write (H, W, 3) uint8 sRGB pixels (top row first) to a PNG/JPEG, atomically."""
    path = check_output_path(path)
    h, w = pixels.shape[:2]
    with atomic_path(path) as tmp:
        _write(tmp, np.ascontiguousarray(pixels, dtype=np.uint8), oiio.ImageSpec(w, h, 3, oiio.UINT8))
    return path


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _write(path: Path, pixels: np.ndarray, spec: oiio.ImageSpec) -> None:
    out = oiio.ImageOutput.create(str(path))
    if out is None:
        raise OSError(f"OpenImageIO cannot write {path.suffix}: {oiio.geterror()}")
    try:
        if not out.open(str(path), spec) or not out.write_image(pixels):
            raise OSError(f"OpenImageIO failed writing {path}: {out.geterror()}")
    finally:
        out.close()


def write_frame(path, color: np.ndarray, depth: np.ndarray) -> Path:
    """Write a frame: EXR with RGBA + Z, or sRGB 8-bit PNG/JPEG.

    Parameters
    ----------
    color : (H, W, 4) float, linear RGBA
    depth : (H, W) float, camera-space depth (+inf = nothing)
    """
    path = check_output_path(path)
    h, w = depth.shape
    with atomic_path(path) as tmp:
        if path.suffix.lower() == ".exr":
            pixels = np.empty((h, w, 5), dtype=np.float32)
            pixels[..., :4] = color
            pixels[..., 4] = depth
            spec = oiio.ImageSpec(w, h, 5, oiio.FLOAT)
            spec.channelnames = ("R", "G", "B", "A", "Z")
            spec.alpha_channel = 3
            spec.z_channel = 4
            spec.attribute("compression", "zip")
        else:
            pixels = to_srgb8(color)
            spec = oiio.ImageSpec(w, h, 3, oiio.UINT8)
        _write(tmp, pixels, spec)
    return path


def _oiio_error() -> str:
    """OpenImageIO's pending error on one line ('; ' between the problems it lists);
    a damaged header can put bytes in it that are not text."""
    try:
        message = oiio.geterror()
    except UnicodeDecodeError:
        return "a damaged header (OpenImageIO's message about it is not text)"
    return "; ".join(line.strip() for line in message.splitlines() if line.strip())


def load_image(path, what: str = "image") -> tuple[np.ndarray, oiio.ImageSpec]:
    """Any image OpenImageIO reads, as float32 (H, W, C) and its spec; every
    failure an :class:`InputError` naming the file (``what`` it was meant to be)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{what} not found", file=path)
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise InputError(f"cannot read {what}: {_oiio_error() or 'unknown format'}", file=path)
    try:
        spec = inp.spec()
        tuple(spec.channelnames)        # decode the names now: a damaged header raises here
        pixels = inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)
    except (UnicodeDecodeError, ValueError, RuntimeError) as exc:
        raise InputError(f"cannot read {what}: a damaged header ({type(exc).__name__})", file=path) from None
    finally:
        inp.close()
    if pixels is None:
        raise InputError(f"cannot read the pixels of {what} (truncated or damaged file?)", file=path)
    return np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels), spec


def read_image(path) -> tuple[np.ndarray, tuple[str, ...]]:
    """Read any image OpenImageIO reads: float32 (H, W, C) and the channel names."""
    pixels, spec = load_image(path)
    return pixels, tuple(spec.channelnames)


def read_environment(path) -> np.ndarray:
    """An equirectangular environment image as (H, W, 3) float32 linear RGB.

    EXR and HDR hold linear values; 8- and 16-bit integer files (PNG, JPEG,
    TIFF) are taken as sRGB-encoded and decoded. A grey image is repeated to
    RGB; channels past the third (alpha) are dropped.
    """
    pixels, spec = load_image(path, "the environment image")
    integer = spec.format.basetype in (oiio.UINT8, oiio.UINT16, oiio.INT8, oiio.INT16)
    if spec.nchannels == 1 or spec.nchannels == 2:
        pixels = np.repeat(pixels[..., :1], 3, axis=2)
    pixels = pixels[..., :3]
    if integer:
        pixels = srgb_to_linear(pixels).astype(np.float32)
    if not np.all(np.isfinite(pixels)):
        raise InputError("environment image holds NaN or infinite pixels", file=path)
    return np.maximum(pixels, 0.0)


def write_environment(path, pixels: np.ndarray) -> Path:
    """Write a linear (H, W, 3) environment as half-float EXR, atomically."""
    path = Path(path)
    h, w = pixels.shape[:2]
    with atomic_path(path) as tmp:
        spec = oiio.ImageSpec(w, h, 3, oiio.HALF)
        spec.attribute("compression", "zip")
        _write(tmp, np.ascontiguousarray(pixels, dtype=np.float32), spec)
    return path
