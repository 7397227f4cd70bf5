"""Per-instance colours of sets (spheres, cylinders, molecules): read, packed, decoded.

A set that asks for colour carries four bytes per instance: its albedo as
sRGB-encoded 8-bit RGB and a spare byte (RGBA8, A = 255), decoded to linear
RGB where it is shaded (``shaders/common/set_color.glsl``). sRGB rather than
linear 8-bit: a `.ply` file's vertex colours round-trip exactly, and dark
colours keep their steps. The twin shades with :func:`decode` of the very
words the GPU receives, so both use the same albedo. A set without colour has
no colour buffer and no ``SET_COLORS`` define: the code it ran before.

Scene keys (``docs/scene-format.md``): ``colors`` (a list of N linear RGB
triples, or a file: ``.npy`` (N, 3) linear RGB, ``.ply`` vertex colours,
sRGB-decoded), or ``values`` (a list or ``.npy`` of N numbers) with
``colormap`` (a matplotlib colormap name, default ``viridis``) and
``value_range = [lo, hi]`` (default the data's). matplotlib is imported only
where ``values`` are given.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import InputError

COLOR_KEYS = ("colors", "values", "colormap", "value_range")


def srgb_encode(linear) -> np.ndarray:
    c = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def srgb_decode(encoded) -> np.ndarray:
    c = np.asarray(encoded, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, np.power((c + 0.055) / 1.055, 2.4))


def pack(colors) -> np.ndarray:
    """(..., 3) linear RGB in [0, 1] -> (...,) uint32 words: sRGB8 R, G, B in bytes 0-2, 255 in byte 3."""
    q = np.rint(srgb_encode(colors) * 255.0).astype(np.uint32)
    return q[..., 0] | (q[..., 1] << 8) | (q[..., 2] << 16) | np.uint32(255 << 24)


def decode(words) -> np.ndarray:
    """(...,) uint32 words of :func:`pack` -> (..., 3) linear RGB float64 (the shader's decode)."""
    w = np.asarray(words, dtype=np.uint32)
    q = np.stack([w & 0xFF, (w >> 8) & 0xFF, (w >> 16) & 0xFF], axis=-1).astype(np.float64)
    return srgb_decode(q / 255.0)


def check_colors(colors, count: int, key: str = "colors", per_half: bool = False) -> np.ndarray:
    """``colors`` as float64 (count, 3) (or, ``per_half``, (count, 3) or (count, 2, 3)), every
    component finite and in [0, 1]; an :class:`InputError` naming ``key`` otherwise."""
    c = np.asarray(colors, dtype=np.float64)
    shapes = "(N, 3) or (N, 2, 3)" if per_half else "(N, 3)"
    if c.ndim == 2 and per_half and c.shape == (count, 6):
        c = c.reshape(count, 2, 3)
    good = (c.ndim == 2 and c.shape == (count, 3)) or (per_half and c.ndim == 3 and c.shape == (count, 2, 3))
    if not good:
        raise InputError(f"must hold {count} colours (one per instance{', or two: one per half' if per_half else ''}), "
                         f"shape {shapes} with N = {count}, got shape {tuple(c.shape)}", key=key)
    if not np.all(np.isfinite(c)) or c.min() < 0.0 or c.max() > 1.0:
        raise InputError("colour components must be finite linear values in [0, 1]", key=key)
    return np.ascontiguousarray(c)


def colormap(values, name: str = "viridis", value_range=None) -> np.ndarray:
    """(N,) numbers -> (N, 3) linear RGB: ``values`` scaled from ``value_range`` (default
    the data's) onto matplotlib's ``name`` colormap, whose sRGB colours are decoded."""
    import matplotlib

    v = np.asarray(values, dtype=np.float64)
    try:
        cmap = matplotlib.colormaps[name]
    except KeyError:
        raise InputError(f"unknown colormap {name!r} (any matplotlib colormap name, e.g. 'viridis', "
                         f"'plasma', 'coolwarm')", key="colormap") from None
    lo, hi = (float(v.min()), float(v.max())) if value_range is None else map(float, value_range)
    if value_range is None and hi <= lo:
        hi = lo + 1.0                       # constant data: the colormap's low end
    if not hi > lo:
        raise InputError(f"must be [lo, hi] with lo < hi, got [{lo:g}, {hi:g}]", key="value_range")
    return srgb_decode(cmap(np.clip((v - lo) / (hi - lo), 0.0, 1.0))[:, :3])


def _read_color_file(path: Path, count: int, per_half: bool):
    suffix = path.suffix.lower()
    try:
        if suffix == ".npy":
            data = np.load(path, allow_pickle=False)
            if not np.issubdtype(data.dtype, np.number):
                raise InputError(f"colours must be numeric, got dtype {data.dtype}", file=path)
            return data.astype(np.float64)
        if suffix == ".ply":
            import trimesh

            geometry = trimesh.load(path, process=False)
            visual = getattr(geometry, "visual", None)
            rgba = getattr(visual, "vertex_colors", None) if visual is not None and \
                getattr(visual, "kind", None) == "vertex" else None
            if rgba is None:
                raise InputError("PLY file holds no vertex colours", file=path)
            return srgb_decode(np.asarray(rgba, dtype=np.float64)[:, :3] / 255.0)
    except InputError:
        raise
    except Exception as exc:            # a damaged file
        raise InputError(f"cannot read colours ({type(exc).__name__}): {exc}", file=path) from None
    raise InputError(f"unsupported colour file type '{suffix}' (supported: .npy, .ply)", file=path)


def _read_values(f, count: int) -> np.ndarray:
    value = f.table["values"]
    if isinstance(value, str):
        path, data = f.npy("values", "a values file must be .npy")
        if not np.issubdtype(data.dtype, np.number):
            raise f.error("values", f"{path}: must be numeric, got dtype {data.dtype}")
        data = np.asarray(data, dtype=np.float64).reshape(-1) if data.ndim <= 1 or data.shape[1:] == (1,) else data
        if data.ndim != 1 or len(data) != count:
            raise f.error("values", f"{path}: must hold {count} numbers (one per instance), got shape {data.shape}")
        if not np.all(np.isfinite(data)):
            raise f.error("values", f"{path}: value {int(np.argmax(~np.isfinite(data)))} is not finite")
        return data
    if not isinstance(value, list):
        raise f.error("values", f"must be a list of {count} numbers or a .npy file")
    if len(value) != count:
        raise f.error("values", f"must hold {count} numbers (one per instance), got {len(value)}")
    return f.vector("values", count)


def read_colors(f, count: int, per_half: bool = False) -> np.ndarray | None:
    """The colour keys of the object table ``f`` (:class:`~gpuobjects.fields.Fields`) for
    ``count`` instances: (count, 3) linear RGB (``per_half``: or (count, 2, 3)), or None
    where the object names no colour. Errors name the file, the object and the key."""
    has_colors, has_values = f.has("colors"), f.has("values")
    if has_colors and has_values:
        raise f.error("values", "give one of 'colors' or 'values', not both")
    for key in ("colormap", "value_range"):
        if f.has(key) and not has_values:
            raise f.error(key, "applies to 'values': give 'values' too")
    try:
        if has_colors:
            value = f.table["colors"]
            if isinstance(value, str):
                path = f.path("colors")
                try:
                    data = _read_color_file(path, count, per_half)
                    return check_colors(data, count, "colors", per_half)
                except InputError as exc:
                    raise InputError(f"{path}: {exc.message}", key="colors") from None
            if not isinstance(value, list):
                raise f.error("colors", f"must be a list of {count} [r, g, b] or a file (.npy, .ply)")
            if len(value) != count:
                raise f.error("colors", f"must hold {count} colours (one per instance), got {len(value)}")
            shape = (count, 2, 3) if per_half and value and isinstance(value[0], list) and value[0] \
                and isinstance(value[0][0], list) else (count, 3)
            return check_colors(f.matrix("colors", shape), count, "colors", per_half)
        if has_values:
            values = _read_values(f, count)
            name = f.string("colormap", "viridis")
            value_range = f.vector("value_range", 2, default=None)
            return colormap(values, name, value_range)
    except InputError as exc:
        raise exc.located(file=f.file, where=f.where) from None
    return None


# Jmol's CPK colours (sRGB, https://jmol.sourceforge.net/jscolors/), the elements a structure
# file usually holds; others take DEFAULT_ELEMENT_COLOR (Jmol's for an unknown element).
JMOL_COLORS = {
    "H": (255, 255, 255), "C": (144, 144, 144), "N": (48, 80, 248), "O": (255, 13, 13), "F": (144, 224, 80),
    "NA": (171, 92, 242), "MG": (138, 255, 0), "P": (255, 128, 0), "S": (255, 255, 48), "CL": (31, 240, 31),
    "K": (143, 64, 212), "CA": (61, 255, 0), "FE": (224, 102, 51), "ZN": (125, 128, 176), "CU": (200, 128, 51),
    "SE": (255, 161, 0), "BR": (166, 41, 41), "I": (148, 0, 148), "LI": (204, 128, 255), "MN": (156, 122, 199),
    "CO": (240, 144, 160), "NI": (80, 208, 80), "B": (255, 181, 181), "SI": (240, 200, 160),
}
DEFAULT_ELEMENT_COLOR = (255, 20, 147)


def element_colors(elements) -> np.ndarray:
    """(N,) element symbols -> (N, 3) linear RGB, Jmol's CPK colours decoded."""
    table = np.array([JMOL_COLORS.get(e.upper(), DEFAULT_ELEMENT_COLOR) for e in elements], dtype=np.float64)
    return srgb_decode(table.reshape(-1, 3) / 255.0)


def category_colors(labels) -> np.ndarray:
    """(N,) labels (chains, residue names) -> (N, 3) linear RGB: each distinct label, in
    order of first appearance, one colour of matplotlib's qualitative 'tab20' cycle
    (written out here, so that colouring by chain loads no matplotlib)."""
    tab20 = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
             (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207), (174, 199, 232), (255, 187, 120),
             (152, 223, 138), (255, 152, 150), (197, 176, 213), (196, 156, 148), (247, 182, 210), (199, 199, 199),
             (219, 219, 141), (158, 218, 229))
    _, first, inverse = np.unique(np.asarray(labels), return_index=True, return_inverse=True)
    rank = np.argsort(np.argsort(first))            # a label's place by first appearance
    table = np.array(tab20, dtype=np.float64)[rank[inverse] % len(tab20)]
    return srgb_decode(table / 255.0)


__all__ = ["COLOR_KEYS", "JMOL_COLORS", "category_colors", "check_colors", "colormap", "decode",
           "element_colors", "pack", "read_colors", "srgb_decode", "srgb_encode"]
