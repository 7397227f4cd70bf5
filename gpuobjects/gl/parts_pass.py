"""An object drawn as parts (``DRAWN_BY = "parts"``: a molecule's atoms and bonds): each
part (``obj.parts``) by its own kind's pass, under the object's one id."""

from __future__ import annotations

from .device import Device
from .view import Pass, View


class PartsPass(Pass):
    """The passes of ``obj.parts``, drawn in order with the object's id (composition: no
    pass knows it draws a part)."""

    RAY_CAST = True

    def __init__(self, device: Device, obj, object_id):
        from .passes import PASSES

        super().__init__(device, obj, object_id)
        self.parts = [PASSES[p.DRAWN_BY](device, p, object_id) for p in obj.parts]

    @classmethod
    def memory_need(cls, device: Device, obj, camera, where) -> int:
        from .passes import PASSES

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


__all__ = ["PartsPass"]
