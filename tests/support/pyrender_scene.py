"""The pyrender scene the plug-in and composite tests share: two meshes in
pyrender, a GPU Object sphere, and the same scene for the float64 twin."""

from __future__ import annotations

import numpy as np
import trimesh

from gpuobjects import Material, Mesh, Sphere
from gpuobjects.camera import look_at
from gpuobjects.scene import Scene

W, H = 128, 96
EYE, TARGET = np.array([0.6, 2.2, 4.0]), np.array([0.0, 0.0, 0.0])
SPHERE = Sphere.make([0.2, 0.3, 0.1], 0.8, Material("red", (1.0, 0.08, 0.05), 0.2, 32.0))
BLUE = (0.05, 0.15, 1.0)


def plane():
    v = np.array([[-3, 0, -3], [3, 0, -3], [3, 0, 3], [-3, 0, 3]], dtype=np.float64)
    return trimesh.Trimesh(v, [[0, 2, 1], [0, 3, 2]], process=False)


def box():
    m = trimesh.creation.box(extents=[0.8, 1.2, 0.8])
    m.apply_translation([0.9, 0.6, 0.6])
    return m


def pyrender_scene(camera):
    import pyrender

    scene = pyrender.Scene(ambient_light=[0.15, 0.15, 0.15], bg_color=[0.0, 0.0, 0.0, 0.0])
    material = pyrender.MetallicRoughnessMaterial(baseColorFactor=[*BLUE, 1.0], metallicFactor=0.0,
                                                  roughnessFactor=1.0)
    for mesh in (plane(), box()):
        scene.add(pyrender.Mesh.from_trimesh(mesh, material=material, smooth=False))
    pose = np.linalg.inv(look_at(EYE, TARGET, [0.0, 1.0, 0.0]))
    scene.add(camera, pose=pose)
    scene.add(pyrender.DirectionalLight(intensity=3.0), pose=pose)
    return scene


def twin(scene, camera_kind):
    """The same scene for the float64 twin: pyrender's meshes as gpuobjects meshes."""
    from gpuobjects import pyrender as gpr

    camera = gpr.camera_from_pyrender(scene, W, H)
    grey = Material("blue", BLUE, 0.0, 1.0)
    meshes = tuple(Mesh.from_trimesh(m, material=grey) for m in (plane(), box()))
    return Scene(camera, meshes + (SPHERE,)), camera
