"""Implicit surfaces (gpuobjects/primitives/implicit.py, implicit_expr.py,
shaders/primitives/implicit.glsl): the parser's refusals with their columns, the
interval form's soundness (hypothesis), the implicit sphere and torus against the
built-in ones, a shell thinner than any fixed step hit at its first root, a genus-2
surface and CSG against the twin, one program per expression."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from support.cli import run
from support.frames import check_against_twin, interior, raster_band, relative_depth_error
from support.scenes import RED, Camera, error_of, scene
from support.tolerances import DEPTH_RTOL, EDGE_BAND_PX
from gpuobjects import render_reference
from gpuobjects.errors import InputError
from gpuobjects.primitives import Box, Csg, Implicit, Sphere, Torus
from gpuobjects.primitives import implicit_expr as ix
from gpuobjects.primitives.csg_tree import parse_tree
from gpuobjects.reference import unstable_pixels

HEAD = '[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n[[object]]\ntype = "implicit"\n' \
       'bounds = [[-1.1, -1.1, -1.1], [1.1, 1.1, 1.1]]\n'


# -- the parser ------------------------------------------------------------------------------
@pytest.mark.parametrize("f, column, words", [
    ("x^2 + q", 7, "unknown name 'q'"),
    ("x^2 + tan(y)", 7, "'tan' is not a function"),
    ("x^2 + (y", 7, "syntax error"),
    ("x^1.5 - 1", 3, "must be an integer"),
    ("x^2 + y^^2 - 1", 9, "syntax error"),
    ("__import__('os') - 1", 1, "'__import__' is not a function"),
    ("x.real - 1", 1, "Attribute is not allowed"),
    ("x if y else z", 1, "IfExp is not allowed"),
    ("sin(x, y)", 1, "takes 1 argument"),
    ("x^2 + 'a'", 7, "is not a number"),
    ("x^2 + y^2 + sqrt", 13, "is a function"),
    ("x^2 + y^2 - 1 +", 16, "the expression ends too soon"),
    ("(x)*", 5, "the expression ends too soon"),
])
def test_every_parser_error_names_file_object_key_and_column(f, column, words):
    err = error_of(HEAD + f"f = \"{f}\"\n")
    assert err.key == "f" and err.where == "object[0] (implicit)" and err.file == "bad.toml"
    assert f"at column {column}" in err.message and words in err.message, err.message


def test_a_number_run_into_a_word_is_refused_without_a_python_warning(recwarn):
    """Python parses "1or y" with a SyntaxWarning printed to the user's terminal; the parser
    refuses it as the syntax error it is, at its column."""
    err = error_of(HEAD + 'f = "x^2 + 1or y"\n')
    assert "at column 7" in err.message and "syntax error (invalid decimal literal)" in err.message, err.message
    assert not [w for w in recwarn if issubclass(w.category, SyntaxWarning)]


def test_an_invalid_escape_is_refused_without_a_python_warning(recwarn):
    """A string with an invalid escape ("\\F") made Python warn (a DeprecationWarning before 3.12, a
    SyntaxWarning from it) beside the refusal, on the user's terminal (found by the fuzzer): one
    refusal, at its column, and no warning."""
    err = error_of(HEAD + "f = 'x + \"\\F\" - 1'\n")
    assert err.key == "f" and "at column 5" in err.message, err.message
    assert not [w for w in recwarn if issubclass(w.category, (SyntaxWarning, DeprecationWarning))], \
        [str(w.message) for w in recwarn]


def test_a_bad_expression_exits_2_on_the_command_line(tmp_path):
    (tmp_path / "bad.toml").write_text(HEAD + 'f = "x^2 + y^2 + w^2 - 1"\n')
    r = run("render", "bad.toml", "-o", "x.png", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert "bad.toml: object[0] (implicit): key 'f': unknown name 'w'" in r.stderr and "at column 13" in r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "x.png").exists()


def test_bounds_are_required_and_an_empty_solid_is_refused():
    err = error_of('[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n[[object]]\ntype = "implicit"\nf = "x - 1"\n')
    assert err.key == "bounds"
    err = error_of(HEAD + 'f = "x^2 + y^2 + z^2 + 1"\n')
    assert err.key == "f" and "empty" in err.message


# -- the interval form, sound (hypothesis) -----------------------------------------------------
LEAVES = st.sampled_from(["x", "y", "z", "0.5", "2", "1.5"])


def _expressions():
    unary = st.sampled_from(["sqrt", "abs", "exp", "log", "sin", "cos"])

    def grow(inner):
        return st.one_of(
            st.tuples(inner, st.sampled_from([" + ", " - ", " * ", " / "]), inner).map(lambda t: f"({t[0]}{t[1]}{t[2]})"),
            st.tuples(inner, st.integers(-3, 4)).map(lambda t: f"({t[0]})^{t[1]}"),
            st.tuples(unary, inner).map(lambda t: f"{t[0]}({t[1]})"),
            st.tuples(st.sampled_from(["min", "max"]), inner, inner).map(lambda t: f"{t[0]}({t[1]}, {t[2]})"),
            inner.map(lambda t: f"-{t}"))
    return st.recursive(LEAVES, grow, max_leaves=8)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=_expressions(), seed=st.integers(0, 2 ** 31))
def test_intervals_hold_every_value_and_slope(text, seed):
    """Over random boxes, f and its slope along a direction at points inside lie within the
    interval form's bounds (where f is defined), and the GLSL of the tree is generated."""
    tree = ix.parse(text)
    rng = np.random.default_rng(seed)
    c = rng.normal(size=(64, 3))
    h = 10.0 ** rng.uniform(-3, 0, (64, 1)) * rng.uniform(0.1, 1.0, (64, 3))
    d = rng.normal(size=(64, 3))
    lo_b, hi_b, dlo, dhi = ix.interval(tree, c - h, c + h, d)
    p = c + h * rng.uniform(-1, 1, (64, 3))
    v, g = ix.dual(tree, p)
    slope = np.einsum("ij,ij->i", g, d)
    ok = np.isfinite(v) & np.isfinite(slope)
    tol = 1e-9 * (1.0 + np.abs(v))
    assert np.all((v[ok] >= lo_b[ok] - tol[ok]) & (v[ok] <= hi_b[ok] + tol[ok]))
    tol = 1e-9 * (1.0 + np.abs(slope))
    assert np.all((slope[ok] >= dlo[ok] - tol[ok]) & (slope[ok] <= dhi[ok] + tol[ok]))
    assert "implicit_range_0" in ix.glsl_functions(tree, 0)


@settings(max_examples=200, deadline=None)
@given(text=st.text(alphabet="xyz0123456789.+-*/^() ,eqsinabmlogpt_'", min_size=1, max_size=30))
def test_any_text_parses_or_is_refused_with_a_column(text):
    try:
        ix.parse(text)
    except InputError as exc:
        assert exc.key == "f" and "at column" in exc.message


# -- against the built-in kinds -----------------------------------------------------------------
def _against(renderer, implicit_scene, builtin_scene, min_pixels=400):
    """The implicit frame on GL against the built-in kind's float64 twin: coverage off the band,
    depth within DEPTH_RTOL at interior pixels."""
    frame = renderer.render(implicit_scene)
    ref = render_reference(builtin_scene)
    unstable = unstable_pixels(builtin_scene, eps_px=EDGE_BAND_PX, raster_eps_px=raster_band(renderer))
    assert not np.any(((frame.object_id > 0) != (ref.object_id > 0)) & ~unstable)
    mask = interior(ref.object_id, 1) & (ref.object_id > 0)
    assert mask.sum() >= min_pixels
    assert relative_depth_error(frame, ref, mask).max() <= DEPTH_RTOL
    return frame, ref


@pytest.mark.gl
@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_implicit_sphere_and_torus_equal_the_built_in_ones(renderer, projection):
    cam = Camera(eye=[1.2, 2.0, 3.6], target=[0.0, 0.0, 0.0], projection=projection, view_height=2.6,
                 resolution=(80, 64))
    r = 0.8
    sphere = Implicit.make(f"x^2 + y^2 + z^2 - {r}^2", [[-0.9] * 3, [0.9] * 3], material=RED)
    _against(renderer, scene(cam, sphere), scene(cam, Sphere.make([0.0, 0.0, 0.0], r, RED)))
    m = np.eye(4)
    m[:3, :3] = Torus.example().frame                       # the torus's axis along object z
    m[:3, 3] = [0.1, -0.2, 0.0]
    torus = Torus.make(m[:3, 3], m[:3, 2], 0.9, 0.3, RED)
    implicit_torus = Implicit.make("(sqrt(x^2 + y^2) - 0.9)^2 + z^2 - 0.3^2", [[-1.25, -1.25, -0.35], [1.25, 1.25, 0.35]],
                                   m, RED)
    _against(renderer, scene(cam, implicit_torus), scene(cam, torus))


@pytest.mark.gl
def test_a_shell_thinner_than_any_step_is_hit_at_its_first_root(renderer):
    """(|p|^2 - 1)^2 - 1e-8: a shell 1e-4 thick between radii sqrt(1 -+ 1e-4). A march of any
    fixed step above its thickness steps over it; the interval isolation finds its outer wall."""
    shell = Implicit.make("(x^2 + y^2 + z^2 - 1)^2 - 1e-8", [[-1.1] * 3, [1.1] * 3], material=RED)
    outer = Sphere.make([0.0, 0.0, 0.0], np.sqrt(1.0 + 1e-4), RED)
    rng = np.random.default_rng(2)
    o = rng.normal(size=(200, 3))
    o = 4.0 * o / np.linalg.norm(o, axis=1, keepdims=True)
    d = rng.uniform(-0.7, 0.7, (200, 3)) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    t = shell.first_hit(o, d, np.zeros(200), np.full(200, np.inf))[0]
    t_ref = outer.first_hit(o, d, np.zeros(200), np.full(200, np.inf))[0]
    hit = np.isfinite(t_ref)
    assert np.array_equal(np.isfinite(t), hit) and hit.sum() > 150
    assert np.allclose(t[hit], t_ref[hit], rtol=1e-12, atol=0.0)
    ts = np.arange(0.0, 8.0, 0.01)                          # a march of step 1e-2 misses it nearly always
    fixed = ix.value(shell.tree, (o[:, None, :] + ts[None, :, None] * d[:, None, :]).reshape(-1, 3)).reshape(200, -1)
    assert np.any(fixed <= 0.0, axis=1).sum() < 0.1 * hit.sum()
    cam = Camera(eye=[0.5, 1.0, 3.5], target=[0.0, 0.0, 0.0], resolution=(64, 64))
    _against(renderer, scene(cam, shell), scene(cam, outer))


@pytest.mark.gl
def test_genus_2_surface_and_csg_of_an_implicit_and_a_box_match_the_twin(renderer):
    genus2 = Implicit.example("genus 2", material=RED)
    assert genus2.f.startswith("((x^2 + y^2)^2")
    cam = Camera(eye=[0.6, 1.8, 2.6], target=[0.0, 0.0, 0.0], fov_y=45.0, resolution=(96, 72))
    check_against_twin(renderer, scene(cam, genus2), min_pixels=300)
    blob = Implicit.make("x^2 + y^2 + z^2 - 0.8 + 0.3 * sin(4 * x) * sin(4 * y)", [[-1.2] * 3, [1.2] * 3],
                         material=RED)
    box = Box([0.5, 0.5, 0.5], [0.5, 0.5, 0.5], np.eye(3), RED)
    csg = Csg((blob, box, Implicit.make("x^2 + y^2 - 0.1", [[-0.5, -0.5, -1.3], [0.5, 0.5, 1.3]])),
              ("blob", "bite", "bore"), parse_tree("difference(blob, bite, bore)"))
    ids = {leaf.which for leaf in csg.leaves if leaf.TYPE == "implicit"}
    chunk = ix.CHUNKS[next(c for c in csg.shader_chunks if c.startswith(ix.PREFIX))]
    assert len(ids) == 2 and all(f"real implicit_value_{i}(real3 p)" in chunk for i in ids), (ids, chunk)
    cam = Camera(eye=[2.0, 1.6, 2.6], target=[0.0, 0.0, 0.0], fov_y=45.0, resolution=(96, 80))
    check_against_twin(renderer, scene(cam, csg), min_pixels=500)


def test_objects_with_one_expression_share_one_program():
    a = Implicit.make("x^2 + y^2 + z^2 - 1", [[-1.1] * 3, [1.1] * 3])
    b = Implicit.make("x ^ 2 + y^2 + z^2 - 1.0", [[-2.0] * 3, [2.0] * 3], np.diag([2.0, 1.0, 1.0, 1.0]))
    c = Implicit.make("x^2 + y^2 + z^2 - 0.5", [[-1.1] * 3, [1.1] * 3])
    assert a.shader_chunk == b.shader_chunk != c.shader_chunk
    assert a.shader_defines() == b.shader_defines()
    from gpuobjects.primitives import generated

    text = generated.chunk(a.shader_chunk)
    assert a.which == b.which != c.which
    assert f"real implicit_value_{a.which}(real3 p)" in text and "#include <primitives/implicit.glsl>" in text



def test_a_frames_implicit_set_stands_for_every_implicit_chunk_of_a_program():
    """Under IMPLICIT_SET (a frame whose exact shadows test implicit surfaces) the assembler
    reads the set's chunk wherever a program names an implicit chunk, its own or the occluders':
    each expression's functions and the caster once, and an object's ``which`` answered by the
    set's dispatch as by its own chunk's."""
    from gpuobjects.errors import ShaderError
    from gpuobjects.gl.shaders import ShaderLibrary

    a = Implicit.make("x^2 + y^2 + z^2 - 1", [[-1.1] * 3, [1.1] * 3])
    b = Implicit.make("x^4 + y^4 + z^4 - 1", [[-1.1] * 3, [1.1] * 3])
    union = ix.register([a.tree, b.tree], [a.f, b.f])
    assert union == ix.register([b.tree, a.tree, b.tree], [b.f, a.f, b.f])
    defines = {"NUM_LIGHTS": 1, ix.SET_DEFINE: ix.set_define(union)}
    lib = ShaderLibrary()
    for own in (a, b):
        text = lib.assemble("passes/primitive.frag", defines, (own.shader_chunk, ix.SET_CHUNK)).text
        for obj in (a, b):
            assert text.count(f"real implicit_value_{obj.which}(real3 p)") == 1
        assert text.count("Hits implicit_crossings(") == 1
        assert f"if (which == {max(a.which, b.which)}) return implicit_value_" in text
    plain = lib.assemble("passes/primitive.frag", {"NUM_LIGHTS": 1}, (a.shader_chunk,)).text
    assert f"implicit_value_{b.which}" not in plain
    with pytest.raises(ShaderError, match="set.glsl"):
        lib.assemble("passes/primitive.frag", {"NUM_LIGHTS": 1}, (ix.SET_CHUNK,))

def test_a_program_holds_the_occluders_expressions_and_its_own_and_no_other():
    """IMPLICIT_SET names the chunk of the frame's implicit occluders; a program with an implicit
    chunk of its own gets one chunk of both, and a program without one (a mesh, a torus) the
    occluders' alone. Every program of the frame used to hold every expression of the scene:
    scenes/implicit.toml with its key light exact took 44 to 50 s to compile its first frame on
    llvmpipe, then 21 to 29 (docs/performance.md)."""
    from gpuobjects.gl.shaders import ShaderLibrary

    occluder = Implicit.make("x^2 + y^2 + z^2 - 1", [[-1.1] * 3, [1.1] * 3])
    leaf = Implicit.make("x^4 + y^4 + z^4 - 1", [[-1.1] * 3, [1.1] * 3])
    defines = {"NUM_LIGHTS": 1, ix.SET_DEFINE: ix.set_define(ix.register([occluder.tree], [occluder.f]))}
    lib = ShaderLibrary()
    own = lib.assemble("passes/primitive.frag", defines, (leaf.shader_chunk, ix.SET_CHUNK)).text
    for obj in (occluder, leaf):
        assert own.count(f"real implicit_value_{obj.which}(real3 p)") == 1
    assert own.count("Hits implicit_crossings(") == 1
    alone = lib.assemble("passes/primitive.frag", defines, (ix.SET_CHUNK,)).text
    assert f"real implicit_value_{occluder.which}(real3 p)" in alone
    assert f"implicit_value_{leaf.which}" not in alone


@pytest.mark.gl
def test_a_frames_programs_leave_out_a_map_casting_csg_leafs_expression(renderer):
    """In a frame whose exact light tests an implicit occluder, a CSG object with an implicit leaf
    (which casts through the map) puts its leaf's expression into its own program only."""
    from gpuobjects.gl.renderer import Renderer
    from gpuobjects.lighting import Light
    from gpuobjects.scene import Scene
    from support.scenes import plane_mesh

    occluder = Implicit.make("x^2 + y^2 + z^2 - 0.25", [[-0.6] * 3, [0.6] * 3])
    moved = np.eye(4)
    moved[0, 3] = 1.4
    leaf = Implicit.make("x^4 + y^4 + z^4 - 0.1", [[-0.7] * 3, [0.7] * 3], transform=moved)
    bite = Sphere.make([1.4, 0.4, 0.4], 0.3)
    csg = Csg((leaf, bite), ("f", "b"), parse_tree("difference(f, b)"))
    light = np.array([-0.3, -1.0, -0.4])
    lights = (Light("ambient", intensity=0.2), Light("directional", vector=tuple(light / np.linalg.norm(light)),
                                                     shadow="exact"))
    cam = Camera(eye=[0.5, 2.0, 4.0], target=[0.5, 0.0, 0.0], fov_y=40.0, resolution=(96, 64))
    r = Renderer(renderer.ctx)
    try:
        frame = r.render(Scene(cam, (plane_mesh(3.0, height=-0.7), occluder, csg), lights))
        assert {1, 2, 3} <= set(np.unique(frame.object_id))
        shading = [p.source for p in r.programs if "lighting_at" in p.source and "DEPTH_ONLY" not in p.defines]
        holding = [text for text in shading if f"real implicit_value_{leaf.which}(real3 p)" in text]
        assert len(shading) >= 3 and len(holding) == 1
        assert all(f"real implicit_value_{occluder.which}(real3 p)" in text for text in shading)
    finally:
        r.release()


@pytest.mark.gl
@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(text=_expressions())
def test_fuzzed_expressions_render_or_refuse_cleanly(renderer, text):
    """The long run (``--run-slow``): random valid expressions minus 0.5 render without error
    or are refused as empty, never a traceback."""
    try:
        obj = Implicit.make(f"{text} - 0.5", [[-1.0] * 3, [1.0] * 3], material=RED)
    except InputError as exc:
        assert exc.key == "f"
        return
    frame = renderer.render(scene(Camera(eye=[1.5, 2.0, 3.0], target=[0, 0, 0], resolution=(32, 32)), obj))
    assert np.all(np.isfinite(frame.color))
