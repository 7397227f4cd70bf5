"""The command line, run as a user would: a subprocess in another folder."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gpuobjects.images import read_image
from gpuobjects.resources import default_scene_path
from support.cli import run

pytestmark = pytest.mark.gl


def test_render_default_scene_png_from_any_folder(tmp_path, renderer):
    r = run("render", "-o", "out.png", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    pixels, channels = read_image(tmp_path / "out.png")
    assert pixels.shape == (400, 640, 3) and channels == ("R", "G", "B")
    assert pixels.std() > 0.05, "the picture should not be flat"


def test_render_exr_has_rgba_and_camera_depth(tmp_path, renderer):
    from gpuobjects import load_scene

    r = run("render", default_scene_path(), "-o", tmp_path / "out.exr", "--width", 160, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    pixels, channels = read_image(tmp_path / "out.exr")
    assert channels == ("R", "G", "B", "A", "Z")
    assert pixels.shape == (100, 160, 5), "--width alone keeps the scene's aspect ratio"
    scene = load_scene(default_scene_path())
    frame = renderer.render(scene, scene.camera.with_resolution(160, 100))
    np.testing.assert_array_equal(np.isinf(pixels[..., 4]), pixels[..., 3] == 0.0)
    covered = frame.coverage
    np.testing.assert_allclose(pixels[covered, 4], frame.depth[covered], rtol=1e-7)
    np.testing.assert_allclose(pixels[..., :4], frame.color, atol=1e-7)


def test_bad_input_exits_2_with_located_message_and_writes_nothing(tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text(default_scene_path().read_text().replace("radius = 0.9", "radius = -0.9")
                     .replace('"meshes/', f'"{default_scene_path().parent}/meshes/'))
    out = tmp_path / "keep.png"
    out.write_bytes(b"precious")
    r = run("render", scene, "-o", out, cwd=tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert "bad.toml" in lines[0] and "object[1] (sphere)" in lines[0] and "'radius'" in lines[0]
    assert out.read_bytes() == b"precious", "a failed run must not clobber an existing output"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml", "keep.png"]


@pytest.mark.parametrize("args, words", [
    (["render", "-o", "x.tiff"], "unsupported output format"),
    (["render", "-o", "nowhere/x.png"], "output folder does not exist"),
    (["render", "missing.toml", "-o", "x.png"], "not found"),
    (["render", "-o", "x.png", "--height", "0"], "--height must be at least 1"),
    (["bench", "--frames", "0"], "--frames"),
    (["bench", "--orbit", "nan"], "--orbit"),
])
def test_bad_options_exit_2(tmp_path, args, words):
    r = run(*args, cwd=tmp_path)
    assert r.returncode == 2 and words in r.stderr, r.stderr
    assert not any(tmp_path.iterdir())


def test_resolution_beyond_gl_limit_exits_2(tmp_path, renderer):
    limit = renderer.max_resolution()
    r = run("render", "-o", "x.png", "--width", limit + 1, "--height", 8, cwd=tmp_path)
    assert r.returncode == 2 and f"limit of {limit} x {limit}" in r.stderr and f"{limit + 1} x 8" in r.stderr
    assert not any(tmp_path.iterdir())


def test_bench_json(tmp_path, renderer):
    r = run("bench", "--frames", 3, "--warmup", 1, "--json", "--width", 128, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    result = json.loads(r.stdout)
    for key in ("scene", "width", "height", "frames", "median_ms", "min_ms", "max_ms", "renderer", "objects",
                "programs", "first_frame_ms"):
        assert key in result
    assert result["objects"] == {"mesh": 3, "sphere": 3}
    assert result["frames"] == 3 and result["min_ms"] <= result["median_ms"] <= result["max_ms"]
    assert result["width"] == 128 and result["height"] == 80
    # the floor (gpuobjects/gl/floor.py), measured in the same process: no splat path, no atomics
    assert result["floor_ms"] > 0.0 and result["floor_atomics"] is False
    assert result["x_floor"] == pytest.approx(result["median_ms"] / result["floor_ms"])


def test_bench_orbit_turns_the_eye_every_frame(tmp_path, renderer, monkeypatch):
    r = run("bench", "--frames", 2, "--warmup", 1, "--json", "--width", 64, "--orbit", 30, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["orbit_degrees"] == 30.0
    # each draw, warm-up first, gets its own camera: the eye 30 degrees further about the target
    from gpuobjects import load_scene
    from gpuobjects.viewer import orbit
    sc = load_scene(default_scene_path())
    cams = [orbit(sc.camera, np.radians(30.0 * k), 0.0) for k in range(1, 4)]
    drawn = []
    monkeypatch.setattr(type(renderer), "draw", lambda self, gpu, cam, target: drawn.append(cam.eye))
    times = renderer.time_frames(None, sc.camera, None, 2, 1, cameras=cams)
    assert len(times) == 2
    np.testing.assert_array_equal(np.array(drawn), np.array([c.eye for c in cams]))
    up = sc.camera.up / np.linalg.norm(sc.camera.up)
    offsets = [c.eye - c.target for c in [sc.camera, *cams]]
    flat = [o - (o @ up) * up for o in offsets]         # about the up axis: the same height, 30 degrees on
    turns = [np.degrees(np.arccos(a @ b / np.linalg.norm(a) / np.linalg.norm(b))) for a, b in zip(flat, flat[1:])]
    np.testing.assert_allclose(turns, 30.0, rtol=1e-9)
    np.testing.assert_allclose([o @ up for o in offsets], offsets[0] @ up, rtol=1e-12)


def test_bench_json_counts_the_shader_variants_of_the_figure_5_scene(tmp_path, renderer):
    """Background, refracting sphere, refracting and reflecting ellipsoid: three variants."""
    from gpuobjects.resources import scene_dir

    r = run("bench", scene_dir() / "paper_fig5.toml", "--frames", 2, "--warmup", 0, "--json", "--width", 64,
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    result = json.loads(r.stdout)
    assert result["programs"] == 3 and result["first_frame_ms"] > 0.0
    assert result["objects"] == {"sphere": 1, "quadric": 1}


def test_malformed_csg_tree_exits_2_and_writes_nothing(tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text('[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n[[object]]\ntype = "csg"\n'
                     'tree = "difference(ball, union(ball, cube)"\n[object.shapes.ball]\ntype = "sphere"\n'
                     'center = [0, 0, 0]\nradius = 1\n[object.shapes.cube]\ntype = "box"\ncenter = [0, 0, 0]\n'
                     'half_extents = [1, 1, 1]\n')
    r = run("render", scene, "-o", "x.png", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert "object[0] (csg): key 'tree': expected ',' or ')' at column 35" in r.stderr, r.stderr
    assert not (tmp_path / "x.png").exists()


def test_no_gl_context_exit_1_with_install_hint(tmp_path):
    env = {"GPUOBJECTS_GL_BACKEND": "x11", "DISPLAY": ":4242"}
    r = run("render", "-o", "x.png", cwd=tmp_path, env=env)
    assert r.returncode == 1, r.stderr
    assert "apt-get install libegl1 libgl1-mesa-dri libegl-mesa0" in r.stderr
    assert "Traceback" not in r.stderr and not any(tmp_path.iterdir())


def test_bench_reports_the_sphere_path_it_was_told(tmp_path, renderer):
    from gpuobjects.resources import scene_dir

    scene = scene_dir() / "bunny_spheres.toml"
    paths = ("quads", "points", "splat") if renderer.has_compute else ("quads", "points")
    for path in paths:
        r = run("bench", scene, "--frames", 1, "--warmup", 0, "--json", "--width", 48, "--sphere-path", path,
                cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        result = json.loads(r.stdout)
        assert result["sphere_paths"] == [path]
        assert result["floor_atomics"] == (path == "splat") and result["floor_ms"] > 0.0
    r = run("bench", scene, "--sphere-path", "sprites", cwd=tmp_path)
    assert r.returncode == 2 and "invalid choice" in r.stderr


def test_bench_reports_the_set_path_it_was_told(tmp_path, renderer):
    """The molecule's bonds (a cylinder set under ``set_splat_min``): ``auto`` keeps them on the
    quads, ``--set-path splat`` draws them by the compute path."""
    from gpuobjects.resources import scene_dir

    scene = scene_dir() / "molecule_ball_and_stick.toml"
    for path, frame_path in (("auto", "quads"), ("quads", "quads")) + ((("splat", "splat"),) if renderer.has_compute
                                                                      else ()):
        r = run("bench", scene, "--frames", 1, "--warmup", 0, "--json", "--width", 48, "--set-path", path,
                cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        result = json.loads(r.stdout)
        assert result["set_paths"] == [path if path != "auto" else "quads"]
        assert result["frame_set_paths"] == [frame_path]
    r = run("bench", scene, "--set-path", "sprites", cwd=tmp_path)
    assert r.returncode == 2 and "invalid choice" in r.stderr
