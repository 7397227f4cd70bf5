"""Small scenes built in code, and scene-file snippets with the error they raise."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gpuobjects import Camera, Material, Mesh, Sphere, SphereSet
from gpuobjects.errors import InputError
from gpuobjects.lighting import Light
from gpuobjects.scene import Scene, load_scene, parse_scene

LIGHTS = (
    Light("ambient", intensity=0.1),
    Light("directional", vector=(-0.4, -1.0, -0.5)),
    Light("point", intensity=0.5, vector=(2.0, 3.0, 4.0)),
)
RED = Material("red", (0.9, 0.2, 0.15), 0.5, 40.0)
GREY = Material("grey", (0.5, 0.5, 0.55), 0.1, 8.0)

CAMERA = """
[camera]
eye = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]
resolution = [64, 48]
"""
SPHERE = """
[[object]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
"""


def plane_mesh(size=4.0, height=0.0, material=GREY, offset=(0.0, 0.0, 0.0)) -> Mesh:
    """A square in x-z at y = ``height``, normal +y, as two triangles."""
    v = np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], dtype=np.float64) * size
    m = np.eye(4)
    m[:3, 3] = np.asarray(offset) + [0.0, height, 0.0]
    return Mesh(v, [[0, 2, 1], [0, 3, 2]], np.tile([0.0, 1.0, 0.0], (4, 1)), m, material, "plane")


def box_mesh(center, extents, material=GREY) -> Mesh:
    mesh = trimesh.creation.box(extents=extents)
    m = np.eye(4)
    m[:3, 3] = center
    tri = mesh.triangles.reshape(-1, 3)
    normals = np.repeat(mesh.face_normals, 3, axis=0)
    return Mesh(tri, np.arange(len(tri)).reshape(-1, 3), normals, m, material, "box")


def scene(camera, *objects, lights=LIGHTS) -> Scene:
    return Scene(camera, tuple(objects), lights)


def sphere(center, radius, material=RED) -> Sphere:
    return Sphere.make(center, radius, material)


def error_of(text, tmp_path=None) -> InputError:
    """The InputError a scene text raises (read from ``tmp_path/bad.toml`` when given)."""
    path = (tmp_path / "bad.toml") if tmp_path else None
    with pytest.raises(InputError) as info:
        if path is not None:
            path.write_text(text)
            load_scene(path)
        else:
            parse_scene(text, "bad.toml")
    return info.value


def error_of_file(path) -> InputError:
    with pytest.raises(InputError) as info:
        load_scene(path)
    return info.value


__all__ = ["CAMERA", "Camera", "GREY", "LIGHTS", "RED", "SPHERE", "SphereSet", "box_mesh", "error_of", "error_of_file",
           "plane_mesh", "scene", "sphere"]
