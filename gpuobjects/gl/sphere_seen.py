"""The spheres each frame of a splat path shows, listed for the next frame of
the same size (``passes/spheres_seen.comp``): two-phase occlusion culling, for
:class:`~gpuobjects.gl.sphere_splat.SplatPath`. What was in front a frame ago
mostly still is, so the next frame casts those spheres first, unculled, and the
rest against the tight tiles they leave; the frame is the same either way."""

from __future__ import annotations

from .device import Buffers, Device
from .view import EMPTY_LIST, View


class ShownSpheres:
    """Per frame size, two lists of the spheres a frame showed and their bits, one pair
    written while the other, the last frame's, is read."""

    SEEN = "passes/spheres_seen.comp"
    SEEN_ROWS = 16
    """Pixels of a column per invocation of ``passes/spheres_seen.comp`` (8: 1.24 ms on the
    molecule; 16: 1.02; 32: 1.05)."""

    def __init__(self, device: Device, buffers: Buffers, count: int):
        self.device = device
        self.store = buffers
        self.count = count
        self.sizes: dict[tuple[int, int], dict] = {}

    def buffers(self, size: tuple[int, int]) -> dict:
        """The lists of one frame size (16 bytes of header, 4 per entry: a sphere is listed
        once, for a pixel of its own, so at most ``min(spheres, pixels)``), their bits, and
        ``last``: which pair the last frame wrote (None before the first)."""
        if size not in self.sizes:
            capacity = min(self.count, size[0] * size[1])
            words = -(-self.count // 32)
            self.sizes[size] = {"lists": [self.store.reserve(16 + 4 * capacity) for _ in range(2)],
                                "bits": [self.store.reserve(4 * words) for _ in range(2)], "last": None}
        return self.sizes[size]

    def record(self, view: View, seen: dict, rect) -> None:
        """List the spheres this frame's pixels (within ``rect``, None: all) hold, each once,
        into the pair the last frame did not write."""
        cam = view.camera
        write = 0 if seen["last"] is None else 1 - seen["last"]
        lst, bits = seen["lists"][write], seen["bits"][write]
        lst.write(EMPTY_LIST)
        self.device.raw.fill_buffer(bits, 0)
        lst.bind_to_storage_buffer(11)
        bits.bind_to_storage_buffer(12)
        x, y, w, h = rect if rect is not None else (0, 0, cam.width, cam.height)
        program = self.device.programs.compute(self.SEEN, {**view.defines, "SEEN_ROWS": self.SEEN_ROWS})
        program.set(u_resolution=view.uniforms["u_resolution"], u_rect=(x, y, w, h))
        ctx = self.device.ctx
        ctx.memory_barrier()
        program.prog.run(max(-(-(w * -(-h // self.SEEN_ROWS)) // 64), 1))
        ctx.memory_barrier()
        seen["last"] = write
