"""The pass of instanced sets (``DRAWN_BY = "instances"``: cylinder and ellipsoid sets): one
instance per member, its bound the single shape's (the kind's vertex stage), ray cast per
fragment with exact depth.

The kind declares what the pass draws (:class:`~gpuobjects.primitives.cylinders.CylinderSet`,
:class:`~gpuobjects.primitives.ellipsoids.EllipsoidSet`): ``PROGRAM`` (vertex and fragment
stage), ``ATTRIBUTES`` (the moderngl format and names of its per-instance rows),
``BOUND_VERTICES``, ``pack()`` (float32 rows relative to ``anchor``), ``pack_rows(keep, dtype)``
(the rows ``keep`` selects in any float type), ``instance_defines()`` and
``instance_uniforms()``, and its colours (``pack_colors()``, ``per_half``).

Drawn by one of two paths (:meth:`InstancePass.path_for`, ``PassOptions.set_path``): the
instanced bounds (``quads``), or the compute splat path (``splat``,
:class:`~gpuobjects.gl.set_splat.SetSplat`: the kind's ``SPLAT_CHUNK``), which casts each
member's box of pixels once for depth and shades each pixel once; ``auto`` picks per frame
from the frame's estimated overdraw (:meth:`InstancePass.frame_path_for`). Both give the
same frame within 1/255 in colour and the twin's tolerance in depth (tests/test_set_splat.py).

A view that needs more than float32 (:mod:`gpuobjects.precision`) is cast in double
(``PRECISE``): the members whose bounding spheres reach the set's screen rectangle, found in
float64 on the CPU and uploaded in float64 that frame, each drawn as the viewport scissored
to that rectangle (a zoomed view holds few of them); on a context without doubles, the same
in two-float (:mod:`gpuobjects.gl.two_float`: the rows split into float heads and tails),
and beyond that by the float64 twin (:mod:`gpuobjects.gl.twin_pass`).
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..precision import DOUBLE, FLOAT32, TWIN, TWO_FLOAT
from . import two_float
from .device import Device
from .set_splat import SetSplat, splat_memory
from .shaders import GLSL_VERSION, PRECISE_VERSION, gl_matrix, gl_matrix64
from .sphere_cells import SetCells
from .twin_pass import visible_instances
from .view import Pass, View, material_setup, translate


class InstancePass(Pass):
    """An instanced set: the kind's rows (``pack()``), and 4 bytes a member for a set with
    colours (8 with a colour per half)."""

    RAY_CAST = True

    def __init__(self, device: Device, obj, object_id):
        super().__init__(device, obj, object_id)
        self.count = len(obj)
        self.world_from_object = translate(obj.anchor)
        self.instances = self.buffer(obj.pack())
        colors = obj.pack_colors()
        self.colors = None if colors is None else self.buffer(colors)
        self.precision = FLOAT32
        self.path = self.path_for(device, obj)
        self.splat = SetSplat(device, self.buffers, obj, self.instances, self.colors, self.world_from_object,
                              object_id, self._material) if self.path != "quads" else None
        self.cells = SetCells.of_spheres(*obj.instance_spheres(), *obj.bounds(), device.options.splat.cell_spheres) \
            if self.path == "auto" else None
        """``auto``: the members' bounding spheres in cells, for each frame's overdraw estimate."""
        self.frame_path = None
        """The path the last frame was drawn by: quads, splat, or twin (a view beyond double)."""
        self.last_overdraw = None
        """``auto``: the last frame's estimated overdraw, what its choice went by (with
        ``last_members_per_pixel``)."""
        self.last_members_per_pixel = None
        self.last_members_needed = None
        """``auto``: the members per pixel the last frame needed for the splat path."""

    @staticmethod
    def path_for(device: Device, obj) -> str:
        """The set's path: ``quads``, ``splat``, or ``auto`` (chosen per frame:
        :meth:`frame_path_for`), from ``PassOptions.set_path``; ``auto`` keeps a set of fewer
        than ``set_splat_min`` members (by default the kind's own ``SPLAT_MIN``) on the quads,
        and every path does on a context that cannot run the splat path
        (``Limits.splat_refusal``: GL 4.3 and its storage buffers) or for a kind without a
        ``SPLAT_CHUNK`` (its member, box, cast and colour)."""
        options, limits = device.options, device.limits
        if options.set_path == "quads" or not limits.has_splat or getattr(obj, "SPLAT_CHUNK", None) is None:
            return "quads"
        minimum = obj.SPLAT_MIN if options.set_splat_min is None else options.set_splat_min
        if options.set_path == "auto" and len(obj) < minimum:
            return "quads"
        return options.set_path

    @classmethod
    def memory_need(cls, device: Device, obj, camera, where) -> int:
        need = len(obj) * obj.bytes_per_instance()
        if cls.path_for(device, obj) != "quads":
            need += splat_memory(len(obj), camera.width, camera.height)
        return need

    def frame_path_for(self, view: View, extra_defines: dict) -> str:
        """This frame's path: the quads for shadow maps and measurements (``extra_defines``),
        refractive materials (the resolve shades no refraction) and rows beyond one storage
        block; for ``auto``, the splat path where the set is dense on screen: its members per
        pixel of the set's screen rectangle reach m + k times its estimated overdraw (the
        members' bounding spheres' projected area over that rectangle, :meth:`SetCells.overdraw`),
        (m, k) the kind's ``SPLAT_DENSITY`` or ``set_splat_density``. Decided from the estimate
        alone (``last_overdraw``, ``last_members_per_pixel``), never from timing."""
        if self.splat is None or extra_defines or self.obj.material.uses_refraction or \
                16 * self.obj.ROWS * len(self.obj) > self.device.limits.storage_block:
            return "quads"
        if self.path == "splat":
            return "splat"
        cam, options = view.camera, self.device.options
        rect = view.screen_rect(*self.obj.bounds())
        area = float(rect[2] * rect[3]) if rect is not None else float(cam.width * cam.height)
        self.last_overdraw = self.cells.overdraw(cam, rect)
        self.last_members_per_pixel = len(self.obj) / max(area, 1.0)
        m, k = self.obj.SPLAT_DENSITY if options.set_splat_density is None else options.set_splat_density
        self.last_members_needed = m + k * self.last_overdraw
        return "splat" if self.last_members_per_pixel >= self.last_members_needed else "quads"

    def draw(self, view: View, **extra_defines) -> None:
        lo, hi = self.obj.bounds()
        if self.cast_precision(view, lo, hi, self.obj.curvature_radius(), extra_defines) == TWIN:
            self.frame_path = "twin"
            return
        if self.precision in (DOUBLE, TWO_FLOAT):
            self.frame_path = "quads"
            self.draw_precise(view, lo, hi, **extra_defines)
            return
        self.frame_path = self.frame_path_for(view, extra_defines)
        if self.frame_path == "splat":
            self.splat.draw(view)
            return
        defines, uniforms = self._material(view)
        program = self.programs.get(*self.obj.PROGRAM, {**view.defines, **defines, **extra_defines})
        program.set(**view.uniforms, **uniforms, u_object_id=self.object_id,
                    u_view_from_object=gl_matrix(view.view_from(self.world_from_object)))
        attributes = [(self.instances, self.obj.ATTRIBUTES[0] + "/i", *self.obj.ATTRIBUTES[1:])] + \
            self._color_attribute(self.colors, program)
        self.vertex_array(program, attributes).render(moderngl.TRIANGLES, vertices=self.obj.BOUND_VERTICES,
                                                      instances=self.count)

    @property
    def masks_samples(self) -> bool:
        """A set that may take the splat path casts a multisampled frame's samples one draw
        each (its depth is cast per pixel by compute)."""
        return self.splat is not None

    def release(self):
        if self.splat is not None:
            self.splat.release()
        super().release()

    def _material(self, view: View) -> tuple[dict, dict]:
        defines, uniforms = material_setup(view, self.obj.material)
        if self.colors is not None:
            defines = {**defines, "SET_COLORS": None, **({"SET_COLOR_HALVES": None} if self.obj.per_half else {})}
        return {**defines, **self.obj.instance_defines()}, {**uniforms, **self.obj.instance_uniforms()}

    def _color_attribute(self, buffer, program) -> list:
        """The colours' attribute, where the program reads them (BOUND_ONLY does not)."""
        if buffer is None or "a_color" not in program.members:
            return []
        return [(buffer, ("2u" if self.obj.per_half else "u") + "/i", "a_color")]

    def draw_precise(self, view: View, lo, hi, **extra_defines) -> None:
        """The members that can reach the set's rectangle, in float64, cast in double."""
        cam = view.camera
        rect = view.screen_rect(lo, hi) or (0, 0, cam.width, cam.height)
        if rect[2] <= 0 or rect[3] <= 0:
            return
        keep = np.flatnonzero(visible_instances(*self.obj.instance_spheres(), cam, rect))
        if len(keep) == 0:
            return
        two = self.precision == TWO_FLOAT
        rows = self.obj.pack_rows(keep, np.float64)
        layout, names = self.obj.ATTRIBUTES[0].replace("f", "f8"), self.obj.ATTRIBUTES[1:]
        if two:                 # the two-float variant's attributes: heads and tails (gpuobjects/gl/two_float.py)
            rows, layout, names = two_float.split_attributes(rows, self.obj.ATTRIBUTES[0], names)
        buffers = [self.ctx.buffer(np.ascontiguousarray(rows).tobytes())]
        colors = self.obj.pack_colors()
        if colors is not None:
            buffers.append(self.ctx.buffer(np.ascontiguousarray(colors[keep]).tobytes()))
        defines, uniforms = self._material(view)
        variant = {"PRECISE": None, "TWO_FLOAT": None} if two else {"PRECISE": None, **view.precise_defines}
        program = self.programs.get(*self.obj.PROGRAM, {**view.defines, **defines, **extra_defines, **variant},
                                    version=GLSL_VERSION if two else PRECISE_VERSION)
        program.set(**view.uniforms, **view.precise_uniforms, **uniforms, u_object_id=self.object_id,
                    u_view_from_object_d=gl_matrix64(view.view_from(self.world_from_object)))
        attributes = [(buffers[0], layout + "/i", *names)] + \
            self._color_attribute(buffers[1] if colors is not None else None, program)
        vao = self.ctx.vertex_array(program.prog, attributes)
        self.ctx.scissor = rect
        try:
            vao.render(moderngl.TRIANGLES, vertices=3, instances=len(keep))
        finally:
            self.ctx.scissor = None
            vao.release()
            for b in buffers:
                b.release()


__all__ = ["InstancePass"]
