"""The mesh levels ``compare`` sets against the procedural path, by family.

Every kind makes its own levels (``mesh_levels()``, the subdivision family,
and ``mesh_families()``, e.g. trimesh's UV spheres: the protocol of
:class:`~gpuobjects.primitives.base.GpuObject`); from its densest level a
decimated family is derived with fast-simplification
(:func:`~gpuobjects.primitives.meshing.decimation_levels`), so subdivision
and decimation can be compared.
"""

from __future__ import annotations

from ..primitives.meshing import decimation_levels


def levels_of(obj, decimation: bool = True, max_triangles: int | None = None) -> list[tuple[str, str, object]]:
    """(family, name, trimesh.Trimesh) of every level of ``obj`` with at most
    ``max_triangles`` triangles: the subdivision family, the decimated one (where
    the kind allows it and ``decimation``), then the kind's other families."""
    # Each family runs coarse to fine, so the levels over the cap are left unbuilt (all but the
    # first of them, which says the rest are over): the gallery's conics and spheres have
    # levels of a million triangles and more that take seconds to build.
    subdivision = obj.mesh_levels().up_to(max_triangles)
    out = [("subdivision", name, mesh) for name, mesh in subdivision]
    if decimation and type(obj).DECIMATION and subdivision:
        out += [("decimation", name, mesh) for name, mesh in decimation_levels(subdivision) if "source" not in name]
    for family, levels in obj.mesh_families().items():
        out += [(family, name, mesh) for name, mesh in levels.up_to(max_triangles)]
    return out


__all__ = ["levels_of"]
