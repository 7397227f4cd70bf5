"""The draw passes. Each owns the GPU buffers of one scene object and draws
it into the bound :class:`RenderTarget` with the depth test on.

A pass is built once per scene upload (``prepare``) as
``PASSES[obj.DRAWN_BY](device, obj, object_id)`` and drawn every frame with a
:class:`View`: the camera's per-frame uniforms and shader defines. A new
analytic kind needs no pass: the generic :class:`PrimitivePass` draws it
from its layout and chunk.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..lighting import Material
from .. import precision
from ..precision import DOUBLE, FLOAT32, TWIN, TWO_FLOAT
from ..primitives import Csg, Mesh, Primitive
from ..primitives.base import ViewTransform
from ..primitives.layout import PRIM_VEC4S
from . import two_float
from .device import Device, VertexArrays
from .shaders import GLSL_VERSION, PRECISE_VERSION, gl_matrix, gl_matrix64
from .instance_pass import InstancePass
from .sphere_pass import SpherePass
from .view import ENV_UNIT, Pass, View, material_setup, translate

__all__ = ["PASSES", "CsgPass", "InstancePass", "PartsPass", "EnvironmentPass", "MeshPass", "Pass", "PrimitivePass", "SpherePass", "View",
           "material_setup", "translate"]


MESH_CLIP_PX = 1e6
"""Beyond this many pixels a mesh's longest edge may span, its triangles are clipped in double
before the rasteriser (``MeshPass.clips``): llvmpipe lost pixels of triangles 1e7 to 1e9 pixels
across (docs/precision.md). The example scenes' unzoomed frames stay under 1e5; a mesh whose
longest edge is 1e6 times a pixel at the near plane (a 100-unit floor under a camera with near
0.01) is clipped unzoomed too, which draws the same frame (tests/test_precision.py)."""


class MeshPass(Pass):
    """An indexed triangle mesh, interleaved position + normal (24 bytes per vertex)."""

    VERTEX = "passes/mesh.vert"
    FRAGMENT = "passes/mesh.frag"
    GEOMETRY = "passes/mesh_clip.geom"  # MESH_CLIP: triangles far wider than the view, clipped in double
    PLANES_BINDING = 0                  # the faces' planes' storage binding (SHADOW_PRECISE)

    def __init__(self, device: Device, obj: Mesh, object_id):
        super().__init__(device, obj, object_id)
        vertices, indices = obj.pack()
        self.vbo = self.buffer(vertices)
        self.ibo = self.buffer(indices)
        self.world_from_object = obj.world_from_object @ translate(obj.anchor)
        self.normal_world_from_object = obj.normal_world_from_object
        self.box = obj.bounds()
        self.planes = None
        """Its faces' float64 planes (``Mesh.face_planes``), made on the first frame whose exact
        shadow rays are cast in double."""

    @classmethod
    def memory_need(cls, device, obj: Mesh, camera, where) -> int:
        return 24 * len(obj.vertices) + 12 * len(obj.faces)

    def clips(self, view: View) -> bool:
        """Whether this frame draws the mesh's triangles through ``passes/mesh_clip.geom``
        (``MESH_CLIP``): where its longest edge may span more than :data:`MESH_CLIP_PX` pixels
        (at its nearest depth), and the context has doubles."""
        if not view.fp64:
            return False
        cam = view.camera
        lo, hi = self.box
        nearest = 0.0 if cam.orthographic else max(cam.near, precision.nearest_depth(view.view_from_world, lo, hi))
        return self.obj.longest_edge / precision.pixel_size(cam, nearest) > MESH_CLIP_PX

    def draw(self, view: View) -> None:
        defines, uniforms = material_setup(view, self.obj.material)
        view_from_object = view.view_from(self.world_from_object)
        stages = {"version": GLSL_VERSION, "fragment_defines": {}, "geometry": None}
        if view.shadow_precise and "DEPTH_ONLY" not in view.defines:
            # exact shadow rays in double from the faces' float64 planes (passes/mesh.frag)
            if self.planes is None:
                self.planes = self.buffer(self.obj.face_planes())
            self.planes.bind_to_storage_buffer(self.PLANES_BINDING)
            defines = {**defines, **view.precise_defines}
            stages.update(version=PRECISE_VERSION,
                          fragment_defines={**PRECISE, "MESH_PLANES_BINDING": self.PLANES_BINDING})
            uniforms = {**uniforms, **view.precise_uniforms,
                        "u_plane_view_from_object_d": gl_matrix64(np.linalg.inv(view_from_object).T)}
        if self.clips(view):
            defines = {**defines, "MESH_CLIP": None}
            stages.update(version=PRECISE_VERSION, geometry=self.GEOMETRY)
            uniforms = {**uniforms,
                        "u_clip_from_object_d": gl_matrix64(view.camera.clip_from_view() @ view_from_object)}
        program = self.programs.get(self.VERTEX, self.FRAGMENT, {**view.mesh_defines, **defines}, **stages)
        normal_view = view.view_from_world[:3, :3] @ self.normal_world_from_object
        program.set(**view.uniforms, **uniforms, u_object_id=self.object_id,
                    u_view_from_object=gl_matrix(view_from_object),
                    u_normal_view_from_object=gl_matrix(normal_view))
        # Unlit (only ambient light), the compiler drops the normal: skip its bytes
        content = (self.vbo, "3f 3f", "a_position", "a_normal") if "a_normal" in program.members else \
            (self.vbo, "3f 12x", "a_position")
        vao = self.vertex_array(program, [content], index_buffer=self.ibo, index_element_size=4)
        if self.obj.double_sided or "DEPTH_ONLY" in view.defines:
            # a shadow map draws a one-sided mesh's both sides: one-sidedness is what the camera
            # sees, and every surface blocks light (the twin's reference.shadow_caster)
            vao.render(moderngl.TRIANGLES)
            return
        ctx = self.ctx
        ctx.front_face = "cw" if self.obj.mirrored else "ccw"
        ctx.cull_face = "back"
        ctx.enable(moderngl.CULL_FACE)
        try:
            vao.render(moderngl.TRIANGLES)
        finally:
            ctx.disable(moderngl.CULL_FACE)
            ctx.front_face = "ccw"


def cast_uniforms(transform: ViewTransform, precise: bool = False) -> dict:
    """Where a ray-cast pass casts from (``ray_near`` in common/camera.glsl):
    the eye, or for a far object each ray's point nearest its anchor (in float64
    for the double variant)."""
    anchor = transform.point(transform.anchor)
    if precise:
        return {"u_cast_near": int(not transform.from_eye), "u_anchor_d": anchor}
    return {"u_cast_near": int(not transform.from_eye), "u_anchor": tuple(map(float, anchor))}


PRECISE = {"PRECISE": None}
"""The fragment stage's define of the double variant (common/real.glsl)."""
TWO_FLOAT_DEFINES = {"PRECISE": None, "TWO_FLOAT": None}
"""The two-float variant's: the double variant rewritten onto floats (gpuobjects/gl/two_float.py)."""


def precise_variant(precision: str) -> tuple[str, dict]:
    """The GLSL version and fragment defines of the double or the two-float variant."""
    if precision == TWO_FLOAT:
        return GLSL_VERSION, TWO_FLOAT_DEFINES
    return PRECISE_VERSION, PRECISE
BOUND_VIEWPORT = {"BOUND_VIEWPORT": None}
"""Its vertex stage's: the viewport, scissored to the object's float64 rectangle."""


def draw_scissored(ctx, rect, draw) -> None:
    """``draw()`` within the pixel rectangle ``rect`` (None: the whole frame)."""
    ctx.scissor = rect
    try:
        draw()
    finally:
        ctx.scissor = None


class PrimitivePass(Pass):
    """One analytic primitive: its bounding area drawn without vertex
    attributes, its parameters (``PRIM_VEC4S`` vec4, view space, formed in
    float64 every frame) as a uniform array. Nothing is uploaded to buffers."""

    VERTEX = "passes/primitive.vert"
    FRAGMENT = "passes/primitive.frag"
    RAY_CAST = True
    per_frame_upload_bytes = 16 * PRIM_VEC4S

    def __init__(self, device: Device, obj: Primitive, object_id):
        super().__init__(device, obj, object_id)
        self.chunks = (obj.shader_chunk,)
        self.prim_defines = obj.shader_defines()
        self.precision = FLOAT32
        """The precision the last frame cast it in (gpuobjects/precision.py; ``bench --json``)."""

    def program(self, view: View, material_defines=None, **extra):
        if material_defines is None:
            material_defines = material_setup(view, self.obj.material)[0]
        return self.programs.get(self.VERTEX, self.FRAGMENT,
                                 {**view.defines, **self.prim_defines, **material_defines, **extra}, self.chunks)

    def draw(self, view: View, **extra_defines) -> None:
        defines, uniforms = material_setup(view, self.obj.material)
        lo, hi = self.obj.bounds()
        transform = view.transform.for_object(lo, hi)
        params = self.obj.gpu_params(transform)
        if self.cast_precision(view, lo, hi, self.obj.curvature_radius(), extra_defines) == TWIN:
            return
        if self.precision in (DOUBLE, TWO_FLOAT):
            version, fragment_defines = precise_variant(self.precision)
            program = self.programs.get(self.VERTEX, self.FRAGMENT, {**view.defines, **self.prim_defines, **defines,
                                                                     **extra_defines, **BOUND_VIEWPORT,
                                                                     **view.precise_defines},
                                        self.chunks, version=version, fragment_defines=fragment_defines)
            program.set(**view.uniforms, **view.precise_uniforms, **uniforms, u_object_id=self.object_id,
                        u_prim_d=params, **cast_uniforms(transform, precise=True))
            vao = self.vertex_array(program, [])
            draw_scissored(self.ctx, view.screen_rect(lo, hi), lambda: vao.render(moderngl.TRIANGLES, vertices=3))
            return
        program = self.program(view, defines, **extra_defines)
        program.set(**view.uniforms, **uniforms, u_object_id=self.object_id, u_prim=params, **cast_uniforms(transform))
        vao = self.vertex_array(program, [])
        vao.render(moderngl.TRIANGLES, vertices=self.obj.bound_vertices)


class CsgPass(Pass):
    """A CSG object: its leaves' parameters (view space, every frame), their
    materials and the tree's postfix program in a uniform buffer (std140
    vec4 rows, ``Csg.gpu_rows``); its bounding area the back faces of the
    tree's box."""

    VERTEX = "passes/csg.vert"
    FRAGMENT = "passes/csg.frag"
    RAY_CAST = True
    BINDING = 0                         # uniform block binding point

    BINDING_DOUBLE = 1                  # the leaves' rows in double (the precise variant)

    def __init__(self, device: Device, obj: Csg, object_id):
        super().__init__(device, obj, object_id)
        self.data = self.buffer(obj.gpu_rows(ViewTransform(np.eye(4))))
        self.data_double = None         # made on the first frame that casts in double
        self.precision = FLOAT32
        self.defines = obj.shader_defines()
        self.chunks = obj.shader_chunks
        self.box = obj.bound_box()
        features = {"reflect": False, "refract": False}
        for leaf in obj.leaves:
            features["reflect"] |= leaf.material.uses_reflection
            features["refract"] |= leaf.material.uses_refraction
        # Each leaf's material is read from the buffer; the program holds a
        # shading feature when some leaf uses it.
        self.material_features = Material("leaves", reflect=float(features["reflect"]),
                                          refract=float(features["refract"]))

    def draw(self, view: View, **extra_defines) -> None:
        if self.obj.empty:
            return
        defines, uniforms = material_setup(view, self.material_features)
        lo, hi = self.obj.box
        transform = view.transform.for_object(lo, hi)
        if self.cast_precision(view, lo, hi, self.obj.curvature_radius(), extra_defines) == TWIN:
            return
        precise = self.precision in (DOUBLE, TWO_FLOAT)
        self.data.write(self.obj.gpu_rows(transform).tobytes())
        self.data.bind_to_uniform_block(self.BINDING)
        if precise:
            version, fragment_defines = precise_variant(self.precision)
            program = self.programs.get(self.VERTEX, self.FRAGMENT, {**view.defines, **self.defines, **defines,
                                                                     **extra_defines, **BOUND_VIEWPORT,
                                                                     **view.precise_defines},
                                        self.chunks, version=version, fragment_defines=fragment_defines)
            rows = self.obj.leaf_rows(transform)
            if self.precision == TWO_FLOAT:
                # the block's double rows as float heads, then float tails (two_float.py splits the array)
                rows = np.concatenate(two_float.split(rows)).astype(np.float32)
            if self.data_double is None:
                self.data_double = self.buffers.reserve(rows.nbytes)
            self.data_double.write(rows.tobytes())
            self.data_double.bind_to_uniform_block(self.BINDING_DOUBLE)
            program.prog["CsgDataD"].binding = self.BINDING_DOUBLE
        else:
            program = self.programs.get(self.VERTEX, self.FRAGMENT,
                                        {**view.defines, **self.defines, **defines, **extra_defines}, self.chunks)
        program.prog["CsgData"].binding = self.BINDING
        program.set(**view.uniforms, **(view.precise_uniforms if precise else {}), **uniforms,
                    u_object_id=self.object_id, u_csg_merge=self.obj.merge_window,
                    **({} if precise else {"u_prim": self.box.gpu_params(transform)}),
                    **cast_uniforms(transform, precise))
        vao = self.vertex_array(program, [])
        if precise:
            draw_scissored(self.ctx, view.screen_rect(lo, hi), lambda: vao.render(moderngl.TRIANGLES, vertices=3))
        else:
            vao.render(moderngl.TRIANGLES, vertices=self.box.bound_vertices)


class EnvironmentPass:
    """The environment image as a float32 texture, bound to texture unit
    ``UNIT`` for every pass that looks it up (the shader filters it itself,
    see ``lighting/environment.glsl``), and drawn behind the objects when the
    scene shows it."""

    VERTEX = "passes/background.vert"
    FRAGMENT = "passes/background.frag"
    UNIT = ENV_UNIT

    def __init__(self, device: Device, env):
        ctx = self.ctx = device.ctx
        self.programs = device.programs
        self.env = env
        w, h = env.size
        self.texture = ctx.texture((w, h), 3, np.ascontiguousarray(env.pixels).tobytes(), dtype="f4")
        self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.upload_bytes = w * h * 3 * 4
        self.vaos = VertexArrays(ctx)

    def memory_bytes(self) -> int:
        w, h = self.texture.size
        return w * h * self.texture.components * int(self.texture.dtype[1:])

    def bind(self) -> None:
        self.texture.use(self.UNIT)

    def draw_background(self, view: View) -> None:
        """Fill the frame with the environment seen along each primary ray
        (no depth test, no depth write; object id 0, alpha 0)."""
        program = self.programs.get(self.VERTEX, self.FRAGMENT, {**view.defines, **view.environment_defines})
        program.set(**{k: v for k, v in view.uniforms.items() if k in program.members or k in program.declared},
                    **view.environment_uniforms)
        self.vaos.get(program, []).render(moderngl.TRIANGLES, vertices=3)

    def release(self) -> None:
        self.vaos.release()
        self.texture.release()


class PartsPass(Pass):
    """An object drawn as parts (``DRAWN_BY = "parts"``: a molecule's atoms and bonds): the
    passes of ``obj.parts``, each its kind's, drawn in order under the object's one id
    (composition: no pass knows it draws a part)."""

    RAY_CAST = True

    def __init__(self, device: Device, obj, object_id):
        super().__init__(device, obj, object_id)
        self.parts = [PASSES[p.DRAWN_BY](device, p, object_id) for p in obj.parts]

    @classmethod
    def memory_need(cls, device: Device, obj, camera, where) -> int:
        return sum(PASSES[p.DRAWN_BY].memory_need(device, p, camera, where) for p in obj.parts)

    @property
    def masks_samples(self) -> bool:
        return any(p.masks_samples for p in self.parts)

    @property
    def precision(self) -> str:
        """The first part's precision in the last frame (the tests' view of a pass)."""
        return self.parts[0].precision

    @property
    def upload_bytes(self) -> int:
        return sum(p.upload_bytes for p in self.parts)

    def memory_bytes(self) -> int:
        return sum(p.memory_bytes() for p in self.parts)

    def draw(self, view: View, **extra_defines) -> None:
        for p in self.parts:
            p.draw(view, **extra_defines)

    def release(self):
        for p in self.parts:
            p.release()
        super().release()


PASSES = {"primitive": PrimitivePass, "spheres": SpherePass, "mesh": MeshPass, "csg": CsgPass,
          "instances": InstancePass, "parts": PartsPass}
"""The pass of each ``DRAWN_BY`` (:class:`~gpuobjects.primitives.base.GpuObject`)."""
