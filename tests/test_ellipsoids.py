"""Ellipsoid sets (gpuobjects/primitives/ellipsoids.py): each instance against the float64 twin
per pixel with a mesh through the set, per-ellipsoid colours, quaternions, the scene keys and
their errors. (The catalogue's layers run the set too: test_stress, test_precision.)"""

from __future__ import annotations

import numpy as np
import pytest

from support.frames import EdgeBand, interior
from support.scenes import CAMERA, Camera, error_of, plane_mesh, scene
from gpuobjects import EllipsoidSet, load_scene, render_reference
from gpuobjects.compare.stress_checks import surface_ids
from gpuobjects.lighting import Material
from gpuobjects.primitives.ellipsoids import quaternion_matrices

MATTE = Material("matte", (0.8, 0.8, 0.8), 0.0, 1.0)


def glyphs(n=120, seed=6, colors=True):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    return EllipsoidSet(rng.uniform(-0.8, 0.8, (n, 3)), rng.uniform(0.04, 0.25, (n, 3)), q, MATTE, "glyphs",
                        rng.uniform(0.05, 1.0, (n, 3)) if colors else None)


def test_quaternions_are_rotations_in_scipys_order():
    from scipy.spatial.transform import Rotation

    q = np.random.default_rng(1).normal(size=(20, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    np.testing.assert_allclose(quaternion_matrices(q), Rotation.from_quat(q).as_matrix(), atol=1e-12)


def test_the_twin_hits_the_surface_and_points_its_normals_out():
    e = glyphs(1, 3, colors=False)
    rng = np.random.default_rng(2)
    origins = e.centers + rng.normal(size=(500, 3)) * 3.0
    dirs = e.centers + rng.normal(size=(500, 3)) * 0.1 - origins
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    t, n, i = e.first_hit_index(origins, dirs, np.zeros(500), np.full(500, np.inf))
    hit = i == 0
    assert hit.sum() > 50
    p = origins[hit] + t[hit, None] * dirs[hit]
    u = (p - e.centers[0]) @ np.linalg.inv(e.frames[0]).T
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0, atol=1e-12)
    assert np.all(np.einsum("rk,rk->r", n[hit], dirs[hit]) < 0.0)


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_ellipsoid_sets_match_the_twin_with_a_mesh_through_them(renderer, projection):
    cam = Camera(eye=[0.4, 0.3, 3.2], target=[0, 0, 0], projection=projection, view_height=2.2, fov_y=40,
                 near=0.1, far=10, resolution=(80, 64))
    sc = scene(cam, glyphs(), plane_mesh(1.2, 0.02))
    frame = renderer.render(sc)
    ref = render_reference(sc)
    band = EdgeBand(sc, raster_eps_px=1.0 / 256)
    assert band.off(frame.object_id != ref.object_id).sum() == 0
    keep = interior(surface_ids(sc, ref), 1) & (ref.object_id == 1)
    assert keep.sum() > 300
    rel = np.abs(frame.depth[keep] - ref.depth[keep]) / ref.depth[keep]
    assert rel.max() <= 1e-5, rel.max()
    assert np.abs(frame.color[keep, :3] - ref.color[keep, :3]).max() <= 2.0 / 255


def _ellipsoids(extra):
    return CAMERA + f'[[object]]\ntype = "ellipsoids"\n{extra}\n'


def test_scene_keys_and_files(tmp_path):
    from gpuobjects.scene import parse_scene

    obj = parse_scene(_ellipsoids('centers = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]\naxes = [0.3, 0.2, 0.1]\n'
                                  'rotations = [[0.0, 0.0, 0.0, 2.0], [0.0, 0.0, 1.0, 1.0]]\n'
                                  'values = [0.0, 1.0]\ncolormap = "magma"')).objects[0]
    assert isinstance(obj, EllipsoidSet) and obj.axes.shape == (2, 3) and obj.colors.shape == (2, 3)
    np.testing.assert_allclose(obj.rotations[0], [0.0, 0.0, 0.0, 1.0])         # normalised
    np.save(tmp_path / "e.npy", np.array([[0, 0, 0, 0.3, 0.2, 0.1, 0, 0, 0, 1.0]] * 3))
    path = tmp_path / "s.toml"
    path.write_text(_ellipsoids('file = "e.npy"'))
    assert len(load_scene(path).objects[0]) == 3


@pytest.mark.parametrize("extra, key, words", [
    ('centers = [[0.0, 0.0, 0.0]]\naxes = [0.3, 0.0, 0.1]', "axes", "> 0"),
    ('centers = [[0.0, 0.0, 0.0]]\naxes = [0.3, 0.2, 0.1]\nrotations = [[0.0, 0.0, 0.0, 0.0]]', "rotations", "zero"),
    ('centers = [[0.0, 0.0, 0.0]]\naxes = [0.3, 0.2, 0.1]\ncolors = [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]', "colors",
     "1 colours"),
    ('centers = [[0.0, 0.0, 0.0]]\naxes = [0.3, 0.2, 0.1]\nvalues = [1.0]\ncolormap = "nope"', "colormap",
     "unknown colormap"),
])
def test_bad_keys_name_file_object_and_key(extra, key, words):
    err = error_of(_ellipsoids(extra))
    assert err.exit_status == 2 and err.file == "bad.toml" and err.where == "object[0] (ellipsoids)"
    assert err.key == key and words in err.message, err
