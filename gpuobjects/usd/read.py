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
from ..environment import Environment, direction_to_uv, sample_bilinear, texel_directions
from ..errors import InputError
from ..fields import MAX_MAGNITUDE
from ..lighting import DEFAULT_MATERIAL, Light, Material
from ..primitives import Mesh, SphereSet
from . import shapes

IMPLICIT = {"Sphere", "Cube", "Cylinder", "Cone", "Capsule", "Cylinder_1", "Capsule_1", "Plane"}
STRUCTURAL = {"", "Xform", "Scope", "GeomSubset", "SkelRoot"}
"""Prim types that draw nothing themselves: their children are read."""
CONSUMED = {"Material", "Shader", "NodeGraph", "RenderSettings", "RenderProduct", "RenderVar", "RenderPass"}
"""Prim types read where they are used (a binding, the render settings), not drawn."""
LIGHTS = {"DistantLight", "SphereLight", "DomeLight", "DomeLight_1"}
DEFAULT_RESOLUTION = 512
"""The image width without render settings; the height follows the camera's apertures."""
PREVIEW_DEFAULTS = {"diffuseColor": (0.18, 0.18, 0.18), "specularColor": (0.0, 0.0, 0.0), "roughness": 0.5,
                    "metallic": 0.0, "ior": 1.5, "opacity": 1.0, "useSpecularWorkflow": 0,
                    "emissiveColor": (0.0, 0.0, 0.0), "clearcoat": 0.0, "opacityThreshold": 0.0}
"""UsdPreviewSurface's inputs and the values its specification gives them when unauthored."""
UNDRAWN_INPUTS = {"emissiveColor": "emission", "clearcoat": "clear coat", "opacityThreshold": "cut-out opacity",
                  "normal": "normal maps", "displacement": "displacement", "occlusion": "occlusion"}
Y_UP_FROM_Z_UP = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0], [0, -1.0, 0, 0], [0, 0, 0, 1.0]])
"""(x, y, z) of a Z-up stage -> (x, z, -y): Z up becomes Y up, the handedness kept."""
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
            handler = None if kind in IMPLICIT else getattr(self, f"_read_{kind}", None)
            if kind in IMPLICIT:
                self._implicit(prim, kind)
            elif handler is not None:
                handler(prim)
            else:
                self.report.add(f"type {kind}", prim.GetPath(), f"skipped {kind} prims (not drawn)")
            if kind in ("PointInstancer", "Mesh") or kind in IMPLICIT:
                walk.PruneChildren()        # an instancer's prototypes are drawn through it; subsets are read

    # -- materials ---------------------------------------------------------------------
    def material(self, prim) -> Material:
        from pxr import UsdShade

        bound, _ = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial(UsdShade.Tokens.full)
        if bound:
            key = str(bound.GetPath())
            if key not in self.materials:
                self.materials[key] = self._preview_surface(bound)
            if self.materials[key] is not None:
                return self.materials[key]
        color = self.display_colors(prim)
        if color is not None:
            return replace(DEFAULT_MATERIAL, name=f"{prim.GetPath()} displayColor", color=tuple(map(float, color[0])))
        return DEFAULT_MATERIAL

    def display_colors(self, prim):
        """(N, 3) ``primvars:displayColor`` (flattened), or None."""
        from pxr import UsdGeom

        pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("displayColor")
        if not pv or not pv.HasAuthoredValue():
            return None
        v = pv.ComputeFlattened(self.time)
        if v is None or len(v) == 0:
            return None
        c = np.asarray(v, dtype=np.float64).reshape(-1, 3)
        if not np.all(np.isfinite(c)) or np.any(c < 0.0):
            raise self.error(prim, "primvars:displayColor", "colours must be finite and >= 0")
        if len(c) > 1 and np.ptp(c, axis=0).max() > 0.0:
            self.report.add("colours", prim.GetPath(), "per-face, per-point or per-instance displayColor is drawn "
                            "as the first colour (the renderer has one colour per object)")
        return c

    def _preview_surface(self, bound):
        """The Material of a UsdPreviewSurface, None for another surface (reported)."""
        prim = bound.GetPrim()
        shader = bound.ComputeSurfaceSource()[0]
        if not shader or shader.GetShaderId() != "UsdPreviewSurface":
            what = shader.GetShaderId() if shader else "no surface shader"
            self.report.add("surface", prim.GetPath(), f"materials whose surface is not a UsdPreviewSurface ({what}) "
                            "are drawn with displayColor or the default material")
            return None
        sp = shader.GetPrim()
        values = {}
        for name, default in PREVIEW_DEFAULTS.items():
            inp = shader.GetInput(name)
            value = default
            if inp:
                if inp.HasConnectedSource():
                    self.report.add(f"connected {name}", sp.GetPath(), f"textures and other connections are not "
                                    f"drawn: inputs:{name} takes its own value or the default")
                attr = inp.GetAttr()
                if attr.HasAuthoredValue():
                    v = attr.Get(self.time)
                    value = default if v is None else v
            try:
                a = np.asarray(value, dtype=np.float64)
            except (TypeError, ValueError):
                raise self.error(sp, f"inputs:{name}", f"must be a number or colour, got {value!r}") from None
            if a.shape != np.shape(default) or not np.all(np.isfinite(a)):
                raise self.error(sp, f"inputs:{name}", f"must be a finite {'colour' if a.ndim else 'number'}, "
                                 f"got {value!r}")
            values[name] = a
        for name, what in UNDRAWN_INPUTS.items():
            inp = shader.GetInput(name)
            if inp and (inp.HasConnectedSource() or inp.GetAttr().HasAuthoredValue()) and \
                    np.any(values.get(name, 1.0) != PREVIEW_DEFAULTS.get(name, values.get(name, 1.0))):
                self.report.add(f"undrawn {name}", sp.GetPath(), f"UsdPreviewSurface inputs:{name} ({what}) is not "
                                "drawn")
        for name in ("diffuseColor", "specularColor"):
            if np.any(values[name] < 0.0):
                raise self.error(sp, f"inputs:{name}", "components must be >= 0")
        for name, lo, hi in (("roughness", 0.0, 1.0), ("metallic", 0.0, 1.0), ("opacity", 0.0, 1.0)):
            if not lo <= values[name] <= hi:
                raise self.error(sp, f"inputs:{name}", f"must be in [{lo:g}, {hi:g}], got {float(values[name]):g}")
        if not values["ior"] > 0.0:
            raise self.error(sp, "inputs:ior", f"must be > 0, got {float(values['ior']):g}")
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

    # -- implicit prims ----------------------------------------------------------------------
    def _implicit(self, prim, kind):
        name = str(prim.GetPath())
        world = self.world(prim)
        material = self.material(prim)
        axes = ("X", "Y", "Z")
        try:
            if kind == "Sphere":
                obj = shapes.sphere(world, self.number(prim, "radius", 1.0), material, name)
            elif kind == "Cube":
                obj = shapes.cube(world, self.number(prim, "size", 2.0), material, name)
            elif kind == "Plane":
                obj = shapes.plane(world, self.token(prim, "axis", "Z", axes), self.number(prim, "width", 2.0),
                                   self.number(prim, "length", 2.0), material, name)
            else:
                axis = self.token(prim, "axis", "Z", axes)
                height = self.number(prim, "height", 1.0 if kind.startswith("Capsule") else 2.0)
                if kind in ("Cylinder", "Cone", "Capsule"):
                    radius = self.number(prim, "radius", 0.5 if kind == "Capsule" else 1.0)
                    obj = getattr(shapes, kind.lower())(world, axis, radius, height, material, name)
                else:
                    r = 0.5 if kind == "Capsule_1" else 1.0
                    obj = getattr(shapes, kind.lower())(world, axis, self.number(prim, "radiusBottom", r),
                                                        self.number(prim, "radiusTop", r), height, material, name)
        except InputError as exc:
            raise exc.located(file=self.path, where=name) from None
        self.objects.append(obj)

    # -- meshes ----------------------------------------------------------------------------
    def _read_Mesh(self, prim):
        from pxr import UsdGeom

        name = str(prim.GetPath())
        points = self.array(prim, "points", 3)
        counts = self.array(prim, "faceVertexCounts", dtype=np.int64)
        indices = self.array(prim, "faceVertexIndices", dtype=np.int64)
        if points is None or counts is None or indices is None or len(counts) == 0:
            self.report.add("empty mesh", prim.GetPath(), "skipped meshes without points or faces")
            return
        if np.any(counts < 3):
            raise self.error(prim, "faceVertexCounts", f"face {int(np.argmax(counts < 3))} has fewer than 3 vertices")
        if counts.sum() != len(indices):
            raise self.error(prim, "faceVertexIndices", f"holds {len(indices)} indices, faceVertexCounts add up to "
                             f"{int(counts.sum())}")
        if len(indices) and (indices.min() < 0 or indices.max() >= len(points)):
            raise self.error(prim, "faceVertexIndices", f"indexes points beyond the {len(points)} there are")
        scheme = str(self.value(prim, "subdivisionScheme", "catmullClark"))
        if scheme != "none":
            self.report.add("subdivision", prim.GetPath(), f"subdivision surfaces ({scheme}) are drawn as their base "
                            "mesh")
        left = self.token(prim, "orientation", "rightHanded", ("rightHanded", "leftHanded")) == "leftHanded"
        double_sided = bool(self.value(prim, "doubleSided", False))
        holes = self.array(prim, "holeIndices", dtype=np.int64, default=np.zeros(0, dtype=np.int64))
        # fan triangulation of each face (Hydra's): corner k of face f -> (start, start + k, start + k + 1)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        face_of = np.repeat(np.arange(len(counts)), counts - 2)
        k = np.arange(len(face_of)) - np.repeat(np.cumsum(counts - 2) - (counts - 2), counts - 2)
        corners = np.stack([starts[face_of], starts[face_of] + k + 1, starts[face_of] + k + 2], axis=1)
        if left:
            corners = corners[:, ::-1]
        keep = ~np.isin(face_of, holes)
        normals, interp = self._normals(prim, len(points), len(counts), len(indices))
        if normals is None:
            import trimesh

            welded = trimesh.Trimesh(points, indices[corners[keep]], process=False)
            vertex_normals = np.asarray(welded.vertex_normals)
            vertices, tri, vnormals = points, indices[corners], vertex_normals
        elif interp in ("vertex", "varying"):
            vertices, tri, vnormals = points, indices[corners], normals
        else:                                       # faceVarying or uniform: one vertex per face corner
            vertices, tri = points[indices], corners
            vnormals = normals if interp == "faceVarying" else np.repeat(normals, counts, axis=0)
        norm = np.linalg.norm(vnormals, axis=1, keepdims=True)
        vnormals = np.where(norm > 0.0, vnormals / np.where(norm > 0.0, norm, 1.0), [0.0, 0.0, 1.0])
        world = self.world(prim)
        groups = self._subsets(prim, len(counts), face_of)
        for label, faces, material in groups:
            sel = keep & faces
            if not sel.any():
                continue
            try:
                self.objects.append(Mesh(vertices, tri[sel], vnormals, world, material, name + label, double_sided))
            except InputError as exc:
                raise exc.located(file=self.path, where=name) from None

    def _normals(self, prim, n_points, n_faces, n_corners):
        from pxr import UsdGeom

        pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("normals")
        if pv and pv.HasAuthoredValue():
            value, interp, key = pv.ComputeFlattened(self.time), pv.GetInterpolation(), "primvars:normals"
        else:
            attr = prim.GetAttribute("normals")
            if not attr or not attr.HasAuthoredValue():
                return None, None
            value, interp, key = attr.Get(self.time), UsdGeom.Mesh(prim).GetNormalsInterpolation(), "normals"
        n = np.asarray(value, dtype=np.float64).reshape(-1, 3)
        want = {"vertex": n_points, "varying": n_points, "faceVarying": n_corners, "uniform": n_faces}
        if interp not in want:
            self.report.add("normals", prim.GetPath(), f"{interp} normals are not drawn (computed instead)")
            return None, None
        if len(n) != want[interp] or not np.all(np.isfinite(n)):
            raise self.error(prim, key, f"{interp} normals: expected {want[interp]} finite normals, got {len(n)}")
        return n, interp

    def _subsets(self, prim, n_faces, face_of):
        """(name suffix, triangle mask, material) per materialBind subset, then the rest."""
        from pxr import UsdGeom

        material = self.material(prim)
        subsets = UsdGeom.Subset.GetGeomSubsets(UsdGeom.Imageable(prim), UsdGeom.Tokens.face, "materialBind")
        taken = np.zeros(n_faces, dtype=bool)
        out = []
        for subset in subsets:
            faces = np.asarray(subset.GetIndicesAttr().Get(self.time) or [], dtype=np.int64)
            if len(faces) and (faces.min() < 0 or faces.max() >= n_faces):
                raise self.error(subset.GetPrim(), "indices", f"indexes faces beyond the {n_faces} there are")
            mask = np.zeros(n_faces, dtype=bool)
            mask[faces] = True
            mask &= ~taken
            taken |= mask
            out.append((f":{subset.GetPrim().GetName()}", mask[face_of], self.material(subset.GetPrim())))
        out.append(("", ~taken[face_of], material))
        return out

    # -- sphere sets ----------------------------------------------------------------------
    def _radius_scale(self, prim, linear) -> float:
        at = shapes.Placement(np.block([[linear, np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]]))
        s = at.scale
        if s is None:
            self.report.add("ellipsoidal points", prim.GetPath(), "points under a non-uniform scale are drawn as "
                            "spheres (radii scaled by the cube root of the determinant)")
            s = float(abs(np.linalg.det(linear)) ** (1.0 / 3.0))
        return s

    def _read_Points(self, prim):
        name = str(prim.GetPath())
        points = self.array(prim, "points", 3)
        if points is None or len(points) == 0:
            self.report.add("empty points", prim.GetPath(), "skipped Points without points")
            return
        widths = self._widths(prim, len(points))
        world = self.world(prim)
        centers = points @ world[:3, :3].T + world[:3, 3]
        radii = 0.5 * widths * self._radius_scale(prim, world[:3, :3])
        try:
            self.objects.append(SphereSet(centers, radii, self.material(prim), name))
        except InputError as exc:
            raise exc.located(file=self.path, where=name) from None

    def _widths(self, prim, n):
        from pxr import UsdGeom

        pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("widths")
        if pv and pv.HasAuthoredValue():
            w, key = np.asarray(pv.ComputeFlattened(self.time), dtype=np.float64), "primvars:widths"
        else:
            w, key = self.array(prim, "widths"), "widths"
        if w is None or len(w) == 0:
            self.report.add("widths", prim.GetPath(), "Points without widths are drawn 1 unit wide")
            w = np.ones(1)
        if len(w) not in (1, n):
            raise self.error(prim, key, f"holds {len(w)} widths for {n} points (one, or one per point)")
        if not np.all(np.isfinite(w)) or np.any(w <= 0.0):
            raise self.error(prim, key, "widths (diameters) must be finite and > 0")
        return np.broadcast_to(w, (n,)).astype(np.float64)

    def _read_PointInstancer(self, prim):
        from pxr import UsdGeom

        name = str(prim.GetPath())
        inst = UsdGeom.PointInstancer(prim)
        targets = inst.GetPrototypesRel().GetTargets()
        indices = self.array(prim, "protoIndices", dtype=np.int64)
        if indices is None or len(indices) == 0 or not targets:
            self.report.add("empty instancer", prim.GetPath(), "skipped PointInstancers without instances")
            return
        if indices.min() < 0 or indices.max() >= len(targets):
            raise self.error(prim, "protoIndices", f"indexes prototypes beyond the {len(targets)} there are")
        xforms = inst.ComputeInstanceTransformsAtTime(self.time, self.time)
        if xforms is None or len(xforms) != len(indices):
            raise self.error(prim, "positions", "the instances' positions, orientations and scales do not match "
                             "protoIndices")
        mats = np.asarray(xforms, dtype=np.float64).reshape(-1, 4, 4).transpose(0, 2, 1)   # column vectors
        visible = np.ones(len(indices), dtype=bool)
        ids = self.array(prim, "ids", dtype=np.int64)
        hidden = self.array(prim, "invisibleIds", dtype=np.int64)
        if hidden is not None and len(hidden):
            visible &= ~np.isin(ids if ids is not None else np.arange(len(indices)), hidden)
        world = self.world(prim)
        colors = self.display_colors(prim)
        for p, target in enumerate(targets):
            proto = self.stage.GetPrimAtPath(target)
            if not proto:
                raise self.error(prim, "prototypes", f"targets {target}, which is not on the stage")
            spheres = [q for q in self.Usd.PrimRange(proto) if q.GetTypeName() == "Sphere"]
            others = [q for q in self.Usd.PrimRange(proto) if q.IsA(UsdGeom.Gprim) and q.GetTypeName() != "Sphere"]
            if others:
                self.report.add("prototypes", others[0].GetPath(), "point instancer prototypes other than spheres are "
                                "not drawn")
            sel = visible & (indices == p)
            if not sel.any():
                continue
            for sphere in spheres:
                # the sphere's transform below the prototype's root (whose own is in each instance's)
                rel = np.array(self.xforms.ComputeRelativeTransform(sphere, proto)[0], dtype=np.float64).T \
                    if sphere != proto else np.eye(4)
                r = self.number(sphere, "radius", 1.0)
                if not r > 0.0:
                    raise self.error(sphere, "radius", f"must be > 0, got {r:g}")
                full = world @ mats[sel] @ rel
                centers = full[:, :3, 3]
                scales = self._radius_scales(prim, full[:, :3, :3])
                material = self.material(sphere)
                if colors is not None:
                    material = replace(material, name=f"{name} displayColor", color=tuple(map(float, colors[0])))
                try:
                    self.objects.append(SphereSet(centers, r * scales, material, f"{name}:{sphere.GetName()}"))
                except InputError as exc:
                    raise exc.located(file=self.path, where=name) from None

    def _radius_scales(self, prim, linear):
        g = np.einsum("nji,njk->nik", linear, linear)
        s2 = np.einsum("nii->n", g) / 3.0
        off = np.abs(g - s2[:, None, None] * np.eye(3)).max(axis=(1, 2))
        similar = off <= shapes.SIMILARITY_RTOL * s2
        if not similar.all():
            self.report.add("ellipsoidal points", prim.GetPath(), "points under a non-uniform scale are drawn as "
                            "spheres (radii scaled by the cube root of the determinant)")
        return np.where(similar, np.sqrt(s2), np.abs(np.linalg.det(linear)) ** (1.0 / 3.0))

    # -- lights ------------------------------------------------------------------------------
    def _light_radiance(self, prim):
        color = np.asarray(self.value(prim, "inputs:color", (1.0, 1.0, 1.0)), dtype=np.float64).reshape(3)
        if not np.all(np.isfinite(color)) or np.any(color < 0.0):
            raise self.error(prim, "inputs:color", "components must be finite and >= 0")
        intensity = self.number(prim, "inputs:intensity", 1.0)
        attr = prim.GetAttribute("inputs:intensity")
        if not (attr and attr.HasAuthoredValue()) and intensity != 1.0:
            self.report.add(f"fallback intensity {prim.GetTypeName()}", prim.GetPath(),
                            f"{prim.GetTypeName()} inputs:intensity is not authored: USD's fallback {intensity:g} is "
                            "used as the light's intensity")
        if intensity < 0.0:
            raise self.error(prim, "inputs:intensity", f"must be >= 0, got {intensity:g}")
        intensity *= 2.0 ** self.number(prim, "inputs:exposure", 0.0)
        if bool(self.value(prim, "inputs:enableColorTemperature", False)):
            from pxr import UsdLux

            kelvin = self.number(prim, "inputs:colorTemperature", 6500.0)
            color = color * np.asarray(UsdLux.BlackbodyTemperatureAsRgb(kelvin), dtype=np.float64)
        return color, intensity

    def _read_DistantLight(self, prim):
        color, intensity = self._light_radiance(prim)
        w = self.world(prim)
        direction = -w[:3, 2]
        self.lights.append(Light("directional", tuple(map(float, color)), float(intensity),
                                 tuple(map(float, direction / np.linalg.norm(direction)))))

    def _read_SphereLight(self, prim):
        color, intensity = self._light_radiance(prim)
        self.lights.append(Light("point", tuple(map(float, color)), float(intensity),
                                 tuple(map(float, self.world(prim)[:3, 3]))))

    def _read_DomeLight(self, prim):
        color, intensity = self._light_radiance(prim)
        attr = prim.GetAttribute("inputs:texture:file")
        asset = attr.Get(self.time) if attr and attr.HasAuthoredValue() else None
        if asset is None or not asset.path:
            self.lights.append(Light("ambient", tuple(map(float, color)), float(intensity)))
            return
        fmt = self.token(prim, "inputs:texture:format", "automatic",
                         ("automatic", "latlong", "mirroredBall", "angular", "cubeMapVerticalCross"))
        if fmt not in ("automatic", "latlong"):
            self.report.add("dome format", prim.GetPath(), f"dome light textures other than latlong ({fmt}) are not "
                            "drawn")
            return
        if self.environment is not None:
            self.report.add("domes", prim.GetPath(), "a second textured dome light is not drawn (the first is the "
                            "environment)")
            return
        file = asset.resolvedPath or ""
        if not file:
            raise self.error(prim, "inputs:texture:file", f"file not found: {asset.path}")
        try:
            pixels = self._texture(file)
        except InputError as exc:
            raise self.error(prim, "inputs:texture:file", f"{Path(asset.path).name}: {exc.message}") from None
        w = self.world(prim)[:3, :3]
        dome = w / np.linalg.norm(w, axis=0)
        if prim.GetTypeName() == "DomeLight_1":
            pole = self.token(prim, "poleAxis", "scene", ("scene", "Y", "Z"))
            if pole == "Z" or (pole == "scene" and self.UsdGeom.GetStageUpAxis(self.stage) == "Z"):
                dome = dome @ np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])   # its pole turned from +Y to +Z
        pixels = dome_pixels(pixels * color.astype(np.float32), dome)
        try:
            self.environment = Environment(pixels, float(intensity), True, Path(file))
        except InputError as exc:
            raise self.error(prim, "inputs:texture:file", exc.message) from None

    _read_DomeLight_1 = _read_DomeLight

    @staticmethod
    def _texture(resolved: str) -> np.ndarray:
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

    # -- cameras -------------------------------------------------------------------------------
    def _read_Camera(self, prim):
        self.cameras.append(prim)

    def camera(self, resolution) -> Camera:
        if self.camera_path is not None:
            prim = self.stage.GetPrimAtPath(self.camera_path) if self.camera_path.startswith("/") else None
            if not prim or prim.GetTypeName() != "Camera":
                known = ", ".join(str(c.GetPath()) for c in self.cameras) or "none"
                raise InputError(f"no camera at {self.camera_path} (cameras on the stage: {known})", file=self.path,
                                 key="--camera")
        elif self.cameras:
            prim = self.cameras[0]
        else:
            return self.framing_camera(resolution)
        return self.usd_camera(prim, resolution)

    def usd_camera(self, prim, resolution) -> Camera:
        w = self.world(prim)
        focal = self.number(prim, "focalLength", 50.0)
        h_ap = self.number(prim, "horizontalAperture", 20.955)
        v_ap = self.number(prim, "verticalAperture", 15.2908)
        for key, v in (("focalLength", focal), ("horizontalAperture", h_ap), ("verticalAperture", v_ap)):
            if not v > 0.0:
                raise self.error(prim, key, f"must be > 0, got {v:g}")
        for key in ("horizontalApertureOffset", "verticalApertureOffset"):
            if self.number(prim, key, 0.0) != 0.0:
                self.report.add("lens shift", prim.GetPath(), "camera aperture offsets (lens shift) are not drawn")
        clip = self.value(prim, "clippingRange", (1.0, 1000000.0))
        near, far = (float(v) for v in clip)
        if not (0.0 < near < far) or not np.isfinite(far):
            raise self.error(prim, "clippingRange", f"must be 0 < near < far, got ({near:g}, {far:g})")
        projection = self.token(prim, "projection", "perspective", ("perspective", "orthographic"))
        units = float(np.linalg.norm(w[:3, 2]))
        eye = w[:3, 3]
        forward = -w[:3, 2] / units
        up = w[:3, 1]
        if resolution is None:
            resolution = (DEFAULT_RESOLUTION, max(1, round(DEFAULT_RESOLUTION * v_ap / h_ap)))
        fov_y = float(np.degrees(2.0 * np.arctan(0.5 * v_ap / focal)))
        view_height = 0.1 * v_ap * float(np.linalg.norm(w[:3, 1]))     # apertures are in tenths of a unit
        focus = self.number(prim, "focusDistance", 0.0)
        target = eye + forward * (focus * units if focus > 0.0 else units)
        try:
            return Camera(eye, target, up, projection, fov_y, view_height, near * units, far * units, resolution)
        except InputError as exc:
            raise InputError(exc.message, file=self.path, where=str(prim.GetPath()), key=exc.key) from None

    def framing_camera(self, resolution) -> Camera:
        """No camera on the stage: one framing every object from the front, above and right
        (the gallery's direction), 45 degrees high."""
        if not self.objects:
            center, radius = np.zeros(3), 1.0
        else:
            bounds = [o.bounds() for o in self.objects]
            lo = np.min([b[0] for b in bounds], axis=0)
            hi = np.max([b[1] for b in bounds], axis=0)
            center, radius = 0.5 * (lo + hi), max(0.5 * float(np.linalg.norm(hi - lo)), 1e-9)
        direction = np.array([0.35, 0.45, 1.0]) / np.linalg.norm([0.35, 0.45, 1.0])
        distance = 1.1 * radius / np.sin(np.radians(22.5))
        return Camera(center + distance * direction, center, np.array([0.0, 1.0, 0.0]), "perspective", 45.0, 2.0,
                      0.01 * distance, distance + 2.0 * radius, resolution or (DEFAULT_RESOLUTION, DEFAULT_RESOLUTION))

    def render_settings(self):
        """(width, height) of the stage's render settings (its metadata's, or the first), or None."""
        from pxr import UsdRender

        settings = UsdRender.Settings.GetStageRenderSettings(self.stage)
        if not settings:
            found = [p for p in self.stage.Traverse() if p.GetTypeName() == "RenderSettings"]
            settings = UsdRender.Settings(found[0]) if found else None
        if not settings:
            return None, None
        prim = settings.GetPrim()
        res = self.value(prim, "resolution", None)
        camera = None
        targets = settings.GetCameraRel().GetTargets()
        if targets:
            camera = str(targets[0])
        if res is None:
            return None, camera
        w, h = (int(v) for v in res)
        if w < 1 or h < 1:
            raise self.error(prim, "resolution", f"must be at least 1 x 1, got {w} x {h}")
        return (w, h), camera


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


def _tf_message(exc) -> str:
    """The messages of a ``Tf.ErrorException`` without USD's source locations."""
    import re

    text = str(exc)
    found = re.findall(r" : '(.*?)'\s*(?=\n\tError in|$)", text, flags=re.S)
    messages = []
    for m in found or [text.strip()]:
        m = " ".join(m.split())
        if m not in messages:
            messages.append(m)
    return "; ".join(messages)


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
        resolution, settings_camera = reader.render_settings()
        if reader.camera_path is None and settings_camera is not None:
            reader.camera_path = settings_camera
        cam = reader.camera(resolution)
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


__all__ = ["Stage", "dome_pixels", "read_stage", "roughness_from_shininess", "shininess_from_roughness"]
