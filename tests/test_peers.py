"""The sphere-set benchmark's peers (gpuobjects.compare.peers): each draws the
same points, radii and camera as gpuobjects, and the rows that count against
the targets have one sample per pixel, as gpuobjects does. VTK's rows are
skipped where VTK is not installed (``pip install -e '.[peers]'``)."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from scipy.ndimage import binary_dilation

from support.scenes import Camera, scene
from gpuobjects import SphereSet
from gpuobjects.compare import peers
from gpuobjects.images import to_srgb8
from gpuobjects.loaders import generate_points

CAMERA = Camera(eye=[0.3, 0.4, 3.2], target=[0, 0, 0], fov_y=40, near=0.1, far=10, resolution=(160, 128))


def _spheres():
    rng = np.random.default_rng(4)
    return SphereSet(generate_points("blob", 300, 4), 0.12 * rng.uniform(0.6, 1.4, 300))


@pytest.mark.parametrize("kind", peers.PEERS)
def test_each_peer_draws_our_picture_with_the_samples_its_row_says(renderer, tmp_path, kind):
    if kind.startswith("vtk") and importlib.util.find_spec("vtk") is None:
        pytest.skip("VTK is not installed: pip install -e '.[peers]'")
    sc = scene(CAMERA, _spheres())
    ours = renderer.render(sc).coverage.astype(bool)
    npz = tmp_path / "set.npz"
    (obj,) = sc.objects
    np.savez(npz, centers=obj.centers, radii=obj.radii, **peers._camera_arrays(sc.camera))
    result = peers._peer(kind, npz, 1, ["--coverage", str(tmp_path / "coverage.npy"),
                                        "--frame", str(tmp_path / "frame.npy")])
    assert "error" not in result, result
    theirs = np.load(tmp_path / "coverage.npy")
    assert theirs.shape == ours.shape and ours.sum() > 4000
    pixels = np.load(tmp_path / "frame.npy")       # what the samples column compares
    assert pixels.shape == (*ours.shape, 3) and pixels.dtype == np.uint8
    far = ~binary_dilation(theirs | ours, iterations=2)
    background = np.unique(pixels[far], axis=0)
    assert len(background) == 1                     # one colour away from every sphere
    assert (pixels[theirs & ours] != background[0]).any(axis=-1).mean() > 0.99
    if kind.startswith("vtk"):          # ray cast as ours: the same outline, to the silhouette's pixels
        assert (theirs ^ ours).sum() <= 0.02 * ours.sum()
    else:                               # icospheres: inscribed polygons, up to 12 % short of each disc
        assert (theirs & ~ours).sum() <= 0.01 * ours.sum()
        assert theirs.sum() >= 0.85 * ours.sum()
    if kind.endswith("-default"):       # the multisampling that the one-sample rows leave out
        assert result["samples"] > 1
    else:
        assert result["samples"] == 1


def test_the_table_states_samples_and_counts_ours_as_the_best():
    rows = [{"scene": "s", "spheres": 10, "peer": "gpuobjects (splat)", "median_ms": 2.0, "renderer": "r",
             "size": [64, 48], "samples": 1},
            {"scene": "s", "spheres": 10, "peer": "VTK", "median_ms": 5.0, "samples": 4, "floor_ms": 0.5,
             "silhouette_aa": 0.03},
            {"scene": "s", "spheres": 10, "peer": "pyrender", "error": "not installed"}]
    for r in rows:
        if "median_ms" in r:
            r["fps"], r["times_ours"] = 1e3 / r["median_ms"], r["median_ms"] / 2.0
    rows[1]["x_floor"] = 10.0
    text = peers.markdown(rows, 20)
    assert "64 x 48" in text and "512 x 512" not in text
    assert "| s | 10 | VTK | 4 | 5.0 | 200.0 | 2.5 | 0.5 | 10.0 | 3 % |" in text
    assert "| s | 10 | gpuobjects (splat) | 1 | 2.0 | 500.0 | 1.0 | – | – | – |" in text
    assert "| s | 10 | pyrender | | – | – | not installed | – | – | – |" in text


def test_rows_are_counted_against_ours_at_equal_samples():
    rows = [{"scene": "s", "spheres": 10, "peer": "gpuobjects (splat)", "median_ms": 2.0, "samples": 1,
             "renderer": "r", "size": [64, 48]},
            {"scene": "s", "spheres": 10, "peer": "gpuobjects (quads)", "median_ms": 3.0, "samples": 1,
             "floor_ms": 1.5},
            {"scene": "s", "spheres": 10, "peer": "gpuobjects (splat)", "median_ms": 8.0, "samples": 4},
            {"scene": "s", "spheres": 10, "peer": "VTK", "median_ms": 5.0, "samples": 1},
            {"scene": "s", "spheres": 10, "peer": "VTK, its default multisampling", "median_ms": 12.0, "samples": 4},
            {"scene": "s", "spheres": 10, "peer": "VTK, 8 samples", "median_ms": 20.0, "samples": 8},
            {"scene": "s", "spheres": 10, "peer": "pyrender", "error": "not installed"}]
    out = peers.count_against_ours(rows)
    assert [r.get("times_ours") for r in out] == [1.0, 1.5, 1.0, 2.5, 1.5, None, None]
    assert [r.get("x_floor") for r in out] == [None, 2.0, None, None, None, None, None]
    assert "no gpuobjects row at these samples" in peers.markdown(out, 20)


def test_every_row_of_ours_has_the_floor_measured_before_it(renderer, tmp_path):
    toml = tmp_path / "set.toml"
    toml.write_text('[camera]\neye = [0.3, 0.4, 3.2]\ntarget = [0, 0, 0]\nfov_y = 40\nresolution = [64, 48]\n'
                    '[[object]]\ntype = "spheres"\ngenerate = "blob"\ncount = 200\nradius = 0.05\n')
    rows = peers.measure(toml, 1, peers=())
    assert {r["peer"] for r in rows} >= {"gpuobjects (quads)", "gpuobjects (points)", "gpuobjects (splat)"}
    for r in rows:
        assert r["floor_ms"] > 0.0 and r["x_floor"] == r["median_ms"] / r["floor_ms"]
    assert "| x floor |" in peers.markdown(rows, 1)


def test_the_edge_reached_tells_samples_that_antialias_from_a_pixel_decided_at_its_centre(renderer):
    """``silhouette_reach``: our frame of 4 rays a pixel colours a good share of the background
    pixels beside the spheres' outline in the frame of one (the silhouette's subpixel
    coverage); a frame whose pixels are each decided at their centre, as multisampling a
    fragment shader that discards beside the outline leaves them, colours none."""
    sc = scene(CAMERA, _spheres())
    single = renderer.render(sc)
    four = renderer.render(sc.with_camera(CAMERA.with_samples(4)))
    base, covered = to_srgb8(single.color), single.coverage
    reach = peers.silhouette_reach(to_srgb8(four.color), base, covered)
    assert 0.25 <= reach < 1.0
    assert peers.silhouette_reach(base, base, covered) == 0.0
    centred = to_srgb8(four.color)
    centred[~covered] = base[~covered]          # every pixel whose centre misses, left as at one sample
    assert peers.silhouette_reach(centred, base, covered) == 0.0
