"""The two-float variant's translator (gpuobjects/gl/two_float.py) and arithmetic
(shaders/common/two_float.glsl): a double shader rewritten onto floats computes what float64
does to two-float's 48 bits, on a GLSL 3.30 program; what it cannot rewrite is refused by
name. Every kind's rewritten cast is held to the twin in tests/test_precision.py."""

from __future__ import annotations

import re

import numpy as np
import pytest

from gpuobjects.errors import ShaderError
from gpuobjects.gl import two_float
from gpuobjects.gl.shaders import ShaderLibrary

N = 64
DOUBLE_SHADER = f"""#version 410 core
uniform double u_a[{N}];
uniform double u_b[{N}];
uniform dvec3 u_v;
out vec4 f_out;

double pick(int k, double a, double b) {{
    if (k == 0) return a + b;
    if (k == 1) return a - b;
    if (k == 2) return a * b;
    if (k == 3) return a / b;
    if (k == 4) return sqrt(abs(a));
    if (k == 5) return length(u_v * a) - abs(a) * length(u_v);
    if (k == 6) {{
        double x = a;
        x *= b;
        x += 0.25lf;
        return max(x, -b) * 3;
    }}
    int e;
    double m = frexp(a, e);
    return ldexp(m, e - 3) * 8.0lf - a;
}}

void main() {{
    int k = int(gl_FragCoord.x);
    int i = int(gl_FragCoord.y);
    double r = pick(k, u_a[i], u_b[i]);
    f_out = vec4(float(r), float(r - double(float(r))), 0.0, 1.0);
}}
"""
OPS = 8


def expected(a, b, v):
    x = np.maximum(a * b + 0.25, -b) * 3
    return np.stack([a + b, a - b, a * b, a / b, np.sqrt(np.abs(a)),
                     np.linalg.norm(v) * np.abs(a) - np.abs(a) * np.linalg.norm(v), x, 0.0 * a], axis=1)


@pytest.mark.gl
@pytest.mark.parametrize("portable", [False, True], ids=["gpu_shader5", "glsl330"])
def test_a_double_shader_rewritten_onto_floats_computes_what_float64_does(renderer, portable):
    """With ARB_gpu_shader5's ``precise`` and frexp, and without (``DF_PORTABLE``: the bare
    GLSL 3.30 path a GL 3.3 driver compiles)."""
    import moderngl

    ctx = renderer.ctx
    library = ("#define DF_PORTABLE\n" if portable else "") + ShaderLibrary().text("common/two_float.glsl")
    source = two_float.translate(DOUBLE_SHADER, library)
    code = re.sub(r"//[^\n]*", "", source)
    assert source.startswith("#version 330") and not re.search(r"\bdouble\b|\bdvec\d|\bdmat\d|fp64", code)
    vertex = ("#version 330 core\nvoid main() { gl_Position = vec4(float((gl_VertexID & 1) * 4 - 1), "
              "float((gl_VertexID >> 1) * 4 - 1), 0.0, 1.0); }")
    prog = ctx.program(vertex_shader=vertex, fragment_shader=source)
    rng = np.random.default_rng(7)
    a = rng.uniform(0.5, 2.0, N) * 10.0 ** rng.integers(-12, 12, N) * rng.choice([-1.0, 1.0], N)
    b = rng.uniform(0.5, 2.0, N) * 10.0 ** rng.integers(-12, 12, N)
    a[:8] = 1.0 + rng.uniform(-1e-9, 1e-9, 8)         # cancellation: a - b with b near a
    b[:8] = 1.0
    v = np.array([0.3, -1.7, 2.9])
    for name, value in (("u_a", a), ("u_b", b), ("u_v", v)):
        hi, lo = two_float.split(value)
        prog[f"{name}_hi"].write(hi.tobytes())
        prog[f"{name}_lo"].write(lo.tobytes())
    fbo = ctx.simple_framebuffer((OPS, N), components=4, dtype="f4")
    fbo.use()
    # the state this draw needs (a frame puts back GL's defaults, Renderer._restore; set here all the same)
    from gpuobjects.gl.context import GL_CLIP_DISTANCE0

    ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
    ctx.disable_direct(GL_CLIP_DISTANCE0)
    ctx.scissor = None
    ctx.vertex_array(prog, []).render(moderngl.TRIANGLES, vertices=3)
    out = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype=np.float32).reshape(N, OPS, 4)
    got = out[..., 0].astype(np.float64) + out[..., 1].astype(np.float64)
    want = expected(a, b, v)
    scale = np.maximum(np.abs(want), np.abs(a)[:, None] * 1e-300)
    scale[:, 5] = np.abs(a) * np.linalg.norm(v)             # a difference of equal products: 0 to their size
    scale[:, 7] = np.abs(a)                                  # frexp and ldexp back: a itself, exactly
    scale[:, 1] = np.maximum(np.abs(want[:, 1]), np.abs(a))   # a - b: its error is relative to a
    rel = np.abs(got - want) / scale
    assert rel.max() <= 2.0 ** -44, (np.unravel_index(rel.argmax(), rel.shape), rel.max())
    # float32 could not: the cancelling rows' differences are ~1e-9, below float's 6e-8
    assert np.abs(want[:8, 1]).max() < 2e-9
    assert np.abs(got[:8, 1] - want[:8, 1]).max() <= 2.0 ** -44
    fbo.release()
    prog.release()


def test_what_cannot_be_rewritten_is_refused_by_name():
    library = ""
    for body, words in (("double x = 1e60lf;", ("1e60lf", "TWO_FLOAT")),
                        ("double x = exp(double(u_f));", ("no two-float exp",)),
                        ("dvec2 x = dvec2(1.0); x.xy = dvec2(2.0);", ("swizzle", "xy"))):
        src = f"#version 410 core\nuniform float u_f;\nout vec4 o;\nvoid main() {{ {body} o = vec4(0.0); }}\n"
        with pytest.raises(ShaderError) as err:
            two_float.translate(src, library)
        assert all(w in str(err.value) for w in words), (body, str(err.value))


def test_split_heads_and_tails_hold_float64():
    x = np.array([np.pi, -np.e * 1e-20, 1.0 / 3.0 * 1e20, 0.0])
    hi, lo = two_float.split(x)
    assert hi.dtype == lo.dtype == np.float32
    assert np.all(np.abs(hi.astype(np.float64) + lo - x) <= np.abs(x) * 2.0 ** -48)
    rows, layout, names = two_float.split_attributes(np.arange(8.0).reshape(1, 8) + 0.1, "4f 4f", ("a_m", "a_n"))
    assert layout == "4f 4f 4f 4f" and names == ("a_m_hi", "a_m_lo", "a_n_hi", "a_n_lo")
    assert np.allclose(rows[0, :4] + rows[0, 4:8].astype(np.float64), np.arange(4.0) + 0.1, rtol=0, atol=1e-14)
