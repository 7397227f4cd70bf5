"""Frames of N samples per pixel: every sample its own ray (docs/samples.md).

A frame of ``camera.samples = N > 1`` is drawn twice:

1. the frame of one sample, exactly as at ``samples = 1``: its depth, object
   id and normals are the frame's (a Z pass holds the pixel centre's values,
   as Blender's and Nuke's do), and nothing in it changes with N;
2. the colour at N samples, into a :class:`MultisampleTarget` (RGBA32F and
   32-bit float depth, N samples each): meshes by GL's multisampling, every
   ray cast pass one ray per sample, through that sample's position, writing
   that sample's own depth, so silhouettes, GPU Objects cut by meshes and GPU
   Objects crossing each other are all antialiased and occlusion stays exact
   per sample. Its colour is then resolved, a box filter over the samples in
   linear space (``passes/samples_resolve.frag``), into the frame's colour.

How a ray cast pass reaches each sample (:class:`Sampling`):

``shade`` (GL 4.0 or ``ARB_sample_shading``)
    one draw; the fragment shader reads ``gl_SamplePosition``, so it runs once
    per covered sample (``SAMPLES`` in common/camera.glsl).
``mask``
    one draw per sample, the GL sample mask (GL 3.2) letting through sample
    k alone and the shader casting through its position (``SAMPLE_PASS``).
    The compute splat path always draws so (its depth pass runs per pixel,
    not per fragment: N passes over the set, each exact for its sample), and
    every ray cast pass does where the context lacks sample shading.

Both give the same bits per sample (tests/test_samples.py holds them to it).
"""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from ..errors import InputError

SHADE, MASK = "shade", "mask"

RESOLVE = ("passes/background.vert", "passes/samples_resolve.frag")
COMPOSITE = ("passes/background.vert", "passes/samples_composite.frag")


@dataclass(frozen=True)
class Sampling:
    """How the multisampled colour pass reaches each of its samples (module docstring).

    count : samples per pixel
    positions : (count, 2) each sample's position in its pixel, window axes (y up), in [0, 1),
        as GL places them (``glGetMultisamplefv``)
    mode : ``shade`` or ``mask`` (the ray cast passes without a per-sample fragment shader)
    """

    count: int
    positions: tuple[tuple[float, float], ...]
    mode: str

    def offsets(self) -> np.ndarray:
        """(count, 2) the samples' offsets from their pixel's centre, image axes (x right, y down),
        in pixels: ``Camera.world_rays(offset)`` casts the twin's rays through them."""
        p = np.asarray(self.positions, dtype=np.float64)
        return np.stack([p[:, 0] - 0.5, 0.5 - p[:, 1]], axis=1)


def supported_counts(limits) -> tuple[int, ...]:
    """The sample counts a frame can have on this context: 1 and every count its colour and
    depth formats multisample at (:attr:`~gpuobjects.gl.device.Limits.sample_counts`)."""
    return tuple(sorted({1, *limits.sample_counts}))


def check_samples(samples: int, limits, **where) -> None:
    """Refuse a sample count this context cannot draw (exit 2), naming what it can."""
    counts = supported_counts(limits)
    if samples in counts:
        return
    said = ", ".join(str(n) for n in counts[:-1]) + f" or {counts[-1]}" if len(counts) > 1 else str(counts[0])
    if samples > max(counts):
        message = (f"{samples} samples per pixel exceed this GL context's limit of {max(counts)} "
                   f"(GL_MAX_SAMPLES; {limits.renderer}); it draws {said}")
    else:
        message = f"this GL context ({limits.renderer}) draws frames of {said} samples per pixel, not {samples}"
    raise InputError(message, key=where.pop("key", "samples"), **where)


class MultisampleTarget:
    """The colour pass of a frame of N samples: RGBA32F colour and 32-bit float depth, N
    samples each (the object id, normals and the frame's depth come from its frame of one
    sample, :class:`~gpuobjects.gl.frame.RenderTarget`)."""

    def __init__(self, ctx: moderngl.Context, raw, width: int, height: int, samples: int, mode: str):
        self.ctx = ctx
        self.raw = raw
        self.size = (width, height)
        self.samples = samples
        self.color = ctx.texture(self.size, 4, dtype="f4", samples=samples)
        self.depth = ctx.depth_texture(self.size, samples=samples)
        raw.make_depth_float32_multisample(self.depth, samples)
        from .frame import attached

        self.fbo = attached(ctx, [self.color], self.depth, f"a {width} x {height} frame of {samples} samples "
                            "per pixel", width * height * samples * (16 + 4),
                            "render it smaller or with fewer samples")
        self.fbo.use()
        count = raw.framebuffer_samples()
        if count != samples:
            self.release()
            raise RuntimeError(f"asked GL for {samples} samples per pixel and got {count}")
        self.sampling = Sampling(samples, tuple(raw.sample_position(i) for i in range(samples)), mode)

    def memory_bytes(self) -> int:
        w, h = self.size
        return w * h * self.samples * (16 + 4)

    def clear(self, background, depth: float) -> None:
        self.fbo.use()
        r, g, b = background
        self.fbo.clear(r, g, b, 0.0, depth=depth)

    def resolve(self, programs, vaos, into: moderngl.Framebuffer) -> None:
        """The box filter over the samples, in linear space, into ``into`` (the frame's colour
        alone)."""
        program = programs.get(*RESOLVE, {"SAMPLES_RESOLVED": self.samples})
        into.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)
        self.color.use(0)
        program.set(u_samples=0)
        vaos.get(program, []).render(moderngl.TRIANGLES, vertices=3)

    def composite(self, programs, vaos, into: moderngl.Framebuffer, plate, camera) -> None:
        """Per sample the nearer of this frame and ``plate`` (:class:`Plate`), then the box
        filter, into ``into`` (``passes/samples_composite.frag``)."""
        defines = {"SAMPLES_RESOLVED": self.samples, **({"DEPTH_FORWARD": None} if camera.depth_forward else {})}
        program = programs.get(*COMPOSITE, defines)
        into.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)
        self.color.use(0)
        self.depth.use(1)
        plate.color.use(2)
        plate.depth.use(3)
        program.set(u_samples=0, u_sample_depth=1, u_plate=2, u_plate_depth=3, u_depth_clear=float(camera.depth_clear))
        vaos.get(program, []).render(moderngl.TRIANGLES, vertices=3)

    def release(self) -> None:
        self.fbo.release()
        self.color.release()
        self.depth.release()


class Plate:
    """Another renderer's frame on the GPU, for compositing per sample: its linear RGBA and
    its depth in this frame's window mapping (``camera.depth_clear`` where empty)."""

    def __init__(self, ctx: moderngl.Context, color: np.ndarray, window_depth: np.ndarray):
        h, w = window_depth.shape
        self.color = ctx.texture((w, h), 4, np.ascontiguousarray(color[::-1], dtype=np.float32).tobytes(), dtype="f4")
        self.depth = ctx.texture((w, h), 1, np.ascontiguousarray(window_depth[::-1], dtype=np.float32).tobytes(),
                                 dtype="f4")
        for t in (self.color, self.depth):
            t.filter = (moderngl.NEAREST, moderngl.NEAREST)

    def release(self) -> None:
        self.color.release()
        self.depth.release()


__all__ = ["MASK", "MultisampleTarget", "Plate", "SHADE", "Sampling", "check_samples", "supported_counts"]
