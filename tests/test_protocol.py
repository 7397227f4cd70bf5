"""One primitive, one place: every registered kind implements the whole protocol
(gpuobjects/primitives/base.py), its GPU layout and its GLSL agree, and nothing
in the shipped shaders or in compare writes a kind's knowledge a second time."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np
import pytest

from gpuobjects.primitives import KINDS, OBJECT_TYPES, PRIMITIVES, GpuObject, generated
from gpuobjects.primitives.layout import CSG_PARAMS_AT, CSG_ROW, PRIM_VEC4S
from gpuobjects.resources import shader_dir

# One row per kind: what it is drawn by and whether it may be a CSG leaf. A new kind adds its row;
# the registry and this table must agree (docs/adding-a-primitive.md).
KIND_TABLE = {
    "sphere": ("spheres", True),
    "quadric": ("primitive", True),
    "cylinder": ("primitive", True),
    "cone": ("primitive", True),
    "box": ("primitive", True),
    "parallelepiped": ("primitive", True),
    "tetrahedron": ("primitive", True),
    "circle": ("primitive", False),
    "conic": ("primitive", False),
    "triangle": ("primitive", False),
    "parallelogram": ("primitive", False),
    "capsule": ("primitive", True),
    "torus": ("primitive", True),
    "implicit": ("primitive", True),
    "superquadric": ("primitive", True),
    "spheres": ("spheres", False),
    "cylinders": ("instances", False),
    "ellipsoids": ("instances", False),
    "molecule": ("parts", False),
    "csg": ("csg", False),
}

REQUIRED = ("from_fields", "bounds", "first_hit", "example", "perturbed", "textbook_crossings")
MESH_PATH = ("mesh_levels", "distance")
CSG_LEAF = ("tessellate", "openscad", "contains", "hits")


def implements(kind, name) -> bool:
    """``kind`` gives ``name`` itself or through a base other than GpuObject's stub."""
    return getattr(kind, name) is not getattr(GpuObject, name, None)


def test_the_table_and_the_registry_agree():
    assert {k.TYPE: (k.DRAWN_BY, k.CSG_LEAF) for k in KINDS} == KIND_TABLE
    assert all(OBJECT_TYPES[k.TYPE] is k for k in KINDS)


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.TYPE)
def test_every_kind_implements_the_protocol(kind):
    missing = [n for n in REQUIRED + (MESH_PATH if kind.MESH_LEVELS else ()) + (CSG_LEAF if kind.CSG_LEAF else ())
               if not implements(kind, n)]
    assert not missing, f"{kind.TYPE} lacks {missing}"
    if kind.DRAWN_BY == "primitive":
        assert kind.LAYOUT is not None and (shader_dir() / "primitives" / f"{kind.LAYOUT.name}.glsl").is_file()
        assert isinstance(kind.bound_vertices, int) or isinstance(type(kind).__dict__.get("bound_vertices"), property) \
            or "bound_vertices" in kind.__dict__


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.TYPE)
def test_every_example_is_a_working_shape(kind):
    """Each variant (and the near-degenerate form) builds, has finite bounds, is hit by the twin
    where rays aim at it, lies at distance 0 from its own twin hits, and is rounded and cast by
    the naive formulas without error."""
    from gpuobjects.compare import textbook

    forms = [(v, False) for v in kind.EXAMPLES] + ([("", True)] if kind.DEGENERATE else [])
    for variant, degenerate in forms:
        obj = kind.example(variant, degenerate=degenerate)
        lo, hi = obj.bounds()
        assert np.all(np.isfinite(lo)) and np.all(lo < hi + 1e-30)
        center, size = 0.5 * (lo + hi), 0.5 * np.linalg.norm(hi - lo)
        face = obj.flat_face()
        towards = face[1] if face is not None else np.array([0.3, 0.5, 0.8]) / np.linalg.norm([0.3, 0.5, 0.8])
        rng = np.random.default_rng(0)
        near = face[0] if face is not None else center
        if degenerate:          # a sliver, a sheet or a needle: aim at the point the stress matrix zooms into
            focus = obj.degenerate_focus()
            near = focus[0] if focus is not None else near
            targets = near + 1e-8 * size * rng.uniform(-1, 1, (32, 3))
        else:
            targets = near + 0.3 * (hi - lo) * rng.uniform(-1, 1, (32, 3))
        origins = targets + 4.0 * size * towards
        dirs = targets - origins
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        t, n, _ = obj.first_hit(origins, dirs, np.zeros(32), np.full(32, np.inf))
        hit = np.isfinite(t)
        assert hit.sum() >= 4, (kind.TYPE, variant, degenerate)
        assert np.allclose(np.linalg.norm(n[hit], axis=1), 1.0)
        if kind.MESH_LEVELS:
            # at the apex of a cone or on a needle the hit's double root carries sqrt(eps) of the size
            p = origins[hit] + t[hit, None] * dirs[hit]
            assert np.all(obj.distance(p) <= (1e-7 if degenerate else 1e-9) * size), (kind.TYPE, variant)
        moved = obj.perturbed(origins[0], np.random.default_rng(1), 2.0 ** -24)
        assert type(moved) is kind and moved is not obj
        if not degenerate:      # (where the naive float32 formulas may well miss: the stress matrix's point)
            naive = textbook.first_hit(obj, origins, dirs, np.zeros(32), np.full(32, np.inf), textbook.FLOAT32)
            assert np.isfinite(naive).sum() >= 2, (kind.TYPE, variant)


@pytest.mark.parametrize("kind", [k for k in KINDS if k.MESH_LEVELS], ids=lambda k: k.TYPE)
def test_mesh_levels_are_coarse_to_fine_and_close_to_the_surface(kind):
    from gpuobjects.primitives.meshing import geometric_error

    obj = kind.example(kind.EXAMPLES[0])
    levels = obj.mesh_levels()
    tris = [len(m.faces) for _, m in levels]
    assert len(levels) >= 6 and tris == sorted(tris) and tris[0] < tris[-1], tris
    lo, hi = obj.bounds()
    size = np.linalg.norm(hi - lo)
    # a level of about 5,000 triangles lies within 2 % of the size of the surface
    name, mesh = min(levels, key=lambda lv: abs(np.log(len(lv[1].faces) / 5000)))
    assert geometric_error(obj, mesh, samples=2000)[0] <= 0.02 * size, name


@pytest.mark.parametrize("kind", [k for k in KINDS if k.CSG_LEAF], ids=lambda k: k.TYPE)
def test_csg_leaves_tessellate_closed_and_write_openscad(kind):
    obj = kind.example(kind.EXAMPLES[0])
    mesh = obj.tessellate(32)
    assert mesh.is_watertight and mesh.volume > 0.0
    inside = obj.contains(mesh.vertices.mean(axis=0)[None])
    assert inside.shape == (1,)
    try:
        text = obj.openscad(32)
    except NotImplementedError as exc:          # OpenSCAD lacks the form (a quadric clipped to a box)
        assert "OpenSCAD has no" in str(exc)
    else:
        assert text.endswith(";") and "$fn = 32" in text or "polyhedron" in text or "cube" in text


# -- the layout and its GLSL ---------------------------------------------------------------------
def test_shipped_shaders_hold_no_struct_unpack_or_constant_a_layout_generates():
    texts = {p: p.read_text() for p in shader_dir().rglob("*") if p.suffix in (".glsl", ".vert", ".frag", ".comp")}
    for kind in PRIMITIVES:
        name, struct = kind.LAYOUT.name, kind.LAYOUT.struct
        for path, text in texts.items():
            assert not re.search(rf"\bstruct\s+{struct}\s*{{", text), f"{path} declares {struct} by hand"
            assert f"unpack_{name}(vec4" not in text, f"{path} writes unpack_{name} by hand"
    for path, text in texts.items():
        for constant in ("PRIM_VEC4S", "CSG_ROW", "CSG_PARAMS_AT"):
            assert not re.search(rf"#\s*define\s+{constant}\b", text), f"{path} defines {constant}"
    assert f"#define PRIM_VEC4S {PRIM_VEC4S}" in generated.chunk("generated/constants.glsl")
    assert f"#define CSG_ROW {CSG_ROW}" in generated.chunk("generated/constants.glsl")
    assert f"#define CSG_PARAMS_AT {CSG_PARAMS_AT}" in generated.chunk("generated/constants.glsl")


def test_csg_dispatch_is_generated_for_every_leaf_kind():
    text = generated.chunk("generated/csg_leaves.glsl")
    for kind in (k for k in PRIMITIVES if k.CSG_LEAF):
        assert f"hits_{kind.LAYOUT.name}, unpack_{kind.LAYOUT.name}" in text
    csg = (shader_dir() / "csg" / "csg.glsl").read_text()
    assert not re.search(r"RUN_[A-Z]+\(RUN\) RUN\(", csg), "csg.glsl runs a leaf kind by hand"


def test_each_chunk_writes_its_hits_and_the_casts_over_them_come_generated():
    """A CSG leaf kind's chunk writes ``hits_<name>`` and includes ``<generated/casts/<name>.glsl>``
    after it, and no shipped shader writes that chunk's ``spans_<name>``, nor its
    ``intersect_<name>`` unless the kind declares its own (``OWN_INTERSECT``); every other kind's
    chunk writes ``intersect_<name>`` itself. The casts' text is what the passes call."""
    texts = {p: p.read_text() for p in shader_dir().rglob("*") if p.suffix in (".glsl", ".vert", ".frag", ".comp")}
    for kind in PRIMITIVES:
        name, struct = kind.LAYOUT.name, kind.LAYOUT.struct
        chunk = (shader_dir() / "primitives" / f"{name}.glsl").read_text()
        written = {fn for fn in ("hits", "intersect", "spans")
                   if re.search(rf"^\w+ {fn}_{name}\(RRay r, {struct} \w+", chunk, re.M)}
        elsewhere = [(p, fn) for p, text in texts.items() for fn in ("intersect", "spans")
                     if p.name != f"{name}.glsl" and re.search(rf"^\w+ {fn}_{name}\(", text, re.M)]
        assert not elsewhere, f"{elsewhere} write {name}'s casts outside its chunk"
        include = f"#include <generated/casts/{name}.glsl>"
        if kind.CSG_LEAF:
            assert written == ({"hits", "intersect"} if kind.OWN_INTERSECT else {"hits"}), (name, written)
            assert chunk.index(include) > chunk.index(f"Hits hits_{name}("), name
            casts = generated.chunk(f"generated/casts/{name}.glsl")
            assert f"return hits_spans(hits_{name}(r, s), spans);" in casts
            assert (f"bool intersect_{name}(" in casts) != kind.OWN_INTERSECT, name
        else:
            assert written == {"intersect"} and include not in chunk, (name, written)
            assert not kind.OWN_INTERSECT and generated.chunk(f"generated/casts/{name}.glsl") is None, name


def _random_values(layout, rng):
    values = {}
    for slot in layout.slots:
        shape = (slot.count, slot.size)
        if slot.type == "bool":
            values[slot.name] = rng.integers(0, 2, shape).astype(np.float64)
        elif slot.type == "int":
            values[slot.name] = rng.integers(-5, 6, shape).astype(np.float64)
        else:
            values[slot.name] = rng.normal(size=shape) * 10.0 ** rng.uniform(-3, 3, shape)
    return values


@pytest.mark.gl
@pytest.mark.parametrize("precise", [False, True], ids=["float", "double"])
@pytest.mark.parametrize("kind", PRIMITIVES, ids=lambda k: k.TYPE)
def test_layout_round_trips_through_the_generated_glsl(renderer, kind, precise):
    """Values packed in Python, unpacked by the generated GLSL and packed back on the GPU
    (shaders/tests/layout_roundtrip.comp) come back bit for bit in every slot's place, as
    float32 and, in the double variant, as float64: the packing and the GLSL side cannot drift."""
    if not renderer.has_compute:
        pytest.skip("no GL 4.3: the round trip runs in a compute shader")
    layout = kind.LAYOUT
    packed = layout.pack(**_random_values(layout, np.random.default_rng(7)))
    dtype = np.float64 if precise else np.float32
    defines = {"PRIM_UNPACK": f"unpack_{layout.name}", "PRIM_FLATTEN": f"flatten_{layout.name}",
               **({"PRECISE": None} if precise else {})}
    program = renderer.programs.compute("tests/layout_roundtrip.comp", defines,
                                        chunks=(f"layout/{layout.name}_flatten.glsl",))
    out = renderer.ctx.buffer(reserve=PRIM_VEC4S * 4 * np.dtype(dtype).itemsize)
    try:
        out.bind_to_storage_buffer(0)
        program.set(**({"u_prim_d": packed} if precise else {"u_prim": packed.astype(np.float32)}))
        program.prog.run(1)
        renderer.ctx.memory_barrier()
        back = np.frombuffer(out.read(), dtype=dtype).reshape(PRIM_VEC4S, 4)
    finally:
        out.release()
    np.testing.assert_array_equal(back, packed.astype(dtype))


# -- layers ------------------------------------------------------------------------------------------
PACKAGE = Path(__file__).resolve().parent.parent


def _modules():
    """Module name -> file for the installed layout (gpuobjects, its compare and scenes)."""
    roots = {"gpuobjects": PACKAGE / "gpuobjects", "gpuobjects.compare": PACKAGE / "compare",
             "gpuobjects.scenes": PACKAGE / "scenes"}
    out = {}
    for prefix, root in roots.items():
        for path in root.rglob("*.py"):
            rel = path.relative_to(root).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            name = ".".join([prefix, *parts]) if parts else prefix
            if prefix == "gpuobjects" and parts and parts[0] in ("compare", "scenes"):
                continue
            out[name] = path
    return out


def _imports(name, path, modules):
    """The package modules ``name`` imports, at module level and in its functions."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            candidates = [target] + [f"{target}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            candidates = [a.name for a in node.names]
        else:
            continue
        for c in candidates:
            while c and c not in modules:
                c = c.rpartition(".")[0]
            if c and c != name:
                found.add(c)
    return found


def test_no_import_cycles():
    modules = _modules()
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    done, stack = set(), []

    def visit(node):
        if node in stack:
            cycle = stack[stack.index(node):] + [node]
            raise AssertionError("import cycle: " + " -> ".join(cycle))
        if node in done:
            return
        stack.append(node)
        for nxt in sorted(graph[node]):
            if not nxt.startswith(node + ".") and not node.startswith(nxt + ".") or nxt == node:
                visit(nxt)
        stack.pop()
        done.add(node)

    for name in sorted(graph):
        visit(name)


def test_compare_imports_the_package_one_way():
    """compare is part of the package: relative imports only, never ``gpuobjects`` by name."""
    for path in (PACKAGE / "compare").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and not node.level:
                assert not (node.module or "").startswith("gpuobjects"), f"{path.name}: from {node.module}"
            if isinstance(node, ast.Import):
                assert not any(a.name.startswith("gpuobjects") for a in node.names), path.name


@pytest.mark.gl
def test_rendering_loads_neither_compare_nor_the_plotting_and_peer_libraries(tmp_path):
    """``import gpuobjects``, load the default scene, render a frame and write it: no
    gpuobjects.compare, matplotlib, pyrender, mpmath, libigl or USD (pxr) module is loaded (a
    fresh process)."""
    import subprocess
    import sys

    code = ("import sys, gpuobjects\n"
            "from gpuobjects.images import write_frame\n"
            "frame = gpuobjects.Renderer().render(gpuobjects.load_scene(gpuobjects.resources.default_scene_path()))\n"
            f"write_frame({str(tmp_path / 'f.png')!r}, frame.color, frame.depth)\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('matplotlib', 'pyrender', 'mpmath', 'pxr', 'igl') "
            "or m.startswith('gpuobjects.compare'))\n"
            "print(','.join(bad))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "", f"rendering loaded {r.stdout.strip()}"
