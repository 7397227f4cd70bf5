"""A stage's meshes and sphere sets (docs/usd.md, "Meshes", "Points and point instancers"),
for the reader of :mod:`gpuobjects.usd.read`: ``mesh``, ``points`` and ``instancer`` each read
one prim into ``reader.objects``."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import InputError
from ..primitives import CylinderSet, EllipsoidSet, Mesh, SphereSet
from . import shapes
from .looks import display_colors, material

# -- meshes ----------------------------------------------------------------------------


def mesh(reader, prim):
    """A ``Mesh`` prim: one :class:`Mesh` per materialBind subset and one for the other faces."""
    name = str(prim.GetPath())
    points = reader.array(prim, "points", 3)
    counts = reader.array(prim, "faceVertexCounts", dtype=np.int64)
    indices = reader.array(prim, "faceVertexIndices", dtype=np.int64)
    if points is None or counts is None or indices is None or len(counts) == 0:
        reader.report.add("empty mesh", prim.GetPath(), "skipped meshes without points or faces")
        return
    if np.any(counts < 3):
        raise reader.error(prim, "faceVertexCounts", f"face {int(np.argmax(counts < 3))} has fewer than 3 vertices")
    if counts.sum() != len(indices):
        raise reader.error(prim, "faceVertexIndices", f"holds {len(indices)} indices, faceVertexCounts add up to "
                         f"{int(counts.sum())}")
    if len(indices) and (indices.min() < 0 or indices.max() >= len(points)):
        raise reader.error(prim, "faceVertexIndices", f"indexes points beyond the {len(points)} there are")
    scheme = str(reader.value(prim, "subdivisionScheme", "catmullClark"))
    if scheme != "none":
        reader.report.add("subdivision", prim.GetPath(), f"subdivision surfaces ({scheme}) are drawn as their base "
                        "mesh")
    left = reader.token(prim, "orientation", "rightHanded", ("rightHanded", "leftHanded")) == "leftHanded"
    double_sided = bool(reader.value(prim, "doubleSided", False))
    holes = reader.array(prim, "holeIndices", dtype=np.int64, default=np.zeros(0, dtype=np.int64))
    # fan triangulation of each face (Hydra's): corner k of face f -> (start, start + k, start + k + 1)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    face_of = np.repeat(np.arange(len(counts)), counts - 2)
    k = np.arange(len(face_of)) - np.repeat(np.cumsum(counts - 2) - (counts - 2), counts - 2)
    corners = np.stack([starts[face_of], starts[face_of] + k + 1, starts[face_of] + k + 2], axis=1)
    if left:
        corners = corners[:, ::-1]
    keep = ~np.isin(face_of, holes)
    normals, interp = _normals(reader, prim, len(points), len(counts), len(indices))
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
    world = reader.world(prim)
    groups = _subsets(reader, prim, len(counts), face_of)
    for label, faces, look in groups:
        sel = keep & faces
        if not sel.any():
            continue
        try:
            reader.objects.append(Mesh(vertices, tri[sel], vnormals, world, look, name + label, double_sided))
        except InputError as exc:
            raise exc.located(file=reader.path, where=name) from None


def _normals(reader, prim, n_points, n_faces, n_corners):
    from pxr import UsdGeom

    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("normals")
    if pv and pv.HasAuthoredValue():
        value, interp, key = pv.ComputeFlattened(reader.time), pv.GetInterpolation(), "primvars:normals"
    else:
        attr = prim.GetAttribute("normals")
        if not attr or not attr.HasAuthoredValue():
            return None, None
        value, interp, key = attr.Get(reader.time), UsdGeom.Mesh(prim).GetNormalsInterpolation(), "normals"
    n = np.asarray(value, dtype=np.float64).reshape(-1, 3)
    want = {"vertex": n_points, "varying": n_points, "faceVarying": n_corners, "uniform": n_faces}
    if interp not in want:
        reader.report.add("normals", prim.GetPath(), f"{interp} normals are not drawn (computed instead)")
        return None, None
    if len(n) != want[interp] or not np.all(np.isfinite(n)):
        raise reader.error(prim, key, f"{interp} normals: expected {want[interp]} finite normals, got {len(n)}")
    return n, interp


def _subsets(reader, prim, n_faces, face_of):
    """(name suffix, triangle mask, material) per materialBind subset, then the rest."""
    from pxr import UsdGeom

    own = material(reader, prim)
    subsets = UsdGeom.Subset.GetGeomSubsets(UsdGeom.Imageable(prim), UsdGeom.Tokens.face, "materialBind")
    taken = np.zeros(n_faces, dtype=bool)
    out = []
    for subset in subsets:
        faces = np.asarray(subset.GetIndicesAttr().Get(reader.time) or [], dtype=np.int64)
        if len(faces) and (faces.min() < 0 or faces.max() >= n_faces):
            raise reader.error(subset.GetPrim(), "indices", f"indexes faces beyond the {n_faces} there are")
        mask = np.zeros(n_faces, dtype=bool)
        mask[faces] = True
        mask &= ~taken
        taken |= mask
        out.append((f":{subset.GetPrim().GetName()}", mask[face_of], material(reader, subset.GetPrim())))
    out.append(("", ~taken[face_of], own))
    return out

# -- sphere sets ----------------------------------------------------------------------


def _radius_scale(reader, prim, linear) -> float:
    at = shapes.Placement(np.block([[linear, np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]]))
    s = at.scale
    if s is None:
        reader.report.add("ellipsoidal points", prim.GetPath(), "points under a non-uniform scale are drawn as "
                        "spheres (radii scaled by the cube root of the determinant)")
        s = float(abs(np.linalg.det(linear)) ** (1.0 / 3.0))
    return s


def points(reader, prim):
    """A ``Points`` prim: one :class:`SphereSet`, ``widths`` its diameters."""
    name = str(prim.GetPath())
    points = reader.array(prim, "points", 3)
    if points is None or len(points) == 0:
        reader.report.add("empty points", prim.GetPath(), "skipped Points without points")
        return
    widths = _widths(reader, prim, len(points))
    world = reader.world(prim)
    centers = points @ world[:3, :3].T + world[:3, 3]
    radii = 0.5 * widths * _radius_scale(reader, prim, world[:3, :3])
    try:
        per = _per_sphere(display_colors(reader, prim, per_item=True), len(centers))
        reader.objects.append(SphereSet(centers, radii, material(reader, prim, per_item=per is not None), name,
                                        colors=per))
    except InputError as exc:
        raise exc.located(file=reader.path, where=name) from None


def _per_sphere(colors, n):
    """A Points prim's displayColor as the set's per-sphere colours (clipped to [0, 1]: the
    set stores sRGB8) where it holds one per point, else None (the material has its first)."""
    if colors is None or len(colors) != n or n < 2:
        return None
    return np.clip(colors, 0.0, 1.0)


def _widths(reader, prim, n):
    from pxr import UsdGeom

    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("widths")
    if pv and pv.HasAuthoredValue():
        w, key = np.asarray(pv.ComputeFlattened(reader.time), dtype=np.float64), "primvars:widths"
    else:
        w, key = reader.array(prim, "widths"), "widths"
    if w is None or len(w) == 0:
        reader.report.add("widths", prim.GetPath(), "Points without widths are drawn 1 unit wide")
        w = np.ones(1)
    if len(w) not in (1, n):
        raise reader.error(prim, key, f"holds {len(w)} widths for {n} points (one, or one per point)")
    if not np.all(np.isfinite(w)) or np.any(w <= 0.0):
        raise reader.error(prim, key, "widths (diameters) must be finite and > 0")
    return np.broadcast_to(w, (n,)).astype(np.float64)


def instancer(reader, prim):
    """A ``PointInstancer``: per prototype, one set over that prototype's visible instances:
    a :class:`SphereSet` for each ``Sphere`` in it (an :class:`EllipsoidSet` where the
    instances scale it unevenly), a :class:`CylinderSet` for each ``Cylinder``."""
    from pxr import UsdGeom

    name = str(prim.GetPath())
    inst = UsdGeom.PointInstancer(prim)
    targets = inst.GetPrototypesRel().GetTargets()
    indices = reader.array(prim, "protoIndices", dtype=np.int64)
    if indices is None or len(indices) == 0 or not targets:
        reader.report.add("empty instancer", prim.GetPath(), "skipped PointInstancers without instances")
        return
    if indices.min() < 0 or indices.max() >= len(targets):
        raise reader.error(prim, "protoIndices", f"indexes prototypes beyond the {len(targets)} there are")
    xforms = inst.ComputeInstanceTransformsAtTime(reader.time, reader.time)
    if xforms is None or len(xforms) != len(indices):
        raise reader.error(prim, "positions", "the instances' positions, orientations and scales do not match "
                         "protoIndices")
    mats = np.asarray(xforms, dtype=np.float64).reshape(-1, 4, 4).transpose(0, 2, 1)   # column vectors
    visible = np.ones(len(indices), dtype=bool)
    ids = reader.array(prim, "ids", dtype=np.int64)
    hidden = reader.array(prim, "invisibleIds", dtype=np.int64)
    if hidden is not None and len(hidden):
        visible &= ~np.isin(ids if ids is not None else np.arange(len(indices)), hidden)
    world = reader.world(prim)
    colors = display_colors(reader, prim, per_item=True)
    # the instances' turns hold the digits of their quaternions: half (``orientations``) or
    # float (``orientationsf``); a sphere counts as round, a cylinder as circular, within them
    halves = inst.GetOrientationsAttr().HasAuthoredValue() and not inst.GetOrientationsfAttr().HasAuthoredValue()
    rtol = HALF_RTOL if halves else FLOAT_RTOL
    for p, target in enumerate(targets):
        proto = reader.stage.GetPrimAtPath(target)
        if not proto:
            raise reader.error(prim, "prototypes", f"targets {target}, which is not on the stage")
        drawn = [q for q in reader.Usd.PrimRange(proto) if q.GetTypeName() in INSTANCED]
        others = [q for q in reader.Usd.PrimRange(proto) if q.IsA(UsdGeom.Gprim) and q.GetTypeName() not in INSTANCED]
        if others:
            reader.report.add("prototypes", others[0].GetPath(), "point instancer prototypes other than spheres and "
                            "cylinders are not drawn")
        sel = visible & (indices == p)
        if not sel.any():
            continue
        for shape in drawn:
            # the shape's transform below the prototype's root (whose own is in each instance's)
            rel = np.array(reader.xforms.ComputeRelativeTransform(shape, proto)[0], dtype=np.float64).T \
                if shape != proto else np.eye(4)
            full = world @ mats[sel] @ rel
            look = material(reader, shape)
            per = None
            if colors is not None and len(colors) == len(indices) and len(colors) > 1:
                per = np.clip(colors[sel], 0.0, 1.0)            # one colour per instance
            elif colors is not None:
                look = replace(look, name=f"{name} displayColor", color=tuple(map(float, colors[0])))
            try:
                reader.objects.append(INSTANCED[shape.GetTypeName()](reader, prim, shape, full, look,
                                                                     f"{name}:{shape.GetName()}", per, rtol))
            except InputError as exc:
                raise exc.located(file=reader.path, where=name) from None


def _instanced_spheres(reader, prim, sphere, full, look, name, per, rtol):
    r = reader.number(sphere, "radius", 1.0)
    if not r > 0.0:
        raise reader.error(sphere, "radius", f"must be > 0, got {r:g}")
    linear = full[:, :3, :3]
    if _similar(linear, rtol).all():
        return SphereSet(full[:, :3, 3], r * np.sqrt(np.einsum("nji,nji->n", linear, linear) / 3.0), look, name,
                         colors=per)
    # scaled unevenly: each instance an ellipsoid. M = U diag(s) V^T maps the unit sphere
    # onto U diag(s) (the unit sphere again under V^T): semi-axes s along U's columns, U made
    # a rotation by turning one column round where it is a mirror (the solid is symmetric)
    u, axes, _ = np.linalg.svd(linear)
    u[np.linalg.det(u) < 0.0, :, 2] *= -1.0
    if not np.all(axes[:, 2] > 0.0):
        raise reader.error(prim, "scales", "an instance's scales flatten its sphere to nothing")
    return EllipsoidSet(full[:, :3, 3], r * axes, Rotation.from_matrix(u).as_quat(), look, name, colors=per)


def _instanced_cylinders(reader, prim, cylinder, full, look, name, per, rtol):
    r = reader.number(cylinder, "radius", 1.0)
    h = reader.number(cylinder, "height", 2.0)
    if not (r > 0.0 and h > 0.0):
        raise reader.error(cylinder, "radius" if not r > 0.0 else "height", "must be > 0")
    axis = reader.token(cylinder, "axis", "Z", ("X", "Y", "Z"))
    k = "XYZ".index(axis)
    linear = full[:, :3, :3]
    along = linear[:, :, k] * (0.5 * h)
    across = np.delete(linear, k, axis=2)               # the two columns across the axis
    lengths = np.linalg.norm(across, axis=1)
    cos = np.einsum("ni,ni->n", across[:, :, 0], across[:, :, 1]) / (lengths[:, 0] * lengths[:, 1])
    side = np.einsum("nij,ni->nj", across, along / np.linalg.norm(along, axis=1, keepdims=True))
    round_ = (np.abs(lengths[:, 0] - lengths[:, 1]) <= rtol * lengths.max(axis=1)) & (np.abs(cos) <= rtol) & \
        (np.abs(side).max(axis=1) <= rtol * lengths.max(axis=1))
    if not round_.all():
        reader.report.add("elliptic cylinders", prim.GetPath(), "cylinders scaled unevenly across their axis or "
                        "sheared are drawn round (radius scaled by the root of the cross-section's area)")
    scale = np.sqrt(np.abs(np.linalg.norm(np.cross(across[:, :, 0], across[:, :, 1]), axis=1)))
    attr = cylinder.GetAttribute("gpuobjects:capped")
    capped = bool(attr.Get()) if attr and attr.HasAuthoredValue() else True
    mid = full[:, :3, 3]
    return CylinderSet(mid - along, mid + along, r * scale, capped, look, name, colors=per)


INSTANCED = {"Sphere": _instanced_spheres, "Cylinder": _instanced_cylinders}
"""The prototype prims a point instancer's instances are drawn as sets of."""

FLOAT_RTOL = 1e-6
"""Scales equal within this (relative) are equal under float quaternions (~1e-7 off unit)."""
HALF_RTOL = 4e-3
"""... and under half quaternions (``orientations``: 11 bits, ~1e-3 off unit)."""


def _similar(linear, rtol=shapes.SIMILARITY_RTOL) -> np.ndarray:
    """Which (N, 3, 3) linear maps are a rotation times one scale, within ``rtol``."""
    g = np.einsum("nji,njk->nik", linear, linear)
    s2 = np.einsum("nii->n", g) / 3.0
    off = np.abs(g - s2[:, None, None] * np.eye(3)).max(axis=(1, 2))
    return off <= rtol * s2


def _radius_scales(reader, prim, linear):
    similar = _similar(linear)
    s2 = np.einsum("nji,nji->n", linear, linear) / 3.0
    if not similar.all():
        reader.report.add("ellipsoidal points", prim.GetPath(), "points under a non-uniform scale are drawn as "
                        "spheres (radii scaled by the cube root of the determinant)")
    return np.where(similar, np.sqrt(s2), np.abs(np.linalg.det(linear)) ** (1.0 / 3.0))


__all__ = ["instancer", "mesh", "points"]
