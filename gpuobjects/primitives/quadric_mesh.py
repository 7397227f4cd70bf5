"""Mesh levels of a quadric clipped to a box: marching cubes of its implicit
form, every lateral vertex moved onto the surface by Newton steps
(:mod:`gpuobjects.primitives.quadric`'s ``mesh_levels``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import trimesh

def project_to_quadric(q, v: np.ndarray, iterations: int = 3) -> np.ndarray:
    """Newton steps along the gradient onto f = 0 (the implicit form)."""
    a, b = q.matrix[:3, :3], q.matrix[:3, 3]
    for _ in range(iterations):
        f = q.f(v)
        g = 2.0 * ((v - q.origin) @ a + b)
        gg = np.einsum("ij,ij->i", g, g)
        v = v - (f / np.where(gg > 0, gg, 1.0))[:, None] * g
    return v


def marching_quadric(q, n: int) -> trimesh.Trimesh:
    """Marching cubes of max(f / |grad f|, box distance) on an n^3 grid, lateral vertices projected."""
    from skimage.measure import marching_cubes

    from .meshing import merged

    lo, hi = q.bounds_box
    pad = 0.02 * (hi - lo)
    lo, hi = lo - pad, hi + pad
    axes = [np.linspace(lo[i], hi[i], n) for i in range(3)]
    x = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    f = q.f(x) / np.maximum(np.linalg.norm(2.0 * q.gradient(x), axis=1), 1e-12)
    blo, bhi = q.bounds_box
    box = np.max(np.maximum(blo - x, x - bhi), axis=1)
    field = np.maximum(f, box) if q.capped else f
    spacing = tuple((hi - lo) / (n - 1))
    verts, faces, _, _ = marching_cubes(field.reshape(n, n, n), 0.0, spacing=spacing)
    verts = verts + lo
    # A vertex on a box face stays there. skimage places its vertices in float32 (about 1e-7 of
    # the grid's extent), so half of the faces' vertices read just inside the box: at 1e-9 of
    # the extent they were taken for lateral ones and pulled onto the quadric, up to a cell off
    # the cap (the gallery's hyperboloid: 125 of 250 at grid 16).
    on_box = np.max(np.maximum(blo - verts, verts - bhi), axis=1) > -1e-6 * np.abs(hi - lo).max()
    moved = verts.copy()
    projected = project_to_quadric(q, verts[~on_box])
    # Newton from a vertex near an edge of the box may run to another part
    # of the quadric: keep only steps within a grid cell.
    cell = float(np.max(spacing))
    near = np.linalg.norm(projected - verts[~on_box], axis=1) <= cell
    moved[np.flatnonzero(~on_box)[near]] = projected[near]
    mesh = merged(moved, faces[:, ::-1])
    mesh.fix_normals()
    return mesh


def refined_quadric(q, n: int, steps: int) -> trimesh.Trimesh:
    """The grid-n marching-cubes mesh subdivided ``steps`` times, new lateral vertices projected."""
    import trimesh

    mesh = marching_quadric(q, n)
    v, f = mesh.vertices, mesh.faces
    lo, hi = q.bounds_box
    for _ in range(steps):
        v, f = trimesh.remesh.subdivide(v, f)
        on_box = np.max(np.maximum(lo - v, v - hi), axis=1) > -1e-9 * np.abs(hi - lo).max()
        projected = project_to_quadric(q, v[~on_box])
        near = np.linalg.norm(projected - v[~on_box], axis=1) <= np.max(hi - lo) / n
        idx = np.flatnonzero(~on_box)[near]
        v[idx] = projected[near]
    return trimesh.Trimesh(v, f, process=False)


__all__ = ["marching_quadric", "project_to_quadric", "refined_quadric"]
