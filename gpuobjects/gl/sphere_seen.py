"""The spheres each frame of a splat path shows, listed for the next frame of
the same size by the resolve as it shades them (``SEEN_RECORD``,
``passes/spheres_resolve.frag``): two-phase occlusion culling, for
:class:`~gpuobjects.gl.sphere_splat.SplatPath`. What was in front a frame ago
mostly still is, so the next frame casts those spheres first, unculled, and the
rest against the tight tiles they leave; the frame is the same either way."""

from __future__ import annotations

from .device import Buffers, Device
from .view import EMPTY_LIST


class ShownSpheres:
    """Per frame size, two lists of the spheres a frame showed and their bits, one pair
    written while the other, the last frame's, is read."""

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

    def begin(self, seen: dict) -> int:
        """Clear and bind (at 11 and 12) the pair the last frame did not write, for the resolve to
        record this frame's spheres into (``SEEN_RECORD``, ``passes/spheres_resolve.frag``);
        returns it, for :meth:`end`."""
        write = 0 if seen["last"] is None else 1 - seen["last"]
        lst, bits = seen["lists"][write], seen["bits"][write]
        lst.write(EMPTY_LIST)
        self.device.raw.fill_buffer(bits, 0)
        lst.bind_to_storage_buffer(11)
        bits.bind_to_storage_buffer(12)
        self.device.ctx.memory_barrier()
        return write

    @staticmethod
    def end(seen: dict, written: int) -> None:
        """The pair :meth:`begin` bound (``written``) is now the last frame's."""
        seen["last"] = written
