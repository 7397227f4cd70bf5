"""A stage's ``UsdLux`` lights as the scene's lights and environment (docs/usd.md, "Lights"),
for the reader of :mod:`gpuobjects.usd.read`, and the dome's image turned into the
environment's orientation (:func:`dome_pixels`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..environment import Environment, direction_to_uv, sample_bilinear, texel_directions
from ..errors import InputError
from ..lighting import Light

# -- lights ------------------------------------------------------------------------------


def radiance(reader, prim):
    """(colour (3,), intensity) of a light: ``color``, ``intensity x 2^exposure`` and the
    blackbody colour where ``enableColorTemperature`` is on."""
    color = np.asarray(reader.value(prim, "inputs:color", (1.0, 1.0, 1.0)), dtype=np.float64).reshape(3)
    if not np.all(np.isfinite(color)) or np.any(color < 0.0):
        raise reader.error(prim, "inputs:color", "components must be finite and >= 0")
    intensity = reader.number(prim, "inputs:intensity", 1.0)
    attr = prim.GetAttribute("inputs:intensity")
    if not (attr and attr.HasAuthoredValue()) and intensity != 1.0:
        reader.report.add(f"fallback intensity {prim.GetTypeName()}", prim.GetPath(),
                        f"{prim.GetTypeName()} inputs:intensity is not authored: USD's fallback {intensity:g} is "
                        "used as the light's intensity")
    if intensity < 0.0:
        raise reader.error(prim, "inputs:intensity", f"must be >= 0, got {intensity:g}")
    intensity *= 2.0 ** reader.number(prim, "inputs:exposure", 0.0)
    if bool(reader.value(prim, "inputs:enableColorTemperature", False)):
        from pxr import UsdLux

        kelvin = reader.number(prim, "inputs:colorTemperature", 6500.0)
        color = color * np.asarray(UsdLux.BlackbodyTemperatureAsRgb(kelvin), dtype=np.float64)
    return color, intensity


def distant(reader, prim):
    """A ``DistantLight``: a directional light along the prim's world -z."""
    color, intensity = radiance(reader, prim)
    w = reader.world(prim)
    direction = -w[:3, 2]
    reader.lights.append(Light("directional", tuple(map(float, color)), float(intensity),
                             tuple(map(float, direction / np.linalg.norm(direction)))))


def sphere(reader, prim):
    """A ``SphereLight``: a point light at the prim's world position (its radius not modelled)."""
    color, intensity = radiance(reader, prim)
    reader.lights.append(Light("point", tuple(map(float, color)), float(intensity),
                             tuple(map(float, reader.world(prim)[:3, 3]))))


def dome(reader, prim):
    """A ``DomeLight``: an ambient light without a texture, the environment with one."""
    color, intensity = radiance(reader, prim)
    attr = prim.GetAttribute("inputs:texture:file")
    asset = attr.Get(reader.time) if attr and attr.HasAuthoredValue() else None
    if asset is None or not asset.path:
        reader.lights.append(Light("ambient", tuple(map(float, color)), float(intensity)))
        return
    fmt = reader.token(prim, "inputs:texture:format", "automatic",
                     ("automatic", "latlong", "mirroredBall", "angular", "cubeMapVerticalCross"))
    if fmt not in ("automatic", "latlong"):
        reader.report.add("dome format", prim.GetPath(), f"dome light textures other than latlong ({fmt}) are not "
                        "drawn")
        return
    if reader.environment is not None:
        reader.report.add("domes", prim.GetPath(), "a second textured dome light is not drawn (the first is the "
                        "environment)")
        return
    file = asset.resolvedPath or ""
    if not file:
        raise reader.error(prim, "inputs:texture:file", f"file not found: {asset.path}")
    try:
        pixels = texture(file)
    except InputError as exc:
        raise reader.error(prim, "inputs:texture:file", f"{Path(asset.path).name}: {exc.message}") from None
    w = reader.world(prim)[:3, :3]
    dome = w / np.linalg.norm(w, axis=0)
    if prim.GetTypeName() == "DomeLight_1":
        pole = reader.token(prim, "poleAxis", "scene", ("scene", "Y", "Z"))
        if pole == "Z" or (pole == "scene" and reader.UsdGeom.GetStageUpAxis(reader.stage) == "Z"):
            dome = dome @ np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])   # its pole turned from +Y to +Z
    pixels = dome_pixels(pixels * color.astype(np.float32), dome)
    try:
        reader.environment = Environment(pixels, float(intensity), True, Path(file))
    except InputError as exc:
        raise reader.error(prim, "inputs:texture:file", exc.message) from None


def texture(resolved: str) -> np.ndarray:
    """The image at a resolved asset path: a file, or a file inside a package (``.usdz``),
    read through USD's resolver into a temporary file for OpenImageIO."""
    import tempfile

    from ..images import read_environment

    if Path(resolved).is_file():
        return read_environment(Path(resolved))
    from pxr import Ar

    asset = Ar.GetResolver().OpenAsset(Ar.ResolvedPath(resolved))
    if not asset:
        raise InputError(f"file not found: {resolved}")
    suffix = Path(resolved.rstrip("]").split("[")[-1]).suffix
    with tempfile.TemporaryDirectory() as folder:
        copy = Path(folder) / f"texture{suffix}"
        copy.write_bytes(bytes(asset.GetBuffer()))
        return read_environment(copy)


def dome_pixels(pixels, dome_rotation) -> np.ndarray:
    """An equirectangular image in USD's orientation (OpenEXR's latitude-longitude map: +Y at
    the top, +Z at the centre) seen through a dome of world rotation ``dome_rotation``, as the
    environment's own (-Z at the centre, docs/architecture.md). A turn about +Y by whole texels
    (the identity dome is a half turn) moves columns, exactly; any other rotation resamples
    the image bilinearly at its texel centres."""
    h, w = pixels.shape[:2]
    # environment direction d -> USD dome direction: the dome's inverse, then a half turn about y
    g = np.diag([-1.0, 1.0, -1.0]) @ np.asarray(dome_rotation, dtype=np.float64).T
    if abs(g[1, 1] - 1.0) < 1e-12 and np.abs(g[1, [0, 2]]).max() < 1e-12:
        theta = np.arctan2(g[0, 2], g[0, 0])
        shift = theta / (2.0 * np.pi) * w
        if abs(shift - round(shift)) < 1e-6:
            return np.roll(pixels, int(round(shift)) % w, axis=1)
    dirs = texel_directions(w, h).reshape(-1, 3) @ g.T
    u, v = direction_to_uv(dirs)
    return sample_bilinear(pixels, u, v).reshape(h, w, 3).astype(np.float32)


__all__ = ["distant", "dome", "dome_pixels", "radiance", "sphere", "texture"]
