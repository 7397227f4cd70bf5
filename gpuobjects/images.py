"""Image files through OpenImageIO, written atomically.

``.exr``: channels R, G, B, A (float32, linear) and Z (float32 camera-space
depth, +inf where nothing was drawn). ``.png``/``.jpg``: sRGB-encoded 8-bit
RGB. Every write goes to a temporary file beside the target and is renamed
over it only once complete, so a failed run never leaves a partial file
nor clobbers an existing one.
"""

from __future__ import annotations

import functools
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


def srgb8_reference(color: np.ndarray) -> np.ndarray:
    """8-bit sRGB codes of linear values, evaluated in float64: the definition
    :func:`to_srgb8` reproduces bit for bit."""
    with np.errstate(invalid="ignore"):
        return np.round(linear_to_srgb(np.nan_to_num(np.asarray(color, dtype=np.float64), nan=0.0))
                        * 255.0).astype(np.uint8)


_ONE_BITS = 0x3F800000          # float32 1.0; every clamped value's bits lie in [0, _ONE_BITS]
_BUCKET_SHIFT = 13              # 2^13 consecutive float32 per bucket: 1e-3 relative at most


@functools.cache
def _srgb8_tables() -> tuple[np.ndarray, np.ndarray]:
    """Per bucket of float32 bit patterns, the code at its first value and the
    bits from which the next code begins (0xFFFFFFFF where none does). The
    255 code edges are found by bisection on :func:`srgb8_reference`; codes
    lie at least 0.9 % apart (at 1.0, the steepest), a bucket spans at most
    0.1 %, so no bucket holds two edges."""
    target = np.arange(1, 256, dtype=np.int64)
    lo = np.zeros(255, dtype=np.int64)              # reference(lo) < target <= reference(hi)
    hi = np.full(255, _ONE_BITS, dtype=np.int64)
    while np.any(hi - lo > 1):
        mid = (lo + hi) // 2
        up = srgb8_reference(mid.astype(np.uint32).view(np.float32)) >= target
        hi = np.where(up, mid, hi)
        lo = np.where(up, lo, mid)
    starts = np.arange((_ONE_BITS >> _BUCKET_SHIFT) + 1, dtype=np.uint32) << _BUCKET_SHIFT
    base = srgb8_reference(starts.view(np.float32))
    edge = np.full(len(starts), 0xFFFFFFFF, dtype=np.uint32)
    buckets = hi >> _BUCKET_SHIFT
    inner = (hi & ((1 << _BUCKET_SHIFT) - 1)) != 0     # an edge at a bucket's start is its base
    if len(np.unique(buckets[inner])) != int(inner.sum()):
        raise AssertionError("two sRGB code edges in one bucket")
    edge[buckets[inner]] = hi[inner]
    return base, edge


SRGB8_CHUNK = 1 << 20
"""Pixels :func:`to_srgb8` converts at a time: its temporaries (about 60 bytes a pixel) stay
that size whatever the frame's (a 16384 x 16384 frame had needed 16 GB for them)."""


def to_srgb8(color: np.ndarray) -> np.ndarray:
    """(..., 3) uint8 sRGB of linear RGB(A) (..., 3 or 4), as PNG and JPEG files are written:
    :func:`srgb8_reference` exactly (NaN as 0), from two table lookups per
    value on its float32 bits instead of a power (1.7x faster at 512 x 512),
    :data:`SRGB8_CHUNK` pixels at a time."""
    color = np.asarray(color)
    flat = color.reshape(-1, color.shape[-1])
    out = np.empty((len(flat), 3), dtype=np.uint8)
    for start in range(0, len(flat), SRGB8_CHUNK):
        out[start:start + SRGB8_CHUNK] = _srgb8_rows(flat[start:start + SRGB8_CHUNK, :3])
    return out.reshape(*color.shape[:-1], 3)


def _srgb8_rows(rgb: np.ndarray) -> np.ndarray:
    base, edge = _srgb8_tables()
    c = np.clip(rgb, 0.0, 1.0, dtype=np.float32)
    bits = c.view(np.uint32)
    bits &= 0x7FFFFFFF                                  # -0.0 is 0
    bits[bits > _ONE_BITS] = 0                          # NaN is 0
    bucket = bits >> _BUCKET_SHIFT
    code = np.take(base, bucket)                        # np.take: twice as fast as base[bucket]
    code += bits >= np.take(edge, bucket)
    return code


def write_srgb8(path, pixels: np.ndarray) -> Path:
    """Write (H, W, 3) uint8 sRGB pixels (top row first) to a PNG/JPEG, atomically."""
    path = check_output_path(path)
    h, w = pixels.shape[:2]
    with atomic_path(path) as tmp:
        _write(tmp, np.ascontiguousarray(pixels, dtype=np.uint8), _srgb8_spec(w, h, path))
    return path


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


# PNG: zlib level 4 with the Up filter on every row. OpenImageIO's default
# (level 6, libpng's adaptive choice of filter per row) took 3x as long on
# the example scenes (512 x 512 on this machine: 17 -> 5 ms for the classic
# CSG, 44 -> 11 ms for the four quadrics) for files 10-20 % smaller.
PNG_COMPRESSION = 4
PNG_FILTER_UP = 0x20


def _srgb8_spec(w: int, h: int, path: Path) -> oiio.ImageSpec:
    spec = oiio.ImageSpec(w, h, 3, oiio.UINT8)
    if path.suffix.lower() == ".png":
        spec.attribute("png:compressionLevel", PNG_COMPRESSION)
        spec.attribute("png:filter", PNG_FILTER_UP)
    return spec


def _write(path: Path, pixels: np.ndarray, spec: oiio.ImageSpec) -> None:
    out = oiio.ImageOutput.create(str(path))
    if out is None:
        raise OSError(f"OpenImageIO cannot write {path.suffix}: {oiio.geterror()}")
    try:
        if not out.open(str(path), spec) or not out.write_image(pixels):
            raise OSError(f"OpenImageIO failed writing {path}: {out.geterror()}")
    finally:
        out.close()


def _write_exr_frame(path: Path, color: np.ndarray, depth: np.ndarray) -> None:
    """RGBA + Z as float32 EXR, written in strips of about :data:`SRGB8_CHUNK` pixels, so that the
    file's interleaved pixels never exist whole (they had added 20 bytes a pixel to the peak:
    2 GB at 10000 x 10000). The strips are whole multiples of zip's 16-scanline blocks: the file
    is byte for byte the one a single ``write_image`` writes, but for its ``DateTime``."""
    h, w = depth.shape
    spec = oiio.ImageSpec(w, h, 5, oiio.FLOAT)
    spec.channelnames = ("R", "G", "B", "A", "Z")
    spec.alpha_channel = 3
    spec.z_channel = 4
    spec.attribute("compression", "zip")
    out = oiio.ImageOutput.create(str(path))
    if out is None:
        raise OSError(f"OpenImageIO cannot write {path.suffix}: {oiio.geterror()}")
    rows = max(16, SRGB8_CHUNK // max(w, 1) // 16 * 16)
    try:
        if not out.open(str(path), spec):
            raise OSError(f"OpenImageIO failed writing {path}: {out.geterror()}")
        strip = np.empty((min(rows, h), w, 5), dtype=np.float32)
        for y0 in range(0, h, rows):
            y1 = min(y0 + rows, h)
            part = strip[:y1 - y0]
            part[..., :4] = color[y0:y1]
            part[..., 4] = depth[y0:y1]
            if not out.write_scanlines(y0, y1, 0, part):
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
            _write_exr_frame(tmp, color, depth)
        else:
            _write(tmp, to_srgb8(color), _srgb8_spec(w, h, path))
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
