"""A stage's materials: ``UsdPreviewSurface`` and ``primvars:displayColor`` as the scene's
:class:`~gpuobjects.lighting.Material` (docs/usd.md, "Materials"), for the reader of
:mod:`gpuobjects.usd.read`; the roughness rule both ways (the export inverts it)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..lighting import DEFAULT_MATERIAL, Material


PREVIEW_DEFAULTS = {"diffuseColor": (0.18, 0.18, 0.18), "specularColor": (0.0, 0.0, 0.0), "roughness": 0.5,
                    "metallic": 0.0, "ior": 1.5, "opacity": 1.0, "useSpecularWorkflow": 0,
                    "emissiveColor": (0.0, 0.0, 0.0), "clearcoat": 0.0, "opacityThreshold": 0.0}
"""UsdPreviewSurface's inputs and the values its specification gives them when unauthored."""
UNDRAWN_INPUTS = {"emissiveColor": "emission", "clearcoat": "clear coat", "opacityThreshold": "cut-out opacity",
                  "normal": "normal maps", "displacement": "displacement", "occlusion": "occlusion"}
ROUGHNESS_MIN = 0.01


def shininess_from_roughness(roughness: float) -> float:
    """The Blinn-Phong exponent of a UsdPreviewSurface ``roughness``: ``2 / a^2 - 2`` with
    ``a = roughness^2`` (the exponent whose lobe matches a Beckmann distribution of slope
    ``a``; Walter et al. 2007), roughness clamped to >= 0.01; 0.5 gives 30, 1 gives 0."""
    a = max(float(roughness), ROUGHNESS_MIN) ** 2
    return max(0.0, 2.0 / (a * a) - 2.0)


def roughness_from_shininess(shininess: float) -> float:
    """The inverse of :func:`shininess_from_roughness` (export)."""
    return float(min(1.0, max(ROUGHNESS_MIN, (2.0 / (float(shininess) + 2.0)) ** 0.25)))


def material(reader, prim, per_item: bool = False) -> Material:
    """The material of ``prim``: the UsdPreviewSurface bound to it (read once per material),
    else its ``displayColor`` on the default material, else the default material
    (``per_item``: as :func:`display_colors`)."""
    from pxr import UsdShade

    bound, _ = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial(UsdShade.Tokens.full)
    if bound:
        key = str(bound.GetPath())
        if key not in reader.materials:
            reader.materials[key] = preview_surface(reader, bound)
        if reader.materials[key] is not None:
            return reader.materials[key]
    color = display_colors(reader, prim, per_item)
    if color is not None:
        return replace(DEFAULT_MATERIAL, name=f"{prim.GetPath()} displayColor", color=tuple(map(float, color[0])))
    return DEFAULT_MATERIAL


def display_colors(reader, prim, per_item: bool = False):
    """(N, 3) ``primvars:displayColor`` (flattened), or None. ``per_item``: the caller draws
    one colour per point or instance (sphere sets), so several colours are not reported."""
    from pxr import UsdGeom

    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("displayColor")
    if not pv or not pv.HasAuthoredValue():
        return None
    v = pv.ComputeFlattened(reader.time)
    if v is None or len(v) == 0:
        return None
    c = np.asarray(v, dtype=np.float64).reshape(-1, 3)
    if not np.all(np.isfinite(c)) or np.any(c < 0.0):
        raise reader.error(prim, "primvars:displayColor", "colours must be finite and >= 0")
    if len(c) > 1 and np.ptp(c, axis=0).max() > 0.0 and not per_item:
        reader.report.add("colours", prim.GetPath(), "per-face, per-point or per-instance displayColor is drawn "
                        "as the first colour (the renderer has one colour per object)")
    return c


def preview_surface(reader, bound):
    """The Material of a UsdPreviewSurface, None for another surface (reported)."""
    prim = bound.GetPrim()
    shader = bound.ComputeSurfaceSource()[0]
    if not shader or shader.GetShaderId() != "UsdPreviewSurface":
        what = shader.GetShaderId() if shader else "no surface shader"
        reader.report.add("surface", prim.GetPath(), f"materials whose surface is not a UsdPreviewSurface ({what}) "
                        "are drawn with displayColor or the default material")
        return None
    sp = shader.GetPrim()
    values = {}
    for name, default in PREVIEW_DEFAULTS.items():
        inp = shader.GetInput(name)
        value = default
        if inp:
            if inp.HasConnectedSource():
                reader.report.add(f"connected {name}", sp.GetPath(), f"textures and other connections are not "
                                f"drawn: inputs:{name} takes its own value or the default")
            attr = inp.GetAttr()
            if attr.HasAuthoredValue():
                v = attr.Get(reader.time)
                value = default if v is None else v
        try:
            a = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise reader.error(sp, f"inputs:{name}", f"must be a number or colour, got {value!r}") from None
        if a.shape != np.shape(default) or not np.all(np.isfinite(a)):
            raise reader.error(sp, f"inputs:{name}", f"must be a finite {'colour' if a.ndim else 'number'}, "
                             f"got {value!r}")
        values[name] = a
    for name, what in UNDRAWN_INPUTS.items():
        inp = shader.GetInput(name)
        if inp and (inp.HasConnectedSource() or inp.GetAttr().HasAuthoredValue()) and \
                np.any(values.get(name, 1.0) != PREVIEW_DEFAULTS.get(name, values.get(name, 1.0))):
            reader.report.add(f"undrawn {name}", sp.GetPath(), f"UsdPreviewSurface inputs:{name} ({what}) is not "
                            "drawn")
    for name in ("diffuseColor", "specularColor"):
        if np.any(values[name] < 0.0):
            raise reader.error(sp, f"inputs:{name}", "components must be >= 0")
    for name, lo, hi in (("roughness", 0.0, 1.0), ("metallic", 0.0, 1.0), ("opacity", 0.0, 1.0)):
        if not lo <= values[name] <= hi:
            raise reader.error(sp, f"inputs:{name}", f"must be in [{lo:g}, {hi:g}], got {float(values[name]):g}")
    if not values["ior"] > 0.0:
        raise reader.error(sp, "inputs:ior", f"must be > 0, got {float(values['ior']):g}")
    metallic, ior = float(values["metallic"]), float(values["ior"])
    diffuse = values["diffuseColor"]
    if int(values["useSpecularWorkflow"]):
        specular = float(np.mean(values["specularColor"]))
    else:
        f0 = ((ior - 1.0) / (ior + 1.0)) ** 2
        specular = (1.0 - metallic) * f0 + metallic * float(np.mean(diffuse))
    return Material(str(prim.GetPath()), tuple(map(float, diffuse)), specular,
                    shininess_from_roughness(float(values["roughness"])), metallic,
                    1.0 - float(values["opacity"]), ior)


__all__ = ["PREVIEW_DEFAULTS", "display_colors", "material", "preview_surface", "roughness_from_shininess",
           "shininess_from_roughness"]
