"""A primitive's GPU parameters, declared once: the packing and the GLSL side.

A kind declares its parameters as a :class:`Layout`, a list of named,
typed :class:`Slot` s. From it come both

* the packing, :meth:`Layout.pack`: ``PRIM_VEC4S`` x 4 rows from named
  float64 values (view space, formed on the CPU), uploaded as ``uniform vec4
  u_prim[PRIM_VEC4S]`` (one primitive) or as a CSG leaf's row, cast to
  float32 once, or kept float64 for a pass that casts in double;
* the GLSL struct and its ``unpack_<name>(vec4 p[PRIM_VEC4S])``, generated
  into the chunk ``<layout/<name>.glsl>`` (:meth:`Layout.glsl`), which the
  primitive's own chunk ``shaders/primitives/<name>.glsl`` includes.

Slots are placed in order, each in the first ``vec4`` row from the current
one that has room for it (a ``vec3`` and a ``float`` share a row); an array
slot takes one place per element. ``bool`` and ``int`` are stored as floats
(0/1, whole numbers) and converted by the unpack.

The constants Python and GLSL share (:data:`GPU_CONSTANTS`) are generated
into ``<generated/constants.glsl>`` the same way, so neither side can drift
from the other (docs/architecture.md, "One place per primitive").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PRIM_VEC4S = 12
"""``vec4`` rows of one primitive's parameters (``u_prim`` and a CSG leaf's row)."""

CSG_ROW = 16
"""``vec4`` per row of the CSG uniform buffer: a header, two of material, then ``PRIM_VEC4S`` of parameters."""
CSG_PARAMS_AT = 3
"""Where a CSG leaf's parameters start in its row."""

GPU_CONSTANTS = {"PRIM_VEC4S": PRIM_VEC4S, "CSG_ROW": CSG_ROW, "CSG_PARAMS_AT": CSG_PARAMS_AT}
"""Every constant both sides use, written into ``<generated/constants.glsl>``."""

_SIZES = {"float": 1, "int": 1, "bool": 1, "vec2": 2, "vec3": 3, "vec4": 4}
_SWIZZLE = "xyzw"
_DOUBLE = {"float": "double", "vec2": "dvec2", "vec3": "dvec3", "vec4": "dvec4", "int": "int", "bool": "bool"}


@dataclass(frozen=True)
class Slot:
    """One parameter: its GLSL ``name`` and ``type`` (float, int, bool, vec2..vec4),
    ``count`` elements (an array when > 1), and what it holds (a comment in the GLSL)."""

    name: str
    type: str
    count: int = 1
    doc: str = ""

    def __post_init__(self):
        if self.type not in _SIZES:
            raise ValueError(f"slot {self.name!r}: unknown type {self.type!r}")

    @property
    def size(self) -> int:
        return _SIZES[self.type]

    def declaration(self, double: bool = False) -> str:
        kind = _DOUBLE[self.type] if double else self.type
        return f"{kind} {self.name}" + (f"[{self.count}]" if self.count > 1 else "") + ";"


class Layout:
    """The GPU parameters of one primitive kind.

    Parameters
    ----------
    name : str
        The kind's GLSL name: the chunk ``primitives/<name>.glsl``, the functions
        ``unpack_<name>``, ``intersect_<name>``, ``hits_<name>`` ... and the generated
        chunks ``<layout/<name>.glsl>`` and ``<generated/casts/<name>.glsl>``
    struct : str
        The GLSL struct's name.
    slots : sequence of Slot
    """

    def __init__(self, name: str, struct: str, *slots: Slot):
        self.name = name
        self.struct = struct
        self.slots = tuple(slots)
        names = [s.name for s in self.slots]
        if len(set(names)) != len(names):
            raise ValueError(f"layout {name}: a slot name is given twice")
        self.places: dict[str, list[tuple[int, int]]] = {}
        used = [0] * PRIM_VEC4S            # components taken in each row
        row = 0
        for slot in self.slots:
            places = []
            for _ in range(slot.count):
                r = row
                while r < PRIM_VEC4S and used[r] + slot.size > 4:
                    r += 1
                if r == PRIM_VEC4S:
                    raise ValueError(f"layout {name}: the slots need more than {PRIM_VEC4S} vec4")
                places.append((r, used[r]))
                used[r] += slot.size
                row = r
            self.places[slot.name] = places
        self.rows = max(r for places in self.places.values() for r, _ in places) + 1

    def pack(self, **values) -> np.ndarray:
        """``PRIM_VEC4S`` x 4 float64 rows from float64 values by slot name (a slot not
        given is zero): uploaded as they are to a pass that casts in double, cast to
        float32 once by any other (the uniform's own type)."""
        unknown = set(values) - set(self.places)
        if unknown:
            raise KeyError(f"layout {self.name} has no slot {', '.join(sorted(unknown))}")
        out = np.zeros((PRIM_VEC4S, 4), dtype=np.float64)
        for slot in self.slots:
            if slot.name not in values:
                continue
            v = np.asarray(values[slot.name], dtype=np.float64).reshape(slot.count, slot.size)
            for (r, c), element in zip(self.places[slot.name], v):
                out[r, c:c + slot.size] = element
        return out

    def _read(self, slot: Slot, row: int, col: int) -> str:
        swizzle = _SWIZZLE[col:col + slot.size]
        value = f"p[{row}]" if slot.size == 4 else f"p[{row}].{swizzle}"
        if slot.type == "bool":
            return f"{value} != 0.0"
        if slot.type == "int":
            return f"int({value})"
        return value

    def flatten_glsl(self) -> str:
        """``flatten_<name>(s, p)``: the struct packed back into its rows (the inverse of the
        unpack, generated into ``<layout/<name>_flatten.glsl>``: the layout's round-trip test,
        tests/test_protocol.py, runs the two on the GPU)."""
        lines = [f"// Generated from the Layout of '{self.name}' (gpuobjects/primitives/layout.py): do not edit.",
                 f"#include <layout/{self.name}.glsl>", "#include <common/real.glsl>", "",
                 f"void flatten_{self.name}({self.struct} s, out real4 p[PRIM_VEC4S]) {{",
                 "    for (int i = 0; i < PRIM_VEC4S; ++i) p[i] = real4(0.0);"]
        for slot in self.slots:
            for k, (r, c) in enumerate(self.places[slot.name]):
                value = f"s.{slot.name}" + (f"[{k}]" if slot.count > 1 else "")
                if slot.type == "bool":
                    value = f"({value} ? 1.0 : 0.0)"
                elif slot.type == "int":
                    value = f"real({value})"
                target = f"p[{r}]" if slot.size == 4 else f"p[{r}].{_SWIZZLE[c:c + slot.size]}"
                lines.append(f"    {target} = {value};")
        lines += ["}", ""]
        return "\n".join(lines)

    def glsl(self) -> str:
        """The generated chunk: the struct and its unpack function, in float and, under
        ``PRECISE`` (a stage that casts in double, common/real.glsl), in double from
        ``dvec4`` rows: the same slots, the same places."""
        lines = [f"// Generated from the Layout of '{self.name}' (gpuobjects/primitives/layout.py): do not edit.",
                 "#include <generated/constants.glsl>", "", "#ifdef PRECISE"]
        lines += self._struct_and_unpack(double=True)
        lines += ["#else"]
        lines += self._struct_and_unpack(double=False)
        lines += ["#endif", ""]
        return "\n".join(lines)

    def _struct_and_unpack(self, double: bool) -> list[str]:
        lines = [f"struct {self.struct} {{"]
        for slot in self.slots:
            lines.append(f"    {slot.declaration(double)}" + (f"  // {slot.doc}" if slot.doc else ""))
        row = "dvec4" if double else "vec4"
        lines += ["};", "", f"{self.struct} unpack_{self.name}({row} p[PRIM_VEC4S]) {{", f"    {self.struct} s;"]
        for slot in self.slots:
            for k, (r, c) in enumerate(self.places[slot.name]):
                target = f"s.{slot.name}" + (f"[{k}]" if slot.count > 1 else "")
                lines.append(f"    {target} = {self._read(slot, r, c)};")
        lines += ["    return s;", "}"]
        return lines


def constants_glsl() -> str:
    """The generated chunk ``<generated/constants.glsl>``."""
    lines = ["// Generated from GPU_CONSTANTS (gpuobjects/primitives/layout.py): do not edit."]
    lines += [f"#define {name} {value}" for name, value in GPU_CONSTANTS.items()]
    return "\n".join(lines) + "\n"


__all__ = ["CSG_PARAMS_AT", "CSG_ROW", "GPU_CONSTANTS", "Layout", "PRIM_VEC4S", "Slot", "constants_glsl"]
