"""Write the small example meshes of scenes/ (run from anywhere).

    python scenes/meshes/generate.py

All are made by trimesh's creators; nothing is downloaded. Faces of the box
and the plane are kept unshared so their normals stay flat.
"""

from pathlib import Path

import numpy as np
import trimesh

HERE = Path(__file__).resolve().parent


def flat(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """The same surface with every face owning its vertices (flat normals)."""
    tri = mesh.triangles.reshape(-1, 3)
    faces = np.arange(len(tri)).reshape(-1, 3)
    out = trimesh.Trimesh(tri, faces, process=False)
    out.vertex_normals = np.repeat(mesh.face_normals, 3, axis=0)
    return out


def main():
    plane = trimesh.Trimesh(
        vertices=[[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]],
        faces=[[0, 2, 1], [0, 3, 2]],
        process=False,
    )
    plane.vertex_normals = np.tile([0.0, 1.0, 0.0], (4, 1))
    meshes = {
        "plane.obj": plane,                                           # 2 x 2 in x-z, normal +y
        "box.obj": flat(trimesh.creation.box(extents=[1.0, 1.0, 1.0])),
        "torus.obj": trimesh.creation.torus(major_radius=0.6, minor_radius=0.2,
                                            major_sections=48, minor_sections=24),
    }
    for name, mesh in meshes.items():
        mesh.export(HERE / name, include_normals=True, digits=8)
        print(f"wrote {HERE / name}: {len(mesh.faces)} triangles")


if __name__ == "__main__":
    main()
