"""The GLSL chunks generated from Python declarations, served to the shader
library under their include names (``gpuobjects.gl.shaders.ShaderLibrary``):

* ``<generated/constants.glsl>``: the constants both sides use
  (:data:`gpuobjects.primitives.layout.GPU_CONSTANTS`);
* ``<layout/<name>.glsl>``: a kind's struct and ``unpack_<name>`` from its
  :class:`~gpuobjects.primitives.layout.Layout` (and ``<layout/<name>_flatten.glsl>``,
  the inverse, for the layout's round-trip test);
* ``<generated/implicit/<key>.glsl>``: the functions of a set of implicit surfaces'
  expressions (:mod:`gpuobjects.primitives.implicit_expr`), made as the objects are;
* ``<generated/csg_leaves.glsl>``: ``CSG_FOR_EACH_TYPE(RUN)``, one loop per
  leaf kind of the registry (:data:`gpuobjects.primitives.kinds.CSG_KINDS`)
  whose ``CSG_HAS_<TYPE>`` the program's prefix defines.

Nothing here is text replacement inside a shipped chunk: each is a whole
chunk, and the assembler resolves its ``#ifdef`` s like any other's.
"""

from __future__ import annotations

import functools

from . import implicit_expr
from .kinds import CSG_KINDS, PRIMITIVES
from .layout import constants_glsl

PREFIXES = ("generated/", "layout/")
"""Include names under these folders are generated, never read from ``shaders/``."""


def csg_leaves_glsl() -> str:
    lines = ["// Generated from CSG_KINDS (gpuobjects/primitives/kinds.py): do not edit.",
             "// Leaves are ordered by kind: CSG_<TYPE>_BEGIN <= leaf < CSG_<TYPE>_END. One loop per kind",
             "// present calls that kind's code alone; a per-leaf dispatch on the type would run every",
             "// kind's code masked on SIMD lanes.",
             "#define CSG_FOR_EACH_TYPE(RUN) " + " ".join(f"RUN_{k.TYPE.upper()}(RUN)" for k in CSG_KINDS)]
    for kind in CSG_KINDS:
        t, name = kind.TYPE.upper(), kind.LAYOUT.name
        lines += [f"#ifdef CSG_HAS_{t}",
                  f"#define RUN_{t}(RUN) RUN(CSG_{t}_BEGIN, CSG_{t}_END, hits_{name}, unpack_{name})",
                  "#else", f"#define RUN_{t}(RUN)", "#endif"]
    return "\n".join(lines) + "\n"


def chunk(name: str) -> str | None:
    """The text of generated chunk ``name``, or None where no such chunk exists."""
    if name.startswith(implicit_expr.PREFIX):       # made as implicit objects are (implicit_expr.register)
        return implicit_expr.CHUNKS.get(name)
    return _static_chunk(name)


@functools.cache
def _static_chunk(name: str) -> str | None:
    if name == "generated/constants.glsl":
        return constants_glsl()
    if name == "generated/csg_leaves.glsl":
        return csg_leaves_glsl()
    if name.startswith("layout/") and name.endswith(".glsl"):
        layouts = {kind.LAYOUT.name: kind.LAYOUT for kind in PRIMITIVES}
        stem = name[len("layout/"):-len(".glsl")]
        if stem.endswith("_flatten") and stem[:-len("_flatten")] in layouts:
            return layouts[stem[:-len("_flatten")]].flatten_glsl()
        layout = layouts.get(stem)
        return None if layout is None else layout.glsl()
    return None


def names() -> list[str]:
    """Every generated chunk's include name."""
    return ["generated/constants.glsl", "generated/csg_leaves.glsl",
            *(f"layout/{kind.LAYOUT.name}.glsl" for kind in PRIMITIVES)]


__all__ = ["PREFIXES", "chunk", "csg_leaves_glsl", "names"]
