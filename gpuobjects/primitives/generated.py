"""The GLSL chunks generated from Python declarations, served to the shader
library under their include names (``gpuobjects.gl.shaders.ShaderLibrary``):

* ``<generated/constants.glsl>``: the constants both sides use
  (:data:`gpuobjects.primitives.layout.GPU_CONSTANTS`);
* ``<layout/<name>.glsl>``: a kind's struct and ``unpack_<name>`` from its
  :class:`~gpuobjects.primitives.layout.Layout` (and ``<layout/<name>_flatten.glsl>``,
  the inverse, for the layout's round-trip test);
* ``<generated/casts/<name>.glsl>``: for a kind that gives every crossing (``hits_<name>``),
  its ``intersect_<name>`` and ``spans_<name>`` over them (:func:`casts_glsl`);
* ``<generated/implicit/<key>.glsl>``: the functions of a set of implicit surfaces'
  expressions (:mod:`gpuobjects.primitives.implicit_expr`), made as the objects are;
* ``<generated/csg_leaves.glsl>``: ``CSG_FOR_EACH_TYPE(RUN)``, one loop per
  leaf kind of the registry (:data:`gpuobjects.primitives.kinds.CSG_KINDS`)
  whose ``CSG_HAS_<TYPE>`` the program's prefix defines;
* ``<generated/occluders.glsl>``: the same for exact shadows' occluders, every analytic
  kind (``OCC_HAS_<TYPE>``, ``OCC_<TYPE>_BEGIN``/``_END``), with the kinds' chunks;
* ``<generated/shadow_uniforms.glsl>`` and ``<generated/shadow_apply.glsl>``: the
  uniforms and the visibility of each shadowed light ``k`` below
  :data:`gpuobjects.lighting.MAX_SHADOWED_LIGHTS` whose ``SHADOW_<k>`` the prefix defines
  (lighting/shadows.glsl, gpuobjects/gl/shadows.py).

Nothing here is text replacement inside a shipped chunk: each is a whole
chunk, and the assembler resolves its ``#ifdef`` s like any other's.
"""

from __future__ import annotations

import functools

from ..lighting import MAX_SHADOWED_LIGHTS
from . import implicit_expr
from .kinds import CSG_KINDS, PRIMITIVES
from .layout import constants_glsl

PREFIXES = ("generated/", "layout/")
"""Include names under these folders are generated, never read from ``shaders/``."""


def csg_leaves_glsl() -> str:
    lines = ["// Generated from CSG_KINDS (gpuobjects/primitives/kinds.py): do not edit.",
             "// Leaves are ordered by kind: CSG_<TYPE>_BEGIN <= leaf < CSG_<TYPE>_END. One loop per kind",
             "// present calls that kind's code alone; a per-leaf dispatch on the type would run every",
             "// kind's code masked on SIMD lanes. ROWS: the vec4 rows of PRIM_VEC4S the kind's layout uses",
             "// (the rest are never read, so never fetched).",
             "#define CSG_FOR_EACH_TYPE(RUN) " + " ".join(f"RUN_{k.TYPE.upper()}(RUN)" for k in CSG_KINDS)]
    for kind in CSG_KINDS:
        t, name = kind.TYPE.upper(), kind.LAYOUT.name
        lines += [f"#ifdef CSG_HAS_{t}",
                  f"#define RUN_{t}(RUN) RUN(CSG_{t}_BEGIN, CSG_{t}_END, hits_{name}, unpack_{name}, "
                  f"{kind.LAYOUT.rows})",
                  "#else", f"#define RUN_{t}(RUN)", "#endif"]
    return "\n".join(lines) + "\n"


def _occluder_kind(prefix: str, kind, args: str) -> list[str]:
    """One kind's block of ``<generated/occluders.glsl>``: under ``<prefix>_HAS_<TYPE>`` its chunk
    (the implicit surface's, the frame's of every expression) and ``<prefix>_RUN_<TYPE>(RUN)``
    calling RUN with ``args``; else an empty RUN."""
    t, name = kind.TYPE.upper(), kind.LAYOUT.name
    chunk = implicit_expr.SET_CHUNK if name == "implicit" else f"primitives/{name}.glsl"
    return [f"#ifdef {prefix}_HAS_{t}", f"#include <{chunk}>", f"#define {prefix}_RUN_{t}(RUN) RUN({args})",
            "#else", f"#define {prefix}_RUN_{t}(RUN)", "#endif"]


def occluders_glsl() -> str:
    from .csg import LEAF_TYPES

    lines = ["// Generated from PRIMITIVES (gpuobjects/primitives/kinds.py): do not edit.",
             "// Exact shadows' occluders are ordered by kind: OCC_<TYPE>_BEGIN <= k < OCC_<TYPE>_END; one",
             "// loop per kind present (gpuobjects/gl/shadows.py), as CSG's leaves (generated/csg_leaves.glsl),",
             "// with the rows of its layout (ROWS). The implicit surface's chunk is the frame's, of every",
             f"// expression of the scene ({implicit_expr.SET_CHUNK}: the one {implicit_expr.SET_DEFINE} names).",
             "#define OCC_FOR_EACH_TYPE(RUN) " + " ".join(f"OCC_RUN_{k.TYPE.upper()}(RUN)" for k in PRIMITIVES)]
    for kind in PRIMITIVES:
        t, name = kind.TYPE.upper(), kind.LAYOUT.name
        test = "occludes" if kind.OWN_SHADOW_TEST else "intersect"
        lines += _occluder_kind("OCC", kind, f"OCC_{t}_BEGIN, OCC_{t}_END, {test}_{name}, unpack_{name}, "
                                             f"{kind.LAYOUT.rows}")
    lines += ["// CSG objects (shaders/csg/occluder.glsl): their leaves' kinds, dispatched on the leaf's type id",
              "// (gpuobjects/primitives/csg.py: LEAF_TYPES), each kind present with its chunk.",
              "#ifdef OCC_CSG_COUNT",
              "#define OCC_CSG_FOR_EACH_KIND(RUN) " + " ".join(f"OCC_CSG_RUN_{k.TYPE.upper()}(RUN)" for k in CSG_KINDS)]
    for kind in CSG_KINDS:
        name = kind.LAYOUT.name
        lines += _occluder_kind("OCC_CSG", kind, f"{LEAF_TYPES[kind.TYPE]}, hits_{name}, unpack_{name}, "
                                                 f"{kind.LAYOUT.rows}")
    lines += ["#include <csg/occluder.glsl>", "#endif"]
    return "\n".join(lines) + "\n"


def shadow_uniforms_glsl() -> str:
    lines = [f"// Generated for MAX_SHADOWED_LIGHTS = {MAX_SHADOWED_LIGHTS} (gpuobjects/lighting.py): do not edit.",
             "// SHADOW_<k> = the light's index among the lights of Lighting; SHADOW_MAP_<k>: it has a depth",
             "// map (a cube's six faces in a 3 x 2 atlas under SHADOW_CUBE_<k>; another renderer's perspective",
             "// map in OpenGL's depth mapping under SHADOW_PERSPECTIVE_<k>), gpuobjects/gl/shadows.py.",
             "#include <generated/constants.glsl>",
             "#ifdef SHADOW_CUBES", "uniform mat3 u_cube_rotation[6];", "#endif",
             "#ifdef SHADOW_EXACT", "#ifdef SHADOW_PRECISE",
             "// a frame zoomed past float32's rounding: the occluders and the lights' vectors in double",
             "uniform dvec4 u_light_vector_d[NUM_LIGHTS];", "#endif",
             "#ifdef OCC_COUNT", "#ifdef SHADOW_PRECISE", "uniform dvec4 u_occluders[OCC_COUNT * PRIM_VEC4S];",
             "#else", "uniform vec4 u_occluders[OCC_COUNT * PRIM_VEC4S];", "#endif",
             "uniform int u_occluder_ids[OCC_COUNT];      // each occluder's object id", "#endif",
             "#ifdef OCC_CSG_COUNT",
             "// CSG occluders' rows (gpuobjects/primitives/csg.py: Csg.occluder_rows), where each begins, its id",
             "#ifdef SHADOW_PRECISE", "uniform dvec4 u_occluder_csg[OCC_CSG_VEC4S];",
             "#else", "uniform vec4 u_occluder_csg[OCC_CSG_VEC4S];", "#endif",
             "uniform int u_occluder_csg_at[OCC_CSG_COUNT];",
             "uniform int u_occluder_csg_ids[OCC_CSG_COUNT];", "#endif",
             "#ifdef SHADOW_EXACT_LOOP",
             "// several exact lights (SHADOW_EXACT_LOOP of them), tested at one call site: their indices among",
             "// the lights, and their count as a uniform so that the loop is not unrolled",
             "uniform int u_shadow_exact_count;", "uniform int u_shadow_exact_lights[SHADOW_EXACT_LOOP];", "#endif",
             "#endif"]
    for k in range(MAX_SHADOWED_LIGHTS):
        lines += [f"#ifdef SHADOW_MAP_{k}", f"uniform sampler2D u_shadow_map_{k};",
                  f"uniform mat4 u_shadow_from_view_{k};", f"uniform vec4 u_shadow_proj_{k};", "#endif"]
    return "\n".join(lines) + "\n"


def shadow_apply_glsl() -> str:
    lines = [f"// Generated for MAX_SHADOWED_LIGHTS = {MAX_SHADOWED_LIGHTS} (gpuobjects/lighting.py): do not edit.",
             "// Each shadowed light's share of its light at p (view space; dvec3 under SHADOW_PRECISE),",
             "// n facing the eye."]
    for k in range(MAX_SHADOWED_LIGHTS):
        maps = f"u_shadow_map_{k}, u_shadow_from_view_{k}, u_shadow_proj_{k}, float_point(p), n, lv"
        lines += [f"#ifdef SHADOW_{k}", f"float shadow_visibility_{k}(shadow_point p, vec3 n, vec4 lv) {{",
                  "    float v = 1.0;", f"#ifdef SHADOW_MAP_{k}", f"#ifdef SHADOW_CUBE_{k}",
                  f"    v = cube_visibility({maps});", "#else", f"#ifdef SHADOW_PERSPECTIVE_{k}",
                  f"    v = spot_visibility({maps});", "#else", f"    v = map_visibility({maps});",
                  "#endif", "#endif", "#endif", f"#if defined(SHADOW_EXACT_{k}) && !defined(SHADOW_EXACT_LOOP)",
                  f"    if (v > 0.0) v *= exact_visibility(p, n, exact_light(SHADOW_{k}, lv));",
                  "#endif", "    return v;", "}", "#endif"]
    lines += ["", "void apply_shadows(inout Lighting lights, shadow_point p, vec3 n) {"]
    for k in range(MAX_SHADOWED_LIGHTS):
        lines += [f"#ifdef SHADOW_{k}",
                  f"    lights.color[SHADOW_{k}].rgb *= shadow_visibility_{k}(p, n, lights.vector[SHADOW_{k}]);",
                  "#endif"]
    # every call of exact_visibility inlines every occluder's test: with several exact lights, one
    # call in a loop over them instead of one a light (the same products: visibility is 0 or 1, and
    # a light its map left black is skipped, as v > 0 skips it above)
    lines += ["#ifdef SHADOW_EXACT_LOOP",
              "    for (int j = 0; j < u_shadow_exact_count; ++j) {",
              "        int index = u_shadow_exact_lights[j];",
              "        if (lights.color[index].rgb != vec3(0.0))",
              "            lights.color[index].rgb *= exact_visibility(p, n, exact_light(index, lights.vector[index]));",
              "    }", "#endif", "}"]
    return "\n".join(lines) + "\n"


GENERATED = {"generated/occluders.glsl": occluders_glsl, "generated/shadow_uniforms.glsl": shadow_uniforms_glsl,
             "generated/shadow_apply.glsl": shadow_apply_glsl}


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
    if name in GENERATED:
        return GENERATED[name]()
    if name.startswith("layout/") and name.endswith(".glsl"):
        kinds = {kind.LAYOUT.name: kind for kind in PRIMITIVES}
        stem = name[len("layout/"):-len(".glsl")]
        if stem.endswith("_flatten") and stem[:-len("_flatten")] in kinds:
            return kinds[stem[:-len("_flatten")]].LAYOUT.flatten_glsl()
        kind = kinds.get(stem)
        return None if kind is None else kind.LAYOUT.glsl()
    if name.startswith("generated/casts/") and name.endswith(".glsl"):
        kind = {k.LAYOUT.name: k for k in CSG_KINDS}.get(name[len("generated/casts/"):-len(".glsl")])
        return None if kind is None else casts_glsl(kind)
    return None


def casts_glsl(kind) -> str:
    """``<generated/casts/<name>.glsl>``, included by the chunk of a kind that gives every
    crossing (``CSG_LEAF``) after its ``hits_<name>``: what the passes that call a kind by name
    cast from them, ``spans_<name>`` (``hits_spans``) and, unless the chunk writes a cheaper one
    (``OWN_INTERSECT``), ``intersect_<name>`` (``hits_first``: the nearest crossing in range)."""
    name, struct = kind.LAYOUT.name, kind.LAYOUT.struct
    lines = [f"// Generated for the CSG_LEAF kind '{name}' (gpuobjects/primitives/generated.py): do not edit.", ""]
    if not kind.OWN_INTERSECT:
        lines += [f"bool intersect_{name}(RRay r, {struct} s, real2 t_range, out RHit h) {{",
                  f"    return hits_first(hits_{name}(r, s), t_range, h);", "}", ""]
    lines += [f"int spans_{name}(RRay r, {struct} s, out Span spans[2]) {{",
              f"    return hits_spans(hits_{name}(r, s), spans);", "}", ""]
    return "\n".join(lines)


def names() -> list[str]:
    """Every generated chunk's include name."""
    return ["generated/constants.glsl", "generated/csg_leaves.glsl", *GENERATED,
            *(f"layout/{kind.LAYOUT.name}.glsl" for kind in PRIMITIVES),
            *(f"generated/casts/{kind.LAYOUT.name}.glsl" for kind in CSG_KINDS)]


__all__ = ["PREFIXES", "casts_glsl", "chunk", "csg_leaves_glsl", "names"]
