"""Shader assembly (no GL) and compile-error reporting (GL)."""

from __future__ import annotations

import shutil

import pytest

from gpuobjects import load_scene
from gpuobjects.errors import ShaderError
from gpuobjects.gl import shaders
from gpuobjects.gl.renderer import Renderer
from gpuobjects.gl.shaders import VALIDATE_ENV, ProgramCache, ShaderLibrary, Source, validate
from gpuobjects.resources import scene_dir, shader_dir


def test_includes_resolve_once_with_line_mapping():
    src = ShaderLibrary().assemble("passes/spheres.frag", {"NUM_LIGHTS": 2})
    assert src.text.startswith("#version 330 core\n#define NUM_LIGHTS 2\n")
    assert src.origins[2][0] == "common/camera.glsl"
    assert "#include" not in src.text
    assert src.origins[-1][0] == "passes/spheres.frag" and "primitives/sphere.glsl" in src.chunks
    assert src.chunks.count("common/camera.glsl") == 1
    assert src.text.count("struct Camera {") == 1
    assert "bool intersect_sphere(RRay r, Sphere s, real2 t_range, out RHit h)" in src.text


def _prefix_defines(source):
    lines = source.text.splitlines()
    return [line for line, (name, _) in zip(lines, source.origins)
            if name == "<prefix>" and line.startswith("#define")]


def test_prefix_holds_only_requested_defines():
    plain = ShaderLibrary().assemble("passes/mesh.frag", {"NUM_LIGHTS": 1})
    assert _prefix_defines(plain) == ["#define NUM_LIGHTS 1"]
    ortho = ShaderLibrary().assemble("passes/mesh.frag", {"NUM_LIGHTS": 1, "ORTHOGRAPHIC": None})
    assert _prefix_defines(ortho) == ["#define NUM_LIGHTS 1", "#define ORTHOGRAPHIC"]


def test_float_frame_never_sees_double_types():
    """Without PRECISE the assembled primitive shader is the float shader: no double anywhere."""
    plain = ShaderLibrary().assemble("passes/primitive.frag", {"NUM_LIGHTS": 1, "KIND_SPHERE": None})
    code = [line.split("//")[0] for line in plain.text.splitlines()]
    assert not [line for line in code if "double" in line or "dvec" in line or "dmat" in line]
    assert "#define real float" in code


def test_unknown_chunk_fails_loudly(tmp_path):
    (tmp_path / "a.glsl").write_text("#include <common/nothing.glsl>\n")
    with pytest.raises(ShaderError, match=r"unknown shader chunk <common/nothing.glsl> \(included from a.glsl\)"):
        ShaderLibrary(tmp_path).assemble("a.glsl")


def test_include_cycle_fails(tmp_path):
    (tmp_path / "a.glsl").write_text("#include <b.glsl>\n")
    (tmp_path / "b.glsl").write_text("#include <a.glsl>\n")
    with pytest.raises(ShaderError, match="include cycle"):
        ShaderLibrary(tmp_path).assemble("a.glsl")


def test_compile_error_names_chunk_and_line(tmp_path, renderer):
    from gpuobjects.gl.shaders import ProgramCache

    root = tmp_path / "shaders"
    shutil.copytree(shader_dir(), root)
    chunk = root / "lighting" / "blinn_phong.glsl"
    lines = chunk.read_text().splitlines()
    bad_line = next(i for i, line in enumerate(lines, 1) if "vec3 diffuse = m.color" in line)
    lines[bad_line - 1] = "    vec3 diffuse = m.colour * lights.ambient;"
    chunk.write_text("\n".join(lines) + "\n")
    cache = ProgramCache(renderer.ctx, ShaderLibrary(root))
    with pytest.raises(ShaderError) as info:
        cache.get("passes/mesh.vert", "passes/mesh.frag", {"NUM_LIGHTS": 1})
    assert f"lighting/blinn_phong.glsl:{bad_line}:" in str(info.value), str(info.value)


def test_program_cache_returns_same_program_for_same_key(renderer):
    a = renderer.programs.get("passes/mesh.vert", "passes/mesh.frag", {"NUM_LIGHTS": 1})
    b = renderer.programs.get("passes/mesh.vert", "passes/mesh.frag", {"NUM_LIGHTS": 1})
    c = renderer.programs.get("passes/mesh.vert", "passes/mesh.frag", {"NUM_LIGHTS": 2})
    assert a is b and a is not c


def test_misspelt_uniform_raises(renderer):
    program = renderer.programs.get("passes/mesh.vert", "passes/mesh.frag", {"NUM_LIGHTS": 1})
    with pytest.raises(ShaderError, match="u_nera"):
        program.set(u_nera=1.0)


def test_a_broken_chunk_fails_the_command_with_its_file_and_line(tmp_path):
    """`GPUOBJECTS_SHADERS` points the CLI at a shader folder with a broken chunk:
    exit 1, one message naming the chunk file and line, no output file."""
    import os
    import subprocess
    import sys

    root = tmp_path / "shaders"
    shutil.copytree(shader_dir(), root)
    chunk = root / "primitives" / "sphere.glsl"
    lines = chunk.read_text().splitlines()
    bad_line = next(i for i, line in enumerate(lines, 1) if "float" in line and "=" in line and "{" not in line)
    lines[bad_line - 1] = "    float broken = undeclared_name * 2.0;"
    chunk.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out.png"
    env = {**os.environ, "GPUOBJECTS_SHADERS": str(root)}
    run = subprocess.run([sys.executable, "-m", "gpuobjects", "render", "-o", str(out), "--width", "32"],
                         capture_output=True, text=True, env=env, timeout=300)
    assert run.returncode == 1, run.stderr
    assert f"primitives/sphere.glsl:{bad_line}:" in run.stderr and "undeclared_name" in run.stderr, run.stderr
    assert "Traceback" not in run.stderr
    assert not out.exists() and not list(tmp_path.glob(".out*"))


def test_continued_lines_are_joined_as_glsl_420_reads_them(tmp_path):
    """GLSL 3.30 to 4.10 has no line continuation: the assembler joins a continued macro into one
    line (backslash and newline removed), numbered by its first line."""
    (tmp_path / "a.frag").write_text("out vec4 c;\n#define TWICE(x) \\\n    ((x) + \\\n    (x))\n"
                                     "void main() { c = vec4(TWICE(0.25)); }\n")
    src = ShaderLibrary(tmp_path).assemble("a.frag")
    lines = src.text.splitlines()
    assert lines[2] == "#define TWICE(x)     ((x) +     (x))"
    assert src.origins[2] == ("a.frag", 2) and src.origins[3] == ("a.frag", 5)
    assert lines[3].startswith("void main()")


@pytest.mark.parametrize("chunk", sorted(p.relative_to(shader_dir()).as_posix() for p in shader_dir().rglob("*")
                                         if p.suffix in (".glsl", ".vert", ".frag", ".comp")))
def test_no_assembled_chunk_holds_a_line_continuation(chunk):
    assert not [line for line in ShaderLibrary().assemble(chunk).text.splitlines() if line.endswith("\\")]


glslang = pytest.mark.skipif(shutil.which("glslangValidator") is None,
                             reason="glslangValidator not on PATH (Debian: glslang-tools; .ci/run installs it)")


@glslang
def test_the_reference_compiler_names_the_chunk_and_line_it_rejects(tmp_path):
    (tmp_path / "a.frag").write_text("out vec4 c;\nvoid main() {\n    c = vec4(undeclared_name);\n}\n")
    with pytest.raises(ShaderError, match=r"a\.frag:3: 'undeclared_name' : undeclared identifier"):
        validate(ShaderLibrary(tmp_path).assemble("a.frag"), "frag", "a.frag")
    # the same with the line continuation GLSL 3.30 lacks, as a chunk would read unjoined
    text = "#version 330 core\nout vec4 c;\n#define ONE \\\n    1.0\nvoid main() { c = vec4(ONE); }\n"
    with pytest.raises(ShaderError, match="line continuation"):
        validate(Source(text, tuple(("a.frag", i + 1) for i in range(5))), "frag", "a.frag")
    # joined, it is valid
    (tmp_path / "b.frag").write_text(text.split("\n", 1)[1])
    validate(ShaderLibrary(tmp_path).assemble("b.frag"), "frag", "b.frag")


@glslang
def test_the_shipped_programs_are_valid_glsl_by_the_reference_compiler(renderer, monkeypatch, tmp_path):
    """The gallery's programs (a kind each) and a two-float sphere program (ARB_gpu_shader5's
    `precise`) pass glslangValidator; `.ci/run` checks every program of the suite the same way
    (GPUOBJECTS_VALIDATE_GLSL)."""
    monkeypatch.setenv(VALIDATE_ENV, "1")
    monkeypatch.setattr(shaders, "_VALIDATED", set())      # what passed, from this test alone
    monkeypatch.setattr(shaders, "_VALIDATED_DIR", tmp_path)   # none remembered by earlier runs: glslang runs
    programs = ProgramCache(renderer.ctx)
    try:
        two_float = programs.get("passes/spheres.vert", "passes/spheres.frag",
                                 {"NUM_LIGHTS": 1, "PRECISE": None, "TWO_FLOAT": None})
        assert "precise" in two_float.source and "#extension GL_ARB_gpu_shader5" in two_float.source
        assert {stage for stage, _ in shaders._VALIDATED} == {"vert", "frag"}
    finally:
        programs.release()
    fresh = Renderer(renderer.ctx)      # its own program cache: every program built anew, validated
    try:
        fresh.render(load_scene(scene_dir() / "gallery.toml"))
        assert len(fresh.programs) >= 10
        assert len(shaders._VALIDATED) >= len(fresh.programs)     # each stage text once
    finally:
        fresh.release()


def test_every_shader_file_is_in_the_wheel():
    """Every file of shaders/ but its Python is named by the wheel's package data (pyproject.toml):
    a new kind of stage (a geometry stage's .geom) had been left out of the installed package,
    and every frame that needed it failed in a clean install alone."""
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    patterns = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"][
        "gpuobjects.shaders"]
    files = [p.relative_to(root / "shaders") for p in (root / "shaders").rglob("*")
             if p.is_file() and p.suffix not in (".py", ".pyc")]
    assert any(f.suffix == ".geom" for f in files)
    left_out = [str(f) for f in files if not any(f.match(pattern.replace("**/", "")) for pattern in patterns)]
    assert not left_out, left_out
