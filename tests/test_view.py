"""The interactive viewer, for real under Xvfb: it starts, draws, and its
window's pixels equal the headless render of the same view."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from gpuobjects import Renderer, load_scene
from gpuobjects import Mesh
from gpuobjects.primitives.meshing import pick_levels
from gpuobjects.resources import default_scene_path
from gpuobjects.images import read_image, to_srgb8
from gpuobjects.viewer import dolly, orbit, pan, pixel_size, zoom, zoom_by

from support.frames import interior

pytestmark = pytest.mark.gl
XVFB = shutil.which("xvfb-run")


def view(*args, cwd, display=True):
    env = dict(os.environ)
    command = [sys.executable, "-m", "gpuobjects", "view", *map(str, args)]
    if display:
        command = [XVFB, "-a", "-s", "-screen 0 640x480x24", *command]
    else:
        env.pop("DISPLAY", None)
        env.pop("WAYLAND_DISPLAY", None)
    return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=300, env=env)


def _headless(scene, w, h, renderer):
    cam = scene.camera.with_resolution(w, h)
    frame = renderer.render(scene, cam)
    return to_srgb8(frame.color), frame.object_id


@pytest.mark.skipif(XVFB is None, reason="xvfb-run is not installed (Debian: apt-get install xvfb)")
@pytest.mark.parametrize("show", [0, 1])
def test_screenshot_equals_the_headless_render(tmp_path, renderer, show):
    r = view(default_scene_path(), "--width", 160, "--height", 100, "--levels", "100,2000", "--show", show,
             "--frames", 3, "--screenshot", "shot.png", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    shot, _ = read_image(tmp_path / "shot.png")
    scene = load_scene(default_scene_path())
    if show:
        subject = next(o for o in scene.objects if o.TYPE != "mesh")
        name, mesh = pick_levels(subject, (100, 2000))[show - 1]
        objects = [Mesh.from_level(mesh, subject.material, name) if o is subject else o for o in scene.objects]
        scene = replace(scene, objects=tuple(objects))
    expected, ids = _headless(scene, 160, 100, Renderer(renderer.ctx))
    keep = interior(ids, 1) | (ids == 0)
    keep &= interior(ids == 0, 1) | interior(ids != 0, 1)          # away from every edge
    diff = np.abs(np.round(shot * 255).astype(int) - expected.astype(int))
    assert diff[keep].max() <= 1, diff[keep].max()


def test_no_display_is_a_clear_error(tmp_path):
    r = view("--frames", 1, cwd=tmp_path, display=False)
    assert r.returncode == 2 and "no display" in r.stderr and "xvfb-run" in r.stderr
    assert "Traceback" not in r.stderr


def test_camera_moves():
    cam = load_scene(default_scene_path()).camera
    d = np.linalg.norm(cam.eye - cam.target)
    turned = orbit(cam, 0.4, 0.2)
    assert np.isclose(np.linalg.norm(turned.eye - turned.target), d) and not np.allclose(turned.eye, cam.eye)
    moved = pan(cam, 0.1, -0.2)
    assert np.allclose(moved.eye - cam.eye, moved.target - cam.target) and not np.allclose(moved.eye, cam.eye)
    closer = dolly(cam, 2.0)
    assert np.isclose(np.linalg.norm(closer.eye - closer.target), 0.81 * d)
    assert np.isclose(pixel_size(cam, cam.target), 2.0 * d * np.tan(np.radians(cam.fov_y) / 2) / cam.height)


def test_zoom_narrows_the_view_about_its_centre():
    cam = load_scene(default_scene_path()).camera
    half = np.tan(np.radians(cam.fov_y) / 2)
    deep = zoom_by(cam, 1e7)
    assert np.allclose(deep.eye, cam.eye) and np.allclose(deep.target, cam.target)
    assert np.isclose(np.tan(np.radians(deep.fov_y) / 2), half / 1e7, rtol=1e-12)
    assert np.isclose(np.tan(np.radians(zoom(cam, 2.0).fov_y) / 2), 0.81 * half, rtol=1e-12)      # 10 % a step


@pytest.mark.skipif(XVFB is None, reason="xvfb-run is not installed (Debian: apt-get install xvfb)")
def test_the_window_stays_exact_zoomed_1e6_times_into_a_silhouette(tmp_path, renderer):
    """The viewer's own context (GLX under Xvfb) at 1e6x into a sphere's silhouette: its pixels
    are the headless render's (double precision both), and the silhouette runs through the view."""
    scene_path = tmp_path / "edge.toml"
    # from (0, 0, 5) the unit sphere's outline is the circle of radius sqrt(24)/5 at z = 1/5
    scene_path.write_text(f'[camera]\neye = [0.0, 0.0, 5.0]\ntarget = [{float(np.sqrt(24.0) / 5.0)!r}, 0.0, 0.2]\n'
                          'fov_y = 40.0\nresolution = [96, 64]\n[[object]]\ntype = "sphere"\n'
                          'center = [0.0, 0.0, 0.0]\nradius = 1.0\n')
    r = view(scene_path, "--zoom", "1e6", "--frames", 2, "--screenshot", "shot.png", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    shot, _ = read_image(tmp_path / "shot.png")
    scene = load_scene(scene_path)
    cam = zoom_by(scene.camera, 1e6)
    expected, ids = _headless(scene.with_camera(cam), 96, 64, Renderer(renderer.ctx))
    assert 0.2 < (ids > 0).mean() < 0.8, "the silhouette must cross the view"
    keep = interior(ids, 1) | interior(ids == 0, 1)
    diff = np.abs(np.round(shot * 255).astype(int) - expected.astype(int))
    assert diff[keep].max() <= 1, diff[keep].max()
