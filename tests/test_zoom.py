"""The zoom demo: its measurements hold what analysis says, its outputs exist whole."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from PIL import Image

from gpuobjects import load_scene
from gpuobjects.compare.zoom import ZoomSettings, run, texture_view
from gpuobjects.primitives.meshing import pick_levels
from gpuobjects.resources import scene_dir
from support.cli import run as cli

pytestmark = pytest.mark.gl


@pytest.fixture(scope="module")
def ellipse_rows(renderer, tmp_path_factory):
    out = tmp_path_factory.mktemp("zoom")
    sc = load_scene(scene_dir() / "zoom_ellipse.toml")
    sc = sc.with_camera(sc.camera.with_resolution(64, 64))
    rows = run(renderer, sc, out, ZoomSettings(zooms=(1.0, 100.0, 1e4), levels=(100, 2000), animation_frames=4,
                                               animation_size=48))
    return rows, out


def test_procedural_stays_exact_while_texture_and_coarse_mesh_fall_apart(ellipse_rows):
    rows, _ = ellipse_rows
    err = {(r["path"], r["level"], r["zoom"]): r["silhouette_err_px_max"] for r in rows}
    for zoom in (1.0, 100.0, 1e4):
        assert err[("procedural", "exact", zoom)] <= 1e-3
    texture = [err[("texture", "64x64", z)] for z in (1.0, 100.0, 1e4)]
    assert texture[0] < 1.0 and texture[1] > 10.0, texture        # a texel is 100 px at 100x
    coarse = [err[(p, lv, z)] for (p, lv, z) in err if p == "mesh" and lv == "grid 32"]
    assert coarse[0] < 0.5 < coarse[1], coarse                     # a chord's sagitta grows with the zoom


def test_outputs_are_complete(ellipse_rows):
    rows, out = ellipse_rows
    with open(out / "zoom.csv") as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == len(rows) == 3 * 4                       # procedural, two mesh levels, texture
    sheet = Image.open(out / "contact_sheet.png")
    assert sheet.size[0] > 400 and sheet.size[1] > 300
    gif = Image.open(out / "zoom.gif")
    assert gif.n_frames == 4 and gif.size == (3 * 52, 52)
    assert Image.open(out / "silhouette_error_vs_zoom.png").size[0] > 300
    assert not [p for p in out.iterdir() if p.name.startswith(".")], "temporary files left behind"


def test_levels_are_picked_by_triangle_budget():
    obj = load_scene(scene_dir() / "zoom_ellipse.toml").objects[0]
    names = [name for name, _ in pick_levels(obj, (100, 500, 100))]
    assert names == ["grid 32", "grid 128"]


def test_texture_view_at_1x_is_the_texture(renderer):
    sc = load_scene(scene_dir() / "zoom_ellipse.toml")
    cam = sc.camera.with_resolution(48, 48)
    f = renderer.render(sc, cam)
    color, cov = texture_view(f.color[..., :3], f.object_id > 0, cam, cam)
    np.testing.assert_allclose(color, f.color[..., :3], atol=1e-6)
    np.testing.assert_array_equal(cov, f.object_id > 0)


def test_zoom_command_and_its_errors(tmp_path, renderer):
    scene = scene_dir() / "zoom_ellipse.toml"
    r = cli("zoom", scene, "-o", tmp_path / "out", "--width", 48, "--zooms", "1,30", "--levels", "100",
            "--frames", 2, "--at", "24,12", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert {p.name for p in (tmp_path / "out").iterdir()} == {"contact_sheet.png", "zoom.gif", "zoom.csv",
                                                              "silhouette_error_vs_zoom.png"}
    for args, words in ((("--zooms", "1,0.5"), "--zooms"), (("--at", "2,2"), "does not show the object"),
                        (("--at", "99,2"), "outside"), (("--levels", "ten"), "--levels"),
                        (("--frames", "1"), "--frames")):
        r = cli("zoom", scene, "-o", tmp_path / "bad", "--width", 48, *args, cwd=tmp_path)
        assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr, (args, r.stderr)
        assert not (tmp_path / "bad").exists() or not any((tmp_path / "bad").iterdir())
