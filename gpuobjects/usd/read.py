"""A USD stage -> :class:`~gpuobjects.scene.Scene` (the mapping: docs/usd.md).

The stage is opened with usd-core and read at one time code; every prim the
renderer draws becomes the object a TOML file would make: the implicit prims
exactly (:mod:`gpuobjects.usd.shapes`), meshes to the mesh path, points and
point instancers of spheres to sphere sets; ``UsdPreviewSurface`` materials,
``UsdLux`` lights and the camera come along. World space is the stage's,
turned Y-up and scaled to metres (``upAxis``, ``metersPerUnit``).

Nothing is dropped silently: a prim this reader does not draw is reported in
:attr:`Scene.warnings`, one line per prim type naming the first prim, and so
is each attribute it can only approximate. Bad values are an
:class:`InputError` naming the file, the prim and the attribute.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..camera import Camera
from ..environment import Environment
from ..errors import InputError
from ..fields import MAX_MAGNITUDE
from . import cameras, geometry, lights, shapes
from .looks import material

IMPLICIT = {"Sphere", "Cube", "Cylinder", "Cone", "Capsule", "Cylinder_1", "Capsule_1", "Plane"}
STRUCTURAL = {"", "Xform", "Scope", "GeomSubset", "SkelRoot"}
"""Prim types that draw nothing themselves: their children are read."""
CONSUMED = {"Material", "Shader", "NodeGraph", "RenderSettings", "RenderProduct", "RenderVar", "RenderPass"}
"""Prim types read where they are used (a binding, the render settings), not drawn."""
READERS = {"Mesh": geometry.mesh, "Points": geometry.points, "PointInstancer": geometry.instancer,
           "DistantLight": lights.distant, "SphereLight": lights.sphere, "DomeLight": lights.dome,
           "DomeLight_1": lights.dome}
"""Prim type -> the function reading one such prim into the reader's objects or lights."""
Y_UP_FROM_Z_UP = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0], [0, -1.0, 0, 0], [0, 0, 0, 1.0]])
"""(x, y, z) of a Z-up stage -> (x, z, -y): Z up becomes Y up, the handedness kept."""


@dataclass
class Report:
    """What the reader could not draw or drew approximately: one line per kind of thing, with
    the first prim it concerns and how many."""

    lines: dict = field(default_factory=dict)

    def add(self, key: str, path, message: str) -> None:
        entry = self.lines.setdefault(key, [str(path), 0, message])
        entry[1] += 1

    def render(self) -> tuple[str, ...]:
        out = []
        for first, count, message in self.lines.values():
            more = f" (and {count - 1} more)" if count > 1 else ""
            out.append(f"{message}: {first}{more}" if first else message)
        return tuple(out)


class _Reader:
    def __init__(self, path: Path, stage, time, camera_path):
        from pxr import Usd, UsdGeom

        self.Usd, self.UsdGeom = Usd, UsdGeom
        self.path = path
        self.stage = stage
        self.time = time
        self.camera_path = camera_path
        self.report = Report()
        self.xforms = UsdGeom.XformCache(time)
        up = UsdGeom.GetStageUpAxis(stage)
        mpu = float(UsdGeom.GetStageMetersPerUnit(stage))
        if not (np.isfinite(mpu) and mpu > 0.0):
            raise InputError(f"must be > 0, got {mpu:g}", file=path, key="metersPerUnit")
        self.meters_per_unit = mpu
        root = Y_UP_FROM_Z_UP.copy() if up == "Z" else np.eye(4)
        root[:3, :3] *= mpu
        self.root = root
        self.materials: dict = {}
        self.objects: list = []
        self.lights: list = []
        self.environment = None
        self.cameras: list = []

    # -- errors and values ------------------------------------------------------
    def error(self, prim, key, message) -> InputError:
        return InputError(message, file=self.path, where=str(prim.GetPath()), key=key)

    def value(self, prim, name, default=None):
        attr = prim.GetAttribute(name)
        if not attr or not attr.HasValue():
            return default
        v = attr.Get(self.time)
        return default if v is None else v

    def number(self, prim, name, default):
        v = self.value(prim, name, default)
        try:
            out = float(v)
        except (TypeError, ValueError):
            raise self.error(prim, name, f"must be a number, got {v!r}") from None
        if not np.isfinite(out):
            raise self.error(prim, name, f"must be finite, got {out}")
        if abs(out) > MAX_MAGNITUDE:
            raise self.error(prim, name, f"must be within +-{MAX_MAGNITUDE:g}, got {out:g} (the GPU holds float32)")
        return out

    def token(self, prim, name, default, choices):
        v = str(self.value(prim, name, default))
        if v not in choices:
            raise self.error(prim, name, f"must be one of {', '.join(choices)}, got {v!r}")
        return v

    def array(self, prim, name, width=None, default=None, dtype=np.float64):
        v = self.value(prim, name, None)
        if v is None:
            return default
        try:
            a = np.asarray(v, dtype=dtype)
        except (TypeError, ValueError):
            raise self.error(prim, name, f"must be an array of numbers, got {type(v).__name__}") from None
        if width is not None and (a.ndim != 2 or a.shape[1] != width) and not (a.size == 0):
            raise self.error(prim, name, f"must be an array of {width}-vectors, got shape {a.shape}")
        if a.size == 0 and width is not None:
            a = a.reshape(0, width)
        if dtype is np.float64 and not np.all(np.isfinite(a)):
            raise self.error(prim, name, "holds values that are not finite")
        if a.size and np.abs(a).max() > MAX_MAGNITUDE:
            raise self.error(prim, name, f"holds values beyond +-{MAX_MAGNITUDE:g} (the GPU holds float32)")
        return a

    def world(self, prim) -> np.ndarray:
        """``world_from_local`` (4, 4), column vectors, metres, Y up."""
        m = np.array(self.xforms.GetLocalToWorldTransform(prim), dtype=np.float64).T
        if not np.all(np.isfinite(m)):
            raise self.error(prim, "xformOp", "the composed world transform is not finite")
        return self.root @ m

    # -- the walk ------------------------------------------------------------------
    def read(self):
        Usd, UsdGeom = self.Usd, self.UsdGeom
        walk = iter(Usd.PrimRange.Stage(self.stage, Usd.TraverseInstanceProxies()))
        for prim in walk:
            kind = prim.GetTypeName()
            if kind in CONSUMED:
                walk.PruneChildren()
                continue
            if prim.IsA(UsdGeom.Imageable):
                image = UsdGeom.Imageable(prim)
                if image.ComputeVisibility(self.time) == UsdGeom.Tokens.invisible:
                    walk.PruneChildren()
                    continue
                if image.ComputePurpose() in (UsdGeom.Tokens.proxy, UsdGeom.Tokens.guide):
                    walk.PruneChildren()
                    continue
            if kind in STRUCTURAL:
                continue
            if kind in IMPLICIT:
                self._implicit(prim, kind)
            elif kind in READERS:
                READERS[kind](self, prim)
            elif kind == "Camera":
                self.cameras.append(prim)
            else:
                self.report.add(f"type {kind}", prim.GetPath(), f"skipped {kind} prims (not drawn)")
            if kind in ("PointInstancer", "Mesh") or kind in IMPLICIT:
                walk.PruneChildren()        # an instancer's prototypes are drawn through it; subsets are read

    # -- materials ---------------------------------------------------------------------
    # -- implicit prims ----------------------------------------------------------------------
    def _implicit(self, prim, kind):
        name = str(prim.GetPath())
        world = self.world(prim)
        look = material(self, prim)
        axes = ("X", "Y", "Z")
        try:
            if kind == "Sphere":
                obj = shapes.sphere(world, self.number(prim, "radius", 1.0), look, name)
            elif kind == "Cube":
                obj = shapes.cube(world, self.number(prim, "size", 2.0), look, name)
            elif kind == "Plane":
                obj = shapes.plane(world, self.token(prim, "axis", "Z", axes), self.number(prim, "width", 2.0),
                                   self.number(prim, "length", 2.0), look, name)
            else:
                axis = self.token(prim, "axis", "Z", axes)
                height = self.number(prim, "height", 1.0 if kind.startswith("Capsule") else 2.0)
                if kind in ("Cylinder", "Cone", "Capsule"):
                    radius = self.number(prim, "radius", 0.5 if kind == "Capsule" else 1.0)
                    obj = getattr(shapes, kind.lower())(world, axis, radius, height, look, name)
                else:
                    r = 0.5 if kind == "Capsule_1" else 1.0
                    obj = getattr(shapes, kind.lower())(world, axis, self.number(prim, "radiusBottom", r),
                                                        self.number(prim, "radiusTop", r), height, look, name)
        except InputError as exc:
            raise exc.located(file=self.path, where=name) from None
        self.objects.append(obj)

    # -- cameras -------------------------------------------------------------------------------


def _tf_message(exc) -> str:
    """The messages of a ``Tf.ErrorException`` without USD's source locations: each error's
    commentary, which quotes the text where the parser stopped (and so may not decode: a
    damaged file's bytes are not UTF-8)."""
    messages = []
    for error in exc.args:
        try:
            m = error.commentary if hasattr(error, "commentary") else str(error)
        except UnicodeDecodeError:
            m = "bytes that are not UTF-8 text"
        m = " ".join(str(m).split())
        if m and m not in messages:
            messages.append(m)
    return "; ".join(messages) or "no reason given"


def open_stage(path: Path):
    from pxr import Tf, Usd

    if not path.exists():
        raise InputError("scene file not found", file=path)
    if path.is_dir():
        raise InputError("is a directory, not a scene file", file=path)
    try:
        with open(path, "rb"):
            pass
    except OSError as exc:
        raise InputError(f"cannot read scene file: {exc.strerror}", file=path) from None
    try:
        stage = Usd.Stage.Open(str(path), Usd.Stage.LoadAll)
    except Tf.ErrorException as exc:
        raise InputError(f"not a readable USD stage: {_tf_message(exc)}", file=path) from None
    if stage is None:
        raise InputError("not a readable USD stage", file=path)
    return stage


@dataclass(frozen=True, eq=False)
class Stage:
    """What a stage holds, for :func:`gpuobjects.scene.load_scene` to make its Scene of:
    ``lights`` empty where the stage has none (the scene's default lights then), ``background``
    None where the stage does not say (the default)."""

    camera: Camera
    objects: tuple
    lights: tuple
    background: tuple | None
    environment: Environment | None
    warnings: tuple[str, ...]


def _read(path, camera, time):
    from pxr import Tf, Usd

    stage = open_stage(path)
    errors = stage.GetCompositionErrors()
    if errors:
        first = errors[0]
        where = str(first.rootSite.path) if getattr(first, "rootSite", None) is not None else None
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise InputError(f"the stage does not compose: {' '.join(str(first).split())}{more}", file=path,
                         where=where)
    if time is not None:
        if not np.isfinite(time):
            raise InputError(f"must be a finite time code, got {time}", file=path, key="--time")
        code = Usd.TimeCode(float(time))
    elif stage.HasAuthoredTimeCodeRange():
        code = Usd.TimeCode(stage.GetStartTimeCode())
    else:
        code = Usd.TimeCode.EarliestTime()
    reader = _Reader(path, stage, code, camera)
    try:
        reader.read()
        resolution, settings_camera = cameras.render_settings(reader)
        if reader.camera_path is None and settings_camera is not None:
            reader.camera_path = settings_camera
        cam = cameras.camera(reader, resolution)
    except Tf.ErrorException as exc:
        raise InputError(f"USD failed while reading the stage: {_tf_message(exc)}", file=path) from None
    return stage, reader, cam


def read_stage(path, camera: str | None = None, time: float | None = None) -> Stage:
    """Read the USD stage at ``path`` (see the module): at time code ``time`` (default: the
    stage's start time code, else its earliest samples), through the camera prim ``camera``
    (default: the render settings' camera, else the stage's first, else one framing the
    stage)."""
    from pxr import Tf

    path = Path(path)
    # USD's own diagnostics would print to stderr in its format: trap them, and say them as ours
    with Tf.DiagnosticTrap() as trap:
        try:
            stage, reader, cam = _read(path, camera, time)
        finally:
            usd_warnings = [str(w.commentary) for w in trap.GetWarnings()]
            usd_errors = [str(e.commentary) for e in trap.GetErrors()]
            trap.Clear()
    if usd_errors:
        raise InputError(f"USD reported errors reading the stage: {'; '.join(dict.fromkeys(usd_errors))}", file=path)
    for message in dict.fromkeys(usd_warnings):
        reader.report.add(f"usd {message}", "", f"USD warned: {message}")
    background = None
    data = stage.GetRootLayer().customLayerData.get("gpuobjects", {})
    if "background" in data:
        bg = np.asarray(data["background"], dtype=np.float64).reshape(-1)
        if bg.shape != (3,) or not np.all(np.isfinite(bg)) or np.any(bg < 0.0):
            raise InputError("gpuobjects.background must be three finite numbers >= 0", file=path,
                             key="customLayerData")
        background = tuple(map(float, bg))
    environment = reader.environment
    if environment is not None and data.get("environment_background") is False:
        environment = replace(environment, background=False)
    return Stage(cam, tuple(reader.objects), tuple(reader.lights), background, environment, reader.report.render())


__all__ = ["Report", "Stage", "open_stage", "read_stage"]
