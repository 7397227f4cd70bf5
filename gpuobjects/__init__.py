"""gpuobjects: procedural primitives ray-cast per pixel with exact depth,
mixed with polygon meshes in one framebuffer.

Typical use::

    from gpuobjects import load_scene, Renderer
    scene = load_scene("scenes/mixed_occlusion.toml")
    frame = Renderer().render(scene)       # frame.color, frame.depth, frame.object_id
"""

from .camera import Camera
from .errors import GLContextError, GpuObjectsError, InputError, ShaderError
from .gl.frame import Frame
from .gl.renderer import Renderer
from .lighting import Light, Material
from .primitives import CylinderSet, EllipsoidSet, Mesh, Sphere, SphereSet
from .reference import ReferenceFrame, render_reference
from .scene import Scene, load_scene, parse_scene

__version__ = "0.1.0"

__all__ = [
    "Camera", "Frame", "GLContextError", "GpuObjectsError", "InputError", "Light", "Material", "Mesh",
    "ReferenceFrame", "Renderer", "Scene", "ShaderError", "CylinderSet", "EllipsoidSet", "Sphere", "SphereSet", "load_scene",
    "parse_scene", "render_reference",
]
