"""USD stages in and out (docs/usd.md).

:func:`gpuobjects.usd.read.read_stage` reads a stage (``.usda``, ``.usdc``,
``.usd``, ``.usdz``) into the :class:`~gpuobjects.scene.Scene` a TOML file
makes, its implicit prims as GPU Objects exactly (:mod:`gpuobjects.usd.shapes`);
:func:`gpuobjects.usd.write.export_scene` writes a scene out as ``.usda``.
USD itself (usd-core's ``pxr``) is imported only by those two modules, when a
stage is read or written: importing this package, or rendering a TOML scene,
loads none of it.
"""

from __future__ import annotations

USD_SUFFIXES = (".usda", ".usdc", ".usd", ".usdz")
"""The file names :func:`gpuobjects.scene.load_scene` reads as USD stages."""


def is_stage(path) -> bool:
    """``path`` names a USD stage (by its suffix)."""
    return str(path).lower().endswith(USD_SUFFIXES)


__all__ = ["USD_SUFFIXES", "is_stage"]
