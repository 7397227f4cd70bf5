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
    def small(mesh):
        return max_triangles is None or len(mesh.faces) <= max_triangles

    subdivision = [(name, mesh) for name, mesh in obj.mesh_levels() if small(mesh)]
    out = [("subdivision", name, mesh) for name, mesh in subdivision]
    if decimation and type(obj).DECIMATION and subdivision:
        out += [("decimation", name, mesh) for name, mesh in decimation_levels(subdivision) if "source" not in name]
    for family, levels in obj.mesh_families().items():
        out += [(family, name, mesh) for name, mesh in levels if small(mesh)]
    return out


__all__ = ["levels_of"]
