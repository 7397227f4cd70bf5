"""Objects a GL context cannot cast precisely enough, cast by the float64 twin.

Where a view needs double precision (:mod:`gpuobjects.precision`), the
context has none (GL < 4.0, no ``ARB_gpu_shader_fp64``) and the two-float
variant (:mod:`gpuobjects.gl.two_float`) cannot hold it either (its 48 bits),
or ``Limits.two_float`` is off, the object's hits are
cast on the CPU by its own float64 twin, the oracle every GL frame is tested
against (each kind's ``first_hit``, its shading by :mod:`gpuobjects.shading`),
for the pixels of its screen rectangle, and drawn into the frame by one
full-screen triangle scissored to that rectangle (``passes/twin.frag``): its
colour, object id, normal and window depth, depth-tested against everything
else as every pass is. The precision is the twin's (float64), the cost the
CPU's (``docs/precision.md``): the last fallback, so that a zoom within
float64 is drawn right on any context rather than refused.
"""

from __future__ import annotations

from dataclasses import replace

import moderngl
import numpy as np

from ..reference import render_reference

VERTEX, FRAGMENT = "passes/background.vert", "passes/twin.frag"


def visible_instances(centers, radii, camera, rect) -> np.ndarray:
    """(N,) bool: the instances whose bounding spheres (world ``centers``, ``radii``, float64)
    can reach the pixels of ``rect`` (x, y, w, h) and lie beyond near."""
    view_from_world = camera.view_from_world()
    v = centers @ view_from_world[:3, :3].T + view_from_world[:3, 3]
    r = radii
    w, h = camera.resolution
    x0, y0, rw, rh = rect
    hx, hy = camera.half_extent
    # the rectangle's sides as planes (perspective: through the eye; orthographic: slabs), and
    # per sphere whether its centre lies within its radius of the inside of each
    keep = -v[:, 2] + r >= camera.near
    for axis, (a, b, half) in enumerate(((x0 / w, (x0 + rw) / w, hx), (y0 / h, (y0 + rh) / h, hy))):
        lo, hi = (2.0 * a - 1.0) * half, (2.0 * b - 1.0) * half
        c = v[:, axis]
        if camera.orthographic:
            keep &= (c >= lo - r) & (c <= hi + r)
        else:
            d = -v[:, 2]
            keep &= (c - lo * d) / np.hypot(1.0, lo) >= -r
            keep &= (hi * d - c) / np.hypot(1.0, hi) >= -r
    return keep


def _visible_part(obj, camera, rect):
    """``obj``, or for a set (``instance_spheres``) the instances that can reach the pixels of ``rect``."""
    spheres = obj.instance_spheres()
    if spheres is None:
        return obj
    keep = visible_instances(*spheres, camera, rect)
    if keep.all():
        return obj
    if not keep.any():
        return None
    return obj.subset(keep)


class TwinCast:
    """What one pass draws through the twin (``Pass.draw`` hands over to :meth:`draw`)."""

    def __init__(self, device, obj, object_id: int):
        self.device = device
        self.ctx = device.ctx
        self.obj = obj
        self.object_id = object_id
        self.textures = None
        self.vaos = {}

    def draw(self, view, lo, hi) -> None:
        cam = view.camera
        rect = view.screen_rect(lo, hi) or (0, 0, cam.width, cam.height)
        if rect[2] <= 0 or rect[3] <= 0:
            return
        if view.sampling is not None and view.sample is None:
            # one draw per sample, each cast through its own sample (gpuobjects/gl/samples.py)
            raw = self.device.raw
            try:
                for k in range(view.sampling.count):
                    raw.sample_mask(1 << k)
                    self._draw(view.for_sample(k), rect)
            finally:
                raw.sample_mask(None)
            return
        self._draw(view, rect)

    def _draw(self, view, rect) -> None:
        cam = view.camera
        x0, y0, rw, rh = rect
        offset = (0.0, 0.0) if view.sample is None else tuple(view.sampling.offsets()[view.sample])
        origins, dirs = cam.world_rays(offset)
        rows = slice(cam.height - (y0 + rh), cam.height - y0)          # rect rows, top down
        cols = slice(x0, x0 + rw)
        rays = (origins[rows, cols], dirs[rows, cols])
        part = _visible_part(self.obj, cam, rect)
        if part is None:
            return
        scene = replace(view.scene, objects=(part,), lights=tuple(view.lights))
        ref = render_reference(scene, cam, rays=rays)
        hit = ref.object_id > 0
        color = np.zeros((rh, rw, 4), dtype=np.float32)
        color[..., :3] = ref.color[..., :3]
        color[..., 3] = hit
        window = np.where(hit, cam.window_depth(np.where(hit, ref.depth, 1.0)), cam.depth_clear)
        normal = np.zeros((rh, rw, 4), dtype=np.float32)
        normal[..., :3] = np.where(hit[..., None], ref.normal, 0.0)
        textures = self._textures((rw, rh))
        for texture, data in zip(textures, (color, window.astype(np.float32), normal)):
            texture.write(np.ascontiguousarray(data[::-1]).tobytes())
        program = self.device.programs.get(VERTEX, FRAGMENT, {**view.defines})
        for unit, texture in enumerate(textures):
            texture.use(unit)
        program.set(**{k: v for k, v in view.uniforms.items() if k in program.members or k in program.declared},
                    u_twin_color=0, u_twin_depth=1, u_twin_normal=2, u_twin_origin=(x0, y0),
                    u_object_id=self.object_id)
        vao = self.vaos.get(id(program))
        if vao is None:
            vao = self.vaos[id(program)] = self.ctx.vertex_array(program.prog, [])
        self.ctx.scissor = rect
        try:
            vao.render(moderngl.TRIANGLES, vertices=3)
        finally:
            self.ctx.scissor = None

    def _textures(self, size):
        if self.textures is None or self.textures[0].size != size:
            self.release()
            self.textures = [self.ctx.texture(size, 4, dtype="f4"), self.ctx.texture(size, 1, dtype="f4"),
                             self.ctx.texture(size, 4, dtype="f4")]
            for t in self.textures:
                t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return self.textures

    def release(self) -> None:
        if self.textures is not None:
            for t in self.textures:
                t.release()
            self.textures = None
        for vao in self.vaos.values():
            vao.release()
        self.vaos.clear()


__all__ = ["TwinCast"]
