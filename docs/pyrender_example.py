"""The picture of docs/pyrender.md: pyrender's meshes (a box and a floor, shaded
by pyrender) with GPU Objects in the same framebuffer; writes
docs/pyrender_plugin.png (colour | depth). Run: python docs/pyrender_example.py"""

from pathlib import Path

import numpy as np
import pyrender
import trimesh

from gpuobjects import Material, Sphere
from gpuobjects.primitives import Cylinder
from gpuobjects import pyrender as gpr
from gpuobjects.camera import look_at
from gpuobjects.images import write_srgb8

# an ordinary pyrender scene
scene = pyrender.Scene(ambient_light=[0.1, 0.1, 0.1], bg_color=[0.02, 0.02, 0.03, 1.0])
floor = trimesh.creation.box(extents=[6.0, 0.05, 6.0])
box = trimesh.creation.box(extents=[1.0, 1.0, 1.0])
box.apply_translation([0.8, 0.5, 0.0])
for mesh, rgb in ((floor, [0.6, 0.6, 0.65]), (box, [0.2, 0.45, 0.9])):
    material = pyrender.MetallicRoughnessMaterial(baseColorFactor=[*rgb, 1.0], metallicFactor=0.0,
                                                  roughnessFactor=0.7)
    scene.add(pyrender.Mesh.from_trimesh(mesh, material=material, smooth=False))
pose = np.linalg.inv(look_at([1.5, 2.2, 4.2], [0.2, 0.4, 0.0], [0.0, 1.0, 0.0]))
scene.add(pyrender.PerspectiveCamera(yfov=np.radians(40.0), znear=0.1, zfar=50.0), pose=pose)
scene.add(pyrender.DirectionalLight(intensity=3.0), pose=np.linalg.inv(look_at([2, 4, 3], [0, 0, 0], [0, 1, 0])))

# GPU Objects: a sphere through the box and the floor, a cylinder through the box
objects = [
    Sphere.make([0.1, 0.35, 0.3], 0.75, Material("red", (0.9, 0.15, 0.1), 0.5, 40.0)),
    Cylinder.make([0.8, 0.5, -1.2], [0.8, 0.5, 1.2], 0.25, material=Material("gold", (0.9, 0.7, 0.2), 0.6, 60.0)),
]

with gpr.OffscreenRenderer(640, 400) as renderer:
    color, depth = renderer.render(scene, objects)

# pyrender's colour (display values, as it writes them) beside the depth (near = bright)
d = np.where(depth > 0, depth, np.nan)
grey = np.nan_to_num(1.0 - (d - np.nanmin(d)) / (np.nanmax(d) - np.nanmin(d)), nan=0.0)
grey = np.round(255 * grey).astype(np.uint8)[..., None].repeat(3, axis=2)
out = Path(__file__).with_name("pyrender_plugin.png")
write_srgb8(out, np.concatenate([color, grey], axis=1))
print(f"wrote {out}")
