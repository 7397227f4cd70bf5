"""A stage's camera and render settings as the scene's :class:`~gpuobjects.camera.Camera`
(docs/usd.md, "The camera"), for the reader of :mod:`gpuobjects.usd.read`."""

from __future__ import annotations

import numpy as np

from ..camera import Camera
from ..errors import InputError


DEFAULT_RESOLUTION = 512
"""The image width without render settings; the height follows the camera's apertures."""


def camera(reader, resolution) -> Camera:
    """The stage's camera (``reader.camera_path``, else its first, else one framing the stage)
    at ``resolution`` (None: from the camera's apertures)."""
    if reader.camera_path is not None:
        prim = reader.stage.GetPrimAtPath(reader.camera_path) if reader.camera_path.startswith("/") else None
        if not prim or prim.GetTypeName() != "Camera":
            known = ", ".join(str(c.GetPath()) for c in reader.cameras) or "none"
            raise InputError(f"no camera at {reader.camera_path} (cameras on the stage: {known})", file=reader.path,
                             key="--camera")
    elif reader.cameras:
        prim = reader.cameras[0]
    else:
        return framing_camera(reader, resolution)
    return usd_camera(reader, prim, resolution)


def usd_camera(reader, prim, resolution) -> Camera:
    """A ``UsdGeomCamera`` prim as the scene's camera (docs/usd.md, "The camera")."""
    w = reader.world(prim)
    focal = reader.number(prim, "focalLength", 50.0)
    h_ap = reader.number(prim, "horizontalAperture", 20.955)
    v_ap = reader.number(prim, "verticalAperture", 15.2908)
    for key, v in (("focalLength", focal), ("horizontalAperture", h_ap), ("verticalAperture", v_ap)):
        if not v > 0.0:
            raise reader.error(prim, key, f"must be > 0, got {v:g}")
    for key in ("horizontalApertureOffset", "verticalApertureOffset"):
        if reader.number(prim, key, 0.0) != 0.0:
            reader.report.add("lens shift", prim.GetPath(), "camera aperture offsets (lens shift) are not drawn")
    clip = reader.value(prim, "clippingRange", (1.0, 1000000.0))
    near, far = (float(v) for v in clip)
    if not (0.0 < near < far) or not np.isfinite(far):
        raise reader.error(prim, "clippingRange", f"must be 0 < near < far, got ({near:g}, {far:g})")
    projection = reader.token(prim, "projection", "perspective", ("perspective", "orthographic"))
    units = float(np.linalg.norm(w[:3, 2]))
    eye = w[:3, 3]
    forward = -w[:3, 2] / units
    up = w[:3, 1]
    if resolution is None:
        resolution = (DEFAULT_RESOLUTION, max(1, round(DEFAULT_RESOLUTION * v_ap / h_ap)))
    fov_y = float(np.degrees(2.0 * np.arctan(0.5 * v_ap / focal)))
    view_height = 0.1 * v_ap * float(np.linalg.norm(w[:3, 1]))     # apertures are in tenths of a unit
    focus = reader.number(prim, "focusDistance", 0.0)
    target = eye + forward * (focus * units if focus > 0.0 else units)
    try:
        return Camera(eye, target, up, projection, fov_y, view_height, near * units, far * units, resolution)
    except InputError as exc:
        raise InputError(exc.message, file=reader.path, where=str(prim.GetPath()), key=exc.key) from None


def framing_camera(reader, resolution) -> Camera:
    """No camera on the stage: one framing every object from the front, above and right
    (the gallery's direction), 45 degrees high."""
    if not reader.objects:
        center, radius = np.zeros(3), 1.0
    else:
        bounds = [o.bounds() for o in reader.objects]
        lo = np.min([b[0] for b in bounds], axis=0)
        hi = np.max([b[1] for b in bounds], axis=0)
        center, radius = 0.5 * (lo + hi), max(0.5 * float(np.linalg.norm(hi - lo)), 1e-9)
    direction = np.array([0.35, 0.45, 1.0]) / np.linalg.norm([0.35, 0.45, 1.0])
    distance = 1.1 * radius / np.sin(np.radians(22.5))
    return Camera(center + distance * direction, center, np.array([0.0, 1.0, 0.0]), "perspective", 45.0, 2.0,
                  0.01 * distance, distance + 2.0 * radius, resolution or (DEFAULT_RESOLUTION, DEFAULT_RESOLUTION))


def render_settings(reader):
    """(width, height) of the stage's render settings (its metadata's, or the first), or None."""
    from pxr import UsdRender

    settings = UsdRender.Settings.GetStageRenderSettings(reader.stage)
    if not settings:
        found = [p for p in reader.stage.Traverse() if p.GetTypeName() == "RenderSettings"]
        settings = UsdRender.Settings(found[0]) if found else None
    if not settings:
        return None, None
    prim = settings.GetPrim()
    res = reader.value(prim, "resolution", None)
    camera = None
    targets = settings.GetCameraRel().GetTargets()
    if targets:
        camera = str(targets[0])
    if res is None:
        return None, camera
    w, h = (int(v) for v in res)
    if w < 1 or h < 1:
        raise reader.error(prim, "resolution", f"must be at least 1 x 1, got {w} x {h}")
    return (w, h), camera


__all__ = ["DEFAULT_RESOLUTION", "camera", "framing_camera", "render_settings", "usd_camera"]
