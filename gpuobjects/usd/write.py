"""A :class:`~gpuobjects.scene.Scene` -> a USD stage (``gpuobjects export``, docs/usd.md).

Every kind USD has an implicit prim for is written as that prim with its
exact float64 transform (``xformOp:transform``, a ``matrix4d``), so reading
the stage back gives the same solid: sphere -> ``Sphere``, ellipsoid ->
``Sphere`` under its semi-axes, box and parallelepiped -> ``Cube`` under its
edges, cylinder -> ``Cylinder``, cone -> ``Cone`` (an apex) or
``Cylinder_1`` (truncated), capsule -> ``Capsule``, parallelogram ->
``Plane``, sphere set -> ``Points`` (centres relative to their anchor, the
anchor in the transform, as the GPU holds them), ellipsoid and cylinder sets
-> ``PointInstancer`` of a unit ``Sphere`` or ``Cylinder`` (a bond coloured by
halves as two half cylinders), molecule -> an ``Xform`` of its atoms' Points
and its bonds' instancer, mesh -> ``Mesh``. The kinds USD lacks (triangle,
tetrahedron, circle, conic, clipped quadrics, open cylinders and cones, torus,
implicit surfaces, CSG) are written as meshes: of each kind's mesh levels
(the subdivision family, coarse to fine) the first whose geometric error,
seen at the object's nearest point from the scene's camera, is within
``target_px`` pixels. Materials become ``UsdPreviewSurface`` (specular
workflow), lights ``UsdLux`` lights, the camera a ``Camera`` with the render
settings' resolution. The stage is written to a temporary name and renamed
(:func:`gpuobjects.outputs.atomic_path`): a failed export leaves nothing.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..fields import MAX_MAGNITUDE
from ..outputs import atomic_path
from ..primitives.axial import frame_along
from .looks import roughness_from_shininess

DEFAULT_TARGET_PX = 0.5


def _matrix(linear, offset):
    """A Gf.Matrix4d (row vectors) of ``world = linear @ local + offset``."""
    from pxr import Gf

    m = np.eye(4)
    m[:3, :3] = linear
    m[:3, 3] = offset
    return Gf.Matrix4d(*m.T.reshape(-1).tolist())


def _set_transform(xformable, linear, offset, key=None):
    """The prim's one transform op, ``world = linear @ local + offset``. Refused (``key``: the
    scene's key it comes from) where an entry is not finite or beyond +-MAX_MAGNITUDE, which the
    stage's own reader refuses (gpuobjects/usd/read.py): an ellipsoid's axes formed from a quadric
    whose coefficient is 1e-300 overflow, and were written as inf."""
    m = np.concatenate([np.asarray(linear, dtype=np.float64).reshape(-1), np.asarray(offset, dtype=np.float64)])
    with np.errstate(invalid="ignore"):
        bad = m[~(np.abs(m) <= MAX_MAGNITUDE)]
    if bad.size:
        what = "values that are not finite" if not np.all(np.isfinite(bad)) else f"{bad[0]:.3g}"
        raise InputError(f"cannot be written to USD: its transform would hold {what}, where a stage's reader "
                         f"takes finite values within +-{MAX_MAGNITUDE:g} (the GPU holds float32)", key=key)
    xformable.ClearXformOpOrder()
    xformable.AddTransformOp().Set(_matrix(linear, offset))


def z_to(d) -> np.ndarray:
    """(N, 4) unit quaternions [x, y, z, w] turning +z onto the unit vectors ``d`` (N, 3): the
    half-way form (-d_y, d_x, 0, 1 + d_z), its w formed as (d_x^2 + d_y^2) / (1 - d_z) where
    d_z < 0 so that it keeps its digits near -z, and a half turn about x at -z itself."""
    d = np.asarray(d, dtype=np.float64).reshape(-1, 3)
    sxy = d[:, 0] ** 2 + d[:, 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(d[:, 2] >= 0.0, 1.0 + d[:, 2], sxy / (1.0 - d[:, 2]))
    q = np.stack([-d[:, 1], d[:, 0], np.zeros(len(d)), w], axis=1)
    norm = np.linalg.norm(q, axis=1)
    flip = norm < 1e-300
    q[flip] = [1.0, 0.0, 0.0, 0.0]
    norm[flip] = 1.0
    return q / norm[:, None]


def pixel_size(camera, obj) -> float:
    """World size of a pixel at the nearest point of ``obj``'s bounds in front of the camera."""
    if camera.orthographic:
        return camera.view_height / camera.height
    lo, hi = obj.bounds()
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    depth = (corners - camera.eye) @ camera.forward
    inside = np.all((camera.eye >= lo) & (camera.eye <= hi))
    nearest = camera.near if inside else max(float(depth.min()), camera.near)
    return 2.0 * nearest * np.tan(np.radians(camera.fov_y) / 2.0) / camera.height


def cheapest_level(obj, camera, target_px: float):
    """(name, trimesh, error in pixels) of ``obj``'s coarsest mesh level within ``target_px`` at
    ``camera`` (its finest, and its error, where none is)."""
    from ..primitives.meshing import geometric_error

    px = pixel_size(camera, obj)
    levels = obj.mesh_levels()
    err = np.inf
    for name, mesh in levels:
        err = geometric_error(obj, mesh, samples=4000)[0] / px
        if err <= target_px:
            return name, mesh, err
    return levels[-1][0], levels[-1][1], err


class _Writer:
    def __init__(self, scene, out: Path, target_px: float):
        from pxr import Sdf, Usd, UsdGeom

        self.scene = scene
        self.out = out
        self.target_px = target_px
        self.layer = Sdf.Layer.CreateAnonymous(".usda")
        self.stage = Usd.Stage.Open(self.layer)
        UsdGeom.SetStageUpAxis(self.stage, UsdGeom.Tokens.y)
        UsdGeom.SetStageMetersPerUnit(self.stage, 1.0)
        world = UsdGeom.Xform.Define(self.stage, "/World")
        self.stage.SetDefaultPrim(world.GetPrim())
        self.names: set[str] = set()
        self.materials: dict = {}
        self.notes: list[str] = []

    def name(self, parent: str, wanted: str) -> str:
        from pxr import Tf

        base = Tf.MakeValidIdentifier(wanted.strip("/").split("/")[-1] or "prim")
        name, k = base, 1
        while f"{parent}/{name}" in self.names:
            k += 1
            name = f"{base}_{k}"
        self.names.add(f"{parent}/{name}")
        return f"{parent}/{name}"

    # -- materials ----------------------------------------------------------------------
    def material(self, material):
        from pxr import Gf, Sdf, UsdGeom, UsdShade

        if material in self.materials:
            return self.materials[material]
        if not self.stage.GetPrimAtPath("/World/Looks"):
            UsdGeom.Scope.Define(self.stage, "/World/Looks")
        path = self.name("/World/Looks", material.name or "material")
        mat = UsdShade.Material.Define(self.stage, path)
        shader = UsdShade.Shader.Define(self.stage, f"{path}/Surface")
        shader.CreateIdAttr("UsdPreviewSurface")
        shader.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*material.color))
        shader.CreateInput("useSpecularWorkflow", Sdf.ValueTypeNames.Int).Set(1)
        shader.CreateInput("specularColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*(material.specular,) * 3))
        shader.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(roughness_from_shininess(material.shininess))
        shader.CreateInput("metallic", Sdf.ValueTypeNames.Float).Set(material.reflect)
        shader.CreateInput("opacity", Sdf.ValueTypeNames.Float).Set(1.0 - material.refract)
        shader.CreateInput("ior", Sdf.ValueTypeNames.Float).Set(material.ior)
        mat.CreateSurfaceOutput().ConnectToSource(shader.ConnectableAPI(), "surface")
        self.materials[material] = mat
        return mat

    def bind(self, prim, material) -> None:
        from pxr import UsdShade

        UsdShade.MaterialBindingAPI.Apply(prim).Bind(self.material(material))

    # -- objects ----------------------------------------------------------------------------
    def objects(self) -> None:
        for i, obj in enumerate(self.scene.objects):
            path = self.name("/World", obj.name or f"{obj.TYPE}_{i}")
            try:
                prim = self.object(obj, path)
                if prim is not None:
                    self.bind(prim.GetPrim(), obj.material)
                else:
                    self.tessellated(obj, path)
            except InputError as exc:
                raise exc.located(file=self.scene.path, where=f"object[{i}] ({obj.TYPE})") from None

    def object(self, obj, path):
        """The implicit prim (or Points, Mesh) for ``obj``, or None where USD has none."""
        from pxr import UsdGeom

        kind = obj.TYPE
        s = self.stage
        if kind == "sphere":
            g = UsdGeom.Sphere.Define(s, path)
            g.CreateRadiusAttr(obj.radius)
            _set_transform(g, np.eye(3), obj.center)
        elif kind == "quadric" and obj.is_ellipsoid:
            center, axes = obj.ellipsoid
            g = UsdGeom.Sphere.Define(s, path)
            g.CreateRadiusAttr(1.0)
            _set_transform(g, axes, center, key="matrix")
        elif kind == "box":
            g = UsdGeom.Cube.Define(s, path)
            g.CreateSizeAttr(2.0)
            _set_transform(g, obj.rotation * obj.half_extents, obj.center)
        elif kind == "parallelepiped":
            g = UsdGeom.Cube.Define(s, path)
            g.CreateSizeAttr(1.0)
            _set_transform(g, obj.edges.T, obj.center)
        elif kind in ("cylinder", "cone", "capsule"):
            if kind != "capsule" and not obj.capped:
                return None
            g = self.axial(obj, path)
        elif kind == "parallelogram":
            g = UsdGeom.Plane.Define(s, path)
            g.CreateAxisAttr("Z")
            g.CreateWidthAttr(1.0)
            g.CreateLengthAttr(1.0)
            g.CreateDoubleSidedAttr(True)
            normal = np.cross(obj.edge1, obj.edge2)
            normal /= np.linalg.norm(normal)
            _set_transform(g, np.stack([obj.edge1, obj.edge2, normal], axis=1), obj.corner + 0.5 * (obj.edge1 + obj.edge2))
        elif kind == "spheres":
            g = UsdGeom.Points.Define(s, path)
            g.CreatePointsAttr((obj.centers - obj.anchor).astype(np.float32))
            g.CreateWidthsAttr((2.0 * obj.radii).astype(np.float32))
            g.SetWidthsInterpolation(UsdGeom.Tokens.vertex)
            if obj.colors is not None:
                g.CreateDisplayColorPrimvar(UsdGeom.Tokens.vertex).Set(obj.colors.astype(np.float32))
            _set_transform(g, np.eye(3), obj.anchor)
        elif kind == "ellipsoids":
            g = self.instancer(path, "Sphere", obj.centers, obj.rotations, obj.axes, obj.colors)
        elif kind == "cylinders":
            g = self.cylinders(obj, path)
        elif kind == "molecule":
            g = UsdGeom.Xform.Define(s, path)       # its atoms and bonds below, the material bound here
            self.object(obj.atoms, f"{path}/atoms")
            if obj.sticks is not None:
                self.object(obj.sticks, f"{path}/bonds")
        elif kind == "mesh":
            g = self.mesh(obj.vertices - obj.anchor, obj.faces, obj.normals,
                          obj.world_from_object[:3, :3], obj.world_from_object[:3, :3] @ obj.anchor
                          + obj.world_from_object[:3, 3], path, obj.double_sided)
        else:
            return None
        return g

    def instancer(self, path, prototype, centers, rotations, scales, colors, capped=True):
        """A ``PointInstancer`` of one unit ``prototype`` (``Sphere`` of radius 1, or ``Cylinder``
        of radius 1 and height 1 along z), each instance at ``centers`` turned by ``rotations``
        ([x, y, z, w]) and scaled by ``scales``: positions relative to the set's anchor (in the
        instancer's transform) as the GPU holds them, float orientations (``orientationsf``)
        and per-instance ``displayColor``."""
        from pxr import Sdf, UsdGeom, Vt

        g = UsdGeom.PointInstancer.Define(self.stage, path)
        anchor = 0.5 * (centers.min(axis=0) + centers.max(axis=0))
        proto_path = f"{path}/prototypes/{prototype.lower()}"
        UsdGeom.Scope.Define(self.stage, f"{path}/prototypes")
        if prototype == "Sphere":
            UsdGeom.Sphere.Define(self.stage, proto_path).CreateRadiusAttr(1.0)
        else:
            cyl = UsdGeom.Cylinder.Define(self.stage, proto_path)
            cyl.CreateRadiusAttr(1.0)
            cyl.CreateHeightAttr(1.0)
            cyl.CreateAxisAttr("Z")
            if not capped:                  # USD's cylinder is closed; this reader opens it again
                cyl.GetPrim().CreateAttribute("gpuobjects:capped", Sdf.ValueTypeNames.Bool).Set(False)
        g.CreatePrototypesRel().SetTargets([proto_path])
        n = len(centers)
        g.CreateProtoIndicesAttr(Vt.IntArray.FromNumpy(np.zeros(n, dtype=np.int32)))
        g.CreatePositionsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(centers - anchor, dtype=np.float32)))
        g.CreateOrientationsfAttr(Vt.QuatfArray.FromNumpy(np.ascontiguousarray(rotations, dtype=np.float32)))
        g.CreateScalesAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(scales, dtype=np.float32)))
        if colors is not None:
            pv = UsdGeom.PrimvarsAPI(g).CreatePrimvar("displayColor", Sdf.ValueTypeNames.Color3fArray, UsdGeom.Tokens.vertex)
            pv.Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(colors, dtype=np.float32)))
        _set_transform(g, np.eye(3), anchor)
        return g

    def cylinders(self, obj, path):
        """A cylinder set as a point instancer of the unit cylinder; bonds coloured by halves
        (``colors`` (N, 2, 3)) are written as two half cylinders each, so any USD reader
        draws both colours where they are."""
        starts, ends, radii, colors = obj.starts, obj.ends, obj.radii, obj.colors
        if colors is not None and colors.ndim == 3:
            mids = 0.5 * (starts + ends)
            starts, ends = np.concatenate([starts, mids]), np.concatenate([mids, ends])
            radii, colors = np.concatenate([radii, radii]), np.concatenate([colors[:, 0], colors[:, 1]])
        axis = ends - starts
        length = np.linalg.norm(axis, axis=1)
        scales = np.stack([radii, radii, length], axis=1)
        return self.instancer(path, "Cylinder", 0.5 * (starts + ends), z_to(axis / length[:, None]), scales,
                              colors, capped=obj.capped)

    def axial(self, obj, path):
        """Cylinder, cone or capsule: the canonical prim along z, turned onto start -> end."""
        from pxr import UsdGeom

        s = self.stage
        start, end = obj.start, obj.end
        if obj.TYPE == "cone" and obj.end_radius == 0.0:
            g = UsdGeom.Cone.Define(s, path)                # apex towards +axis: at end
            g.CreateRadiusAttr(obj.start_radius)
        elif obj.TYPE == "cone" and obj.start_radius == 0.0:
            g = UsdGeom.Cone.Define(s, path)
            g.CreateRadiusAttr(obj.end_radius)
            start, end = end, start
        elif obj.TYPE == "cone":
            g = UsdGeom.Cylinder_1.Define(s, path)
            g.CreateRadiusBottomAttr(obj.start_radius)
            g.CreateRadiusTopAttr(obj.end_radius)
        elif obj.TYPE == "cylinder":
            g = UsdGeom.Cylinder.Define(s, path)
            g.CreateRadiusAttr(obj.radius)
        else:
            g = UsdGeom.Capsule.Define(s, path)
            g.CreateRadiusAttr(obj.radius)
        g.CreateAxisAttr("Z")
        g.CreateHeightAttr(float(np.linalg.norm(end - start)))
        _set_transform(g, frame_along(start, end), 0.5 * (start + end))
        return g

    def mesh(self, vertices, faces, normals, linear, offset, path, double_sided=True):
        from pxr import UsdGeom, Vt

        g = UsdGeom.Mesh.Define(self.stage, path)
        g.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
        g.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(vertices, dtype=np.float32)))
        g.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(faces), 3, dtype=np.int32)))
        g.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(np.ascontiguousarray(faces, dtype=np.int32).reshape(-1)))
        g.CreateNormalsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(normals, dtype=np.float32)))
        g.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
        g.CreateDoubleSidedAttr(bool(double_sided))
        lo, hi = np.min(vertices, axis=0), np.max(vertices, axis=0)
        g.CreateExtentAttr([tuple(map(float, lo)), tuple(map(float, hi))])
        _set_transform(g, linear, offset)
        return g

    def tessellated(self, obj, path) -> None:
        from ..primitives import Mesh

        if not obj.MESH_LEVELS:
            raise InputError(f"{path}: a {obj.TYPE} has no mesh levels to write it as")
        name, level, err = cheapest_level(obj, self.scene.camera, self.target_px)
        if len(level.faces) == 0:
            self.notes.append(f"{path} ({obj.TYPE}): its solid is empty (its shapes do not meet, or too thinly for "
                              f"its finest mesh level, {name}); nothing written for it")
            return
        if err > self.target_px:
            self.notes.append(f"{path} ({obj.TYPE}): its finest level ({name}, {len(level.faces):,} triangles) is "
                              f"{err:.2g} px from the surface, over the {self.target_px:g} px asked")
        mesh = Mesh.from_level(level, obj.surface_material)
        anchor = mesh.anchor
        g = self.mesh(mesh.vertices - anchor, mesh.faces, mesh.normals, np.eye(3), anchor, path)
        self.bind(g.GetPrim(), obj.surface_material)
        g.GetPrim().SetCustomDataByKey("gpuobjects:tessellated", f"{obj.TYPE}, {name}, "
                                       f"{len(level.faces)} triangles, {err:.3g} px")

    # -- lights, environment, camera -------------------------------------------------------------
    def lights(self) -> None:
        from pxr import Gf, UsdGeom, UsdLux

        UsdGeom.Scope.Define(self.stage, "/World/Lights")
        for i, light in enumerate(self.scene.lights):
            color = Gf.Vec3f(*light.color)
            if light.type == "directional":
                g = UsdLux.DistantLight.Define(self.stage, self.name("/World/Lights", f"distant_{i}"))
                z = -np.asarray(light.vector, dtype=np.float64)
                _set_transform(g, frame_along(np.zeros(3), z), np.zeros(3))
            elif light.type == "point":
                g = UsdLux.SphereLight.Define(self.stage, self.name("/World/Lights", f"point_{i}"))
                g.CreateRadiusAttr(0.0)
                g.CreateTreatAsPointAttr(True)
                _set_transform(g, np.eye(3), np.asarray(light.vector))
            else:
                g = UsdLux.DomeLight.Define(self.stage, self.name("/World/Lights", f"ambient_{i}"))
            g.CreateIntensityAttr(light.intensity)
            g.CreateColorAttr(color)
        env = self.scene.environment
        if env is not None:
            if env.path is None or not Path(env.path).is_file():
                where = "made in code" if env.path is None else f"inside a package ({env.path})"
                raise InputError(f"the environment image is {where}, not a file a stage can name", file=self.out)
            g = UsdLux.DomeLight.Define(self.stage, self.name("/World/Lights", "environment"))
            rel = os.path.relpath(Path(env.path).resolve(), self.out.resolve().parent)
            g.CreateTextureFileAttr(f"./{rel}" if not rel.startswith("..") else rel)
            g.CreateTextureFormatAttr(UsdLux.Tokens.latlong)
            g.CreateIntensityAttr(env.intensity)
            # USD's latlong centre is +Z, ours -Z: a half turn about +Y keeps every direction's radiance
            _set_transform(g, np.diag([-1.0, 1.0, -1.0]), np.zeros(3))

    def camera(self) -> None:
        from pxr import Gf, UsdGeom, UsdRender

        cam = self.scene.camera
        g = UsdGeom.Camera.Define(self.stage, "/World/Camera")
        w = cam.world_from_view()
        _set_transform(g, w[:3, :3], w[:3, 3])
        g.CreateProjectionAttr(UsdGeom.Tokens.orthographic if cam.orthographic else UsdGeom.Tokens.perspective)
        if cam.orthographic:
            v_ap = 10.0 * cam.view_height                   # apertures are in tenths of a unit
            view = ("height", cam.view_height, "world units")
            g.CreateFocalLengthAttr(50.0)
        else:
            focal = 50.0
            v_ap = 2.0 * focal * np.tan(np.radians(cam.fov_y) / 2.0)
            view = ("fov_y", cam.fov_y, "degrees")
            g.CreateFocalLengthAttr(focal)
        for attr, value in (("verticalAperture", v_ap), ("horizontalAperture", v_ap * cam.aspect)):
            self.float32(value, *view, attr)
        self.float32(cam.near, "near", cam.near, "", "clippingRange")
        self.float32(cam.far, "far", cam.far, "", "clippingRange")
        g.CreateVerticalApertureAttr(float(v_ap))
        g.CreateHorizontalApertureAttr(float(v_ap * cam.aspect))
        g.CreateClippingRangeAttr(Gf.Vec2f(cam.near, cam.far))
        focus = float(np.linalg.norm(cam.target - cam.eye))
        if np.float32(focus) >= np.finfo(np.float32).tiny:     # optional: left out where float32 loses it
            g.CreateFocusDistanceAttr(focus)
        settings = UsdRender.Settings.Define(self.stage, "/Render/Settings")
        settings.CreateResolutionAttr(Gf.Vec2i(cam.width, cam.height))
        settings.CreateCameraRel().SetTargets([g.GetPath()])
        self.stage.SetMetadata("renderSettingsPrimPath", "/Render/Settings")

    def float32(self, value: float, key: str, given: float, unit: str, attr: str) -> None:
        """Refuse a camera whose ``attr`` (``value``, from the scene's ``key``) a float32 of USD's
        cannot hold: zero or infinite once rounded, which the stage's reader would refuse."""
        tiny, big = np.finfo(np.float32).tiny, np.finfo(np.float32).max
        if not tiny <= abs(value) <= big:
            would = f" (it would be {value:.3g})" if value != given else ""
            raise InputError(f"{given:g}{' ' + unit if unit else ''} cannot be written to USD, whose camera holds "
                             f"its {attr} as a float32, {tiny:.2g} to {big:.2g}{would}",
                             file=self.scene.path, where="camera", key=key)

    def save(self) -> None:
        from pxr import Gf

        data = {"background": Gf.Vec3d(*map(float, self.scene.background))}
        if self.scene.environment is not None:
            data["environment_background"] = bool(self.scene.environment.background)
        self.layer.customLayerData = {"gpuobjects": data}
        with atomic_path(self.out) as tmp:
            if not self.layer.Export(str(tmp)):
                raise InputError("USD could not write the stage", file=self.out)


def export_scene(scene, out, target_px: float = DEFAULT_TARGET_PX) -> list[str]:
    """Write ``scene`` to the USD stage ``out`` (``.usda``, ``.usdc`` or ``.usd``); returns
    notes on the kinds whose finest mesh level missed ``target_px`` (see the module)."""
    out = Path(out)
    if out.suffix.lower() not in (".usda", ".usdc", ".usd"):
        raise InputError(f"unsupported stage type '{out.suffix}' (use .usda, .usdc or .usd)", file=out)
    if not out.parent.resolve().is_dir():
        raise InputError(f"parent folder does not exist: {out.parent.resolve()}", file=out)
    if out.is_dir():
        raise InputError("is a directory", file=out)
    if not (np.isfinite(target_px) and target_px > 0.0):
        raise InputError(f"must be > 0 pixels, got {target_px:g}", key="--target-error")
    writer = _Writer(scene, out, target_px)
    writer.objects()
    writer.lights()
    writer.camera()
    writer.save()
    return writer.notes


__all__ = ["DEFAULT_TARGET_PX", "cheapest_level", "export_scene", "pixel_size"]
