"""The cylinder-set pass: one instance per cylinder, its bound the single cylinder's
six-vertex quadrilateral (``passes/cylinders.vert``), ray cast per fragment with exact
depth (``passes/cylinders.frag``).

A view that needs more than float32 (:mod:`gpuobjects.precision`) is cast in double
(``PRECISE``): the cylinders whose bounding spheres reach the set's screen rectangle,
found in float64 on the CPU and uploaded in float64 that frame, each drawn as the
viewport scissored to that rectangle (a zoomed view holds few of them); on a
context without doubles, by the float64 twin (:mod:`gpuobjects.gl.twin_pass`).
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..precision import DOUBLE, FLOAT32, TWIN
from .device import Device
from .shaders import PRECISE_VERSION, gl_matrix, gl_matrix64
from .twin_pass import visible_instances
from .view import Pass, View, material_setup, translate


class CylinderPass(Pass):
    """A cylinder set (:class:`~gpuobjects.primitives.cylinders.CylinderSet`): 32 bytes per
    cylinder, and 4 (8 with a colour per half) for a set with colours."""

    VERTEX = "passes/cylinders.vert"
    FRAGMENT = "passes/cylinders.frag"
    RAY_CAST = True

    def __init__(self, device: Device, obj, object_id):
        super().__init__(device, obj, object_id)
        self.count = len(obj)
        self.world_from_object = translate(obj.anchor)
        self.instances = self.buffer(obj.pack())
        colors = obj.pack_colors()
        self.colors = None if colors is None else self.buffer(colors)
        self.precision = FLOAT32

    @classmethod
    def memory_need(cls, device: Device, obj, camera, where) -> int:
        return len(obj) * (32 + (0 if obj.colors is None else 8 if obj.per_half else 4))

    def draw(self, view: View, **extra_defines) -> None:
        lo, hi = self.obj.bounds()
        self.precision = FLOAT32 if "BOUND_ONLY" in extra_defines else \
            view.precision(lo, hi, self.obj.curvature_radius(), where=f"object[{self.object_id - 1}] ({self.obj.TYPE})")
        if self.precision == TWIN:
            self.twin_cast(view, lo, hi)
            return
        if self.precision == DOUBLE:
            self.draw_precise(view, lo, hi, **extra_defines)
            return
        defines, uniforms = self._material(view)
        program = self.programs.get(self.VERTEX, self.FRAGMENT, {**view.defines, **defines, **extra_defines})
        program.set(**view.uniforms, **uniforms, u_object_id=self.object_id, u_capped=int(self.obj.capped),
                    u_view_from_object=gl_matrix(view.view_from(self.world_from_object)))
        attributes = [(self.instances, "4f 4f/i", "a_mid", "a_half_axis")] + self._color_attribute(self.colors)
        self.vertex_array(program, attributes).render(moderngl.TRIANGLES, vertices=6, instances=self.count)

    def _material(self, view: View) -> tuple[dict, dict]:
        defines, uniforms = material_setup(view, self.obj.material)
        if self.colors is not None:
            defines = {**defines, "SET_COLORS": None, **({"SET_COLOR_HALVES": None} if self.obj.per_half else {})}
        if not self.obj.capped:
            defines = {**defines, "CYLINDERS_OPEN": None}
        return defines, uniforms

    def _color_attribute(self, buffer) -> list:
        if buffer is None:
            return []
        return [(buffer, ("2u" if self.obj.per_half else "u") + "/i", "a_color")]

    def draw_precise(self, view: View, lo, hi, **extra_defines) -> None:
        """The cylinders that can reach the set's rectangle, in float64, cast in double."""
        cam = view.camera
        rect = view.screen_rect(lo, hi) or (0, 0, cam.width, cam.height)
        if rect[2] <= 0 or rect[3] <= 0:
            return
        keep = np.flatnonzero(visible_instances(*self.obj.instance_spheres(), cam, rect))
        if len(keep) == 0:
            return
        part = self.obj.subset(keep)
        packed = np.zeros((len(part), 8), dtype=np.float64)
        packed[:, :3] = part.mids - self.obj.anchor
        packed[:, 3] = part.radii
        packed[:, 4:7] = 0.5 * (part.ends - part.starts)
        buffers = [self.ctx.buffer(packed.tobytes())]
        colors = self.obj.pack_colors()
        if colors is not None:
            buffers.append(self.ctx.buffer(np.ascontiguousarray(colors[keep]).tobytes()))
        defines, uniforms = self._material(view)
        program = self.programs.get(self.VERTEX, self.FRAGMENT, {**view.defines, **defines, **extra_defines,
                                                                 "PRECISE": None}, version=PRECISE_VERSION)
        program.set(**view.uniforms, **view.precise_uniforms, **uniforms, u_object_id=self.object_id,
                    u_capped=int(self.obj.capped),
                    u_view_from_object_d=gl_matrix64(view.view_from(self.world_from_object)))
        attributes = [(buffers[0], "4f8 4f8/i", "a_mid", "a_half_axis")] + \
            self._color_attribute(buffers[1] if colors is not None else None)
        vao = self.ctx.vertex_array(program.prog, attributes)
        self.ctx.scissor = rect
        try:
            vao.render(moderngl.TRIANGLES, vertices=3, instances=len(part))
        finally:
            self.ctx.scissor = None
            vao.release()
            for b in buffers:
                b.release()


__all__ = ["CylinderPass"]
