"""A stage's meshes and sphere sets (docs/usd.md, "Meshes", "Points and point instancers"),
for the reader of :mod:`gpuobjects.usd.read`: ``mesh``, ``points`` and ``instancer`` each read
one prim into ``reader.objects``."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import InputError
from ..primitives import Mesh, SphereSet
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
    """A ``PointInstancer``: one :class:`SphereSet` per ``Sphere`` in its prototypes, over the
    visible instances of that prototype."""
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
    for p, target in enumerate(targets):
        proto = reader.stage.GetPrimAtPath(target)
        if not proto:
            raise reader.error(prim, "prototypes", f"targets {target}, which is not on the stage")
        spheres = [q for q in reader.Usd.PrimRange(proto) if q.GetTypeName() == "Sphere"]
        others = [q for q in reader.Usd.PrimRange(proto) if q.IsA(UsdGeom.Gprim) and q.GetTypeName() != "Sphere"]
        if others:
            reader.report.add("prototypes", others[0].GetPath(), "point instancer prototypes other than spheres are "
                            "not drawn")
        sel = visible & (indices == p)
        if not sel.any():
            continue
        for sphere in spheres:
            # the sphere's transform below the prototype's root (whose own is in each instance's)
            rel = np.array(reader.xforms.ComputeRelativeTransform(sphere, proto)[0], dtype=np.float64).T \
                if sphere != proto else np.eye(4)
            r = reader.number(sphere, "radius", 1.0)
            if not r > 0.0:
                raise reader.error(sphere, "radius", f"must be > 0, got {r:g}")
            full = world @ mats[sel] @ rel
            centers = full[:, :3, 3]
            scales = _radius_scales(reader, prim, full[:, :3, :3])
            look = material(reader, sphere)
            per = None
            if colors is not None and len(colors) == len(indices) and len(colors) > 1:
                per = colors[sel]                   # one colour per instance
            elif colors is not None:
                look = replace(look, name=f"{name} displayColor", color=tuple(map(float, colors[0])))
            try:
                reader.objects.append(SphereSet(centers, r * scales, look, f"{name}:{sphere.GetName()}",
                                                colors=None if per is None else np.clip(per, 0.0, 1.0)))
            except InputError as exc:
                raise exc.located(file=reader.path, where=name) from None


def _radius_scales(reader, prim, linear):
    g = np.einsum("nji,njk->nik", linear, linear)
    s2 = np.einsum("nii->n", g) / 3.0
    off = np.abs(g - s2[:, None, None] * np.eye(3)).max(axis=(1, 2))
    similar = off <= shapes.SIMILARITY_RTOL * s2
    if not similar.all():
        reader.report.add("ellipsoidal points", prim.GetPath(), "points under a non-uniform scale are drawn as "
                        "spheres (radii scaled by the cube root of the determinant)")
    return np.where(similar, np.sqrt(s2), np.abs(np.linalg.det(linear)) ** (1.0 / 3.0))


__all__ = ["instancer", "mesh", "points"]
