"""Screen-space ambient occlusion (docs/shadows.md): a scene's ``[ambient_occlusion]``
(:class:`gpuobjects.lighting.AmbientOcclusion`) drawn after every pass from the frame's
exact depth and normals, so meshes and GPU Objects are darkened alike: the occluded share
of a hemisphere's directions per pixel, each marched out to the radius (``passes/ao.frag``), averaged over 4 x 4 pixels of the
same object and multiplied into the colour (``passes/ao_apply.frag``). Twin (ray traced):
:func:`gpuobjects.reference.ambient_occlusion`. A scene without the table runs none of it.
"""

from __future__ import annotations

import moderngl
import numpy as np

from .shaders import gl_matrix

AO = ("passes/background.vert", "passes/ao.frag")
APPLY = ("passes/background.vert", "passes/ao_apply.frag")


def kernel(samples: int) -> np.ndarray:
    """(samples, 3) unit directions of the hemisphere about +z, cosine-distributed
    (Hammersley points), as the ray-traced reference's. Deterministic: a frame is the same
    every time."""
    i = np.arange(samples)
    u = (i + 0.5) / samples
    bits = np.array([int(f"{k:032b}"[::-1], 2) for k in i], dtype=np.float64) / 2.0**32
    phi = 2.0 * np.pi * bits
    r = np.sqrt(u)
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1.0 - u)], axis=1)


class AmbientOcclusionPass:
    """A renderer's AO: its occlusion texture per frame size (made once)."""

    def __init__(self, renderer):
        self.renderer = renderer
        self._textures: dict[tuple, tuple] = {}

    def _target(self, size):
        t = self._textures.get(size)
        if t is None:
            ctx = self.renderer.ctx
            tex = ctx.texture(size, 1, dtype="f4")
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
            t = self._textures[size] = (tex, ctx.framebuffer(color_attachments=[tex]))
        return t

    def draw(self, target, camera, view, ao) -> None:
        """Darken ``target``'s colour by the occlusion of its depth and normals (``ao``:
        the scene's :class:`~gpuobjects.lighting.AmbientOcclusion`)."""
        if not target.normals:
            raise ValueError("ambient occlusion reads the frame's normals: draw into a target with normals")
        r = self.renderer
        ctx = r.ctx
        occlusion, fbo = self._target(target.size)
        defines = {key: view.defines[key] for key in ("ORTHOGRAPHIC", "DEPTH_OPENGL", "DEPTH_FORWARD")
                   if key in view.defines}
        program = r.programs.get(*AO, {**defines, "AO_SAMPLES": ao.samples})
        fbo.use()
        ctx.viewport = (0, 0, *target.size)
        ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)
        target.depth.use(0)
        target.normal.use(1)
        program.set(**{k: v for k, v in view.uniforms.items() if k in program.members or k in program.declared},
                    u_depth=0, u_normal=1, u_ao_kernel=kernel(ao.samples).astype(np.float32),
                    u_ao_radius=float(ao.radius), u_view_from_world=gl_matrix(view.view_from_world[:3, :3]))
        r._resolve_vaos.get(program, []).render(moderngl.TRIANGLES, vertices=3)
        apply = r.programs.get(*APPLY)
        target.color_fbo.use()
        ctx.viewport = (0, 0, *target.size)
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.ZERO, moderngl.SRC_COLOR
        occlusion.use(0)
        target.object_id.use(1)
        apply.set(u_occlusion=0, u_object=1, u_ao_intensity=float(ao.intensity))
        r._resolve_vaos.get(apply, []).render(moderngl.TRIANGLES, vertices=3)
        ctx.disable(moderngl.BLEND)
        ctx.blend_func = moderngl.DEFAULT_BLENDING
        ctx.enable(moderngl.DEPTH_TEST)

    def release(self) -> None:
        for tex, fbo in self._textures.values():
            fbo.release()
            tex.release()
        self._textures.clear()
