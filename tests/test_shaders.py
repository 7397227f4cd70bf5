"""Shader assembly (no GL) and compile-error reporting (GL)."""

from __future__ import annotations

import shutil

import pytest

from gpuobjects.errors import ShaderError
from gpuobjects.gl.shaders import ShaderLibrary
from gpuobjects.resources import shader_dir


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
