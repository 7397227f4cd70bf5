"""The frame: the colour + depth (+ object id, + normal) attachments every
pass draws into, and its read-back as numpy arrays."""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from ..camera import Camera
from ..errors import InputError
from .context import RawGL


@dataclass
class Frame:
    """One rendered frame (the frame contract, docs/architecture.md), top row first.

    color : (H, W, 4) float32, linear RGBA; A = 1 where something was drawn
    depth : (H, W) float64, camera-space depth (world units along the viewing
        axis), +inf where nothing was drawn
    object_id : (H, W) int32, 0 = nothing, k = ``scene.objects[k - 1]``
    normal : (H, W, 3) float32 world-space outward normal, or None when the
        frame was rendered without normals; NaN where nothing was drawn
    window_depth : (H, W) float32, the raw reversed-Z depth buffer

    At ``camera.samples`` N > 1 the colour (alpha: coverage) is the box filter over N rays
    per pixel; depth, object id and normal stay the pixel centre's (gpuobjects/gl/samples.py).
    """

    color: np.ndarray
    depth: np.ndarray
    object_id: np.ndarray
    normal: np.ndarray | None
    window_depth: np.ndarray
    camera: Camera

    @property
    def coverage(self) -> np.ndarray:
        return self.object_id > 0


class RenderTarget:
    """The GL framebuffer of one frame size.

    Attachments: 0 RGBA32F colour, 1 R32I object id, 2 RGBA32F normal
    (optional), depth GL_DEPTH_COMPONENT32F (reversed Z cleared to 0; forward, cleared to 1, for
    orthographic cameras).
    """

    def __init__(self, ctx: moderngl.Context, raw: RawGL, width: int, height: int, normals: bool = False):
        self.ctx = ctx
        self.raw = raw
        self.size = (width, height)
        self.normals = normals
        self.color = ctx.texture(self.size, 4, dtype="f4")
        self.object_id = ctx.texture(self.size, 1, dtype="i4")
        self.normal = ctx.texture(self.size, 4, dtype="f4") if normals else None
        self.depth = ctx.depth_texture(self.size)
        raw.make_depth_float32(self.depth)
        attachments = [self.color, self.object_id] + ([self.normal] if normals else [])
        self.fbo = attached(ctx, attachments, self.depth, f"a {width} x {height} frame",
                            width * height * (16 + 4 + 4 + (16 if normals else 0)))
        self._color_only = None

    @property
    def color_fbo(self) -> moderngl.Framebuffer:
        """The colour attachment alone (a multisampled frame's colour resolves into it)."""
        if self._color_only is None:
            self._color_only = self.ctx.framebuffer(color_attachments=[self.color])
        return self._color_only

    @property
    def textures(self):
        return [t for t in (self.color, self.object_id, self.normal, self.depth) if t is not None]

    def memory_bytes(self) -> int:
        """Bytes of every attachment, read from the moderngl textures themselves."""
        total = 0
        for t in self.textures:
            w, h = t.size
            total += w * h * t.components * int(t.dtype[1:])
        return total

    def clear(self, background, depth: float = 0.0) -> None:
        """Clear to ``background``, depth to ``depth`` (:attr:`Camera.depth_clear`), ids to 0."""
        self.fbo.use()
        r, g, b = background
        self.fbo.clear(r, g, b, 0.0, depth=depth)
        self.raw.clear_int_attachment(1, 0)

    def read(self, camera: Camera) -> Frame:
        w, h = self.size
        color = _read_rows(self.color, (h, w, 4), np.float32)
        ids = _read_rows(self.object_id, (h, w), np.int32)
        window = _read_rows(self.depth, (h, w), np.float32)
        depth = camera.view_depth(window)
        depth[ids == 0] = np.inf
        normal = None
        if self.normal is not None:
            normal = _read_rows(self.normal, (h, w, 4), np.float32)[:, :, :3]
            normal[ids == 0] = np.nan
        return Frame(color, depth, ids, normal, window, camera)

    def release(self) -> None:
        self.fbo.release()
        if self._color_only is not None:
            self._color_only.release()
        for texture in self.textures:
            texture.release()


def attached(ctx, colors, depth, what: str, bytes_: int, remedy: str = "render it smaller") -> moderngl.Framebuffer:
    """The framebuffer of ``colors`` and ``depth``; where the context cannot make it (llvmpipe on
    the 24 GB development machine makes no texture over 1.5 GiB, a square RGBA32F colour of 10,032
    pixels a side, under its size limit of 16,384), the textures are released and an
    :class:`InputError` on the camera's resolution names the frame and its bytes, in place of
    GL's "framebuffer is not complete"."""
    try:
        return ctx.framebuffer(color_attachments=colors, depth_attachment=depth)
    except moderngl.Error as exc:
        for texture in (*colors, depth):
            texture.release()
        from .sphere_pass import _size

        raise InputError(f"this GL context ({ctx.info.get('GL_RENDERER', 'unknown')}) cannot hold {what}: "
                         f"its attachments ({_size(bytes_)}) make no complete framebuffer ({exc}); "
                         + remedy, where="camera", key="resolution") from None


def _read_rows(texture, shape, dtype) -> np.ndarray:
    """The texture's texels, top row first: read into the array itself and its rows swapped in
    place, so that a frame's read-back holds each attachment once (the bytes GL gave and their
    flipped copy had held it twice, 8 GiB for the colour of a 16384 x 16384 frame)."""
    out = np.empty(shape, dtype=dtype)
    texture.read_into(out)
    row = np.empty_like(out[0])
    top, bottom = 0, len(out) - 1
    while top < bottom:
        row[...] = out[top]
        out[top] = out[bottom]
        out[bottom] = row
        top, bottom = top + 1, bottom - 1
    return out
