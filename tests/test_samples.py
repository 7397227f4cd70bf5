"""Frames of N samples per pixel (gpuobjects/gl/samples.py): every sample its own
ray, against the float64 twin cast through the GPU's own sample positions."""

from __future__ import annotations

import numpy as np
import pytest

from gpuobjects import Renderer, SphereSet, render_reference
from gpuobjects.errors import InputError
from gpuobjects.reference import unstable_pixels
from gpuobjects.scene import parse_scene
from support.catalogue import LABELS, camera_for, facing, make, tilted_plane
from support.cli import run
from support.frames import raster_band
from support.scenes import Camera, plane_mesh, scene, sphere
from support.tolerances import COLOR_TOL, EDGE_BAND_PX

pytestmark = pytest.mark.gl

SAMPLES = 4
"""The count every GL context here multisamples at (llvmpipe: 4 only)."""


@pytest.fixture(scope="module")
def sampling(renderer):
    if SAMPLES not in renderer.limits.sample_counts:
        pytest.skip(f"this context has no {SAMPLES}-sample frames")
    return renderer.multisample_target(8, 8, SAMPLES).sampling


def twin_samples(sc, camera, sampling, renderer, band=True):
    """The twin through each of the GPU's sample positions: (coverage fraction, mean colour,
    pixels with a sample within the edge band; None with ``band=False``: :func:`sample_band`)."""
    alpha = np.zeros(camera.resolution[::-1])
    color = np.zeros((*camera.resolution[::-1], 3))
    for offset in sampling.offsets():
        ref = render_reference(sc, camera, offset=tuple(offset))
        alpha += ref.object_id > 0
        color += ref.color[..., :3]
    n = len(sampling.positions)
    return alpha / n, color / n, (sample_band(sc, camera, sampling, renderer) if band else None)


def sample_band(sc, camera, sampling, renderer):
    """Pixels with a sample within the edge band (17 casts of the twin a sample)."""
    unstable = np.zeros(camera.resolution[::-1], dtype=bool)
    for offset in sampling.offsets():
        unstable |= unstable_pixels(sc, camera, eps_px=EDGE_BAND_PX, raster_eps_px=raster_band(renderer),
                                    offset=tuple(offset))
    return unstable


@pytest.mark.parametrize("kind", LABELS)
def test_alpha_is_the_twins_coverage_at_the_gpus_samples(renderer, sampling, kind):
    """Per kind, perspective: alpha = the share of the GPU's sample positions whose twin ray
    hits, exactly, at every pixel with no sample in the edge band; interior 1, background 0."""
    rng = np.random.default_rng([LABELS.index(kind), 26])
    obj = make(kind, rng)
    cam = camera_for(rng, 1.0, (0.0, 0.0, 0.0), "perspective", resolution=(48, 40), facing=facing(obj))
    cam = cam.with_samples(SAMPLES)
    sc = scene(cam, obj)
    frame = renderer.render(sc)
    alpha, _, unstable = twin_samples(sc, cam, sampling, renderer)
    edge = (alpha > 0) & (alpha < 1) & ~unstable
    assert edge.sum() >= 20, f"only {edge.sum()} edge pixels"
    wrong = (frame.color[..., 3] != alpha) & ~unstable
    assert not wrong.any(), (f"{wrong.sum()} pixels' alpha is not the samples' coverage, e.g. at "
                             f"{np.argwhere(wrong)[:4].tolist()}: {frame.color[..., 3][wrong][:4]} vs {alpha[wrong][:4]}")
    assert np.all(frame.color[..., 3][(alpha == 1) & ~unstable] == 1.0)
    assert np.all(frame.color[..., 3][(alpha == 0) & ~unstable] == 0.0)


CROSSINGS = """
[camera]
eye = [0, 0, 4]
target = [0, 0, 0]
[[material]]
name = "blue"
color = [0.2, 0.3, 0.85]
[[object]]
type = "cylinder"
start = [-1.0, 0.2, 0.0]
end = [1.0, 0.6, 0.2]
radius = 0.35
material = "blue"
[[object]]
type = "csg"
tree = "difference(cube, ball)"
[object.shapes.cube]
type = "box"
center = [1.2, 0.4, -0.6]
half_extents = [0.4, 0.4, 0.4]
[object.shapes.ball]
type = "sphere"
center = [1.5, 0.7, -0.3]
radius = 0.5
"""
"""A cylinder and a CSG for the crossings (the sphere, set and meshes are made in code)."""


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_crossings_are_antialiased_per_sample(renderer, sampling, projection):
    """A GPU Object cut by a mesh, two GPU Objects crossing, a CSG and a sphere set: the
    resolved colour is the mean of the twin's colours at the GPU's samples (each sample its
    own ray and its own depth test), within the shading tolerance, at every pixel with no
    sample in the edge band, edge pixels included."""
    rng = np.random.default_rng(7)
    cam = Camera(eye=[0.3, 1.6, 4.2], target=[0.0, 0.2, 0.0], projection=projection, fov_y=40.0, view_height=3.2,
                 near=0.1, far=50.0, resolution=(64, 56), samples=SAMPLES)
    parsed = parse_scene(CROSSINGS)
    blob = SphereSet(rng.uniform(-0.4, 0.4, (40, 3)) + [-1.2, 0.5, -0.4], np.full(40, 0.12))
    sc = scene(cam, sphere((0.0, 0.4, 0.0), 0.7), *parsed.objects, blob, tilted_plane(rng, 1.0, (0.0, 0.3, 0.0)),
               plane_mesh(height=-0.4))
    frame = renderer.render(sc)
    alpha, color, unstable = twin_samples(sc, cam, sampling, renderer)
    compared = ~unstable
    partial = compared & np.any(np.abs(color - color.mean(axis=(0, 1))) > 0, axis=-1)
    err = np.abs(frame.color[..., :3] - color).max(axis=-1)
    assert err[compared].max() <= COLOR_TOL, (
        f"colour off the samples' mean by {err[compared].max() * 255:.2f}/255 at "
        f"{np.argwhere(compared & (err > COLOR_TOL))[:4].tolist()}")
    mixed = compared & (np.ptp(np.stack([render_reference(sc, cam, offset=tuple(o)).object_id
                                         for o in sampling.offsets()]), axis=0) > 0)
    assert mixed.sum() >= 100, f"only {mixed.sum()} pixels where the samples see different objects"
    assert partial.any()


def test_depth_ids_and_normals_stay_the_one_sample_frames(renderer):
    sc = scene(Camera(eye=[0.0, 1.0, 4.0], target=[0.0, 0.0, 0.0], resolution=(64, 48)),
               sphere((0.0, 0.2, 0.0), 0.8), plane_mesh())
    one = renderer.render(sc, normals=True)
    four = renderer.render(sc, sc.camera.with_samples(SAMPLES), normals=True)
    assert np.array_equal(one.object_id, four.object_id)
    assert np.array_equal(one.window_depth, four.window_depth)
    assert np.array_equal(one.normal, four.normal, equal_nan=True)
    assert not np.array_equal(one.color, four.color)


def test_shaded_and_masked_samples_are_the_same_frame(renderer, sampling):
    """One draw shaded per sample (GL 4.0) and one draw per sample under the sample mask (the
    GL 3.3 way, and the splat path's) cast the same rays: the same frame."""
    if not renderer.limits.sample_shading:
        pytest.skip("no sample shading here")
    rng = np.random.default_rng(3)
    cam = Camera(eye=[0.0, 1.2, 4.0], target=[0.0, 0.3, 0.0], resolution=(64, 48), samples=SAMPLES)
    blob = SphereSet(rng.uniform(-0.6, 0.6, (30, 3)) + [0.0, 0.5, 0.0], np.full(30, 0.15))
    sc = scene(cam, blob, make("cone", rng), tilted_plane(rng, 1.0, (0.0, 0.2, 0.0)))
    masked = Renderer(renderer.ctx, sample_mode="mask").render(sc)
    shaded = Renderer(renderer.ctx, sample_mode="shade").render(sc)
    assert np.abs(masked.color - shaded.color).max() <= 1e-6
    assert np.array_equal(masked.color[..., 3], shaded.color[..., 3])


@pytest.mark.parametrize("count", [150, 600])
def test_sphere_paths_agree_at_n_samples(renderer, sampling, count):
    """Quads, points (discs under multisampling) and the splat path (one pass per sample)."""
    rng = np.random.default_rng(count)
    cam = Camera(eye=[0.0, 0.5, 4.5], target=[0.0, 0.0, 0.0], resolution=(64, 56), samples=SAMPLES)
    blob = SphereSet(rng.uniform(-1.2, 1.2, (count, 3)), rng.uniform(0.03, 0.12, count))
    sc = scene(cam, blob, plane_mesh(height=-0.6))
    frames = {path: Renderer(renderer.ctx, sphere_path=path).render(sc) for path in ("quads", "points", "splat")}
    alpha, _, _ = twin_samples(sc, cam, sampling, renderer, band=False)
    unstable = None              # the band (68 casts of the twin) only where a frame's alpha differs
    for path, frame in frames.items():
        differ = frame.color[..., 3] != alpha
        if differ.any():
            unstable = sample_band(sc, cam, sampling, renderer) if unstable is None else unstable
            differ &= ~unstable
        assert not differ.any(), (path, int(differ.sum()))
        assert np.abs(frame.color - frames["quads"].color).max() <= 1.0 / 255.0, path


def test_meshes_writing_their_depth_are_exact_per_sample(renderer, sampling):
    """``frag_depth`` (GL < 4.5): meshes write their depth per sample (sample shading), so a
    sphere cut by a mesh is the same frame as with clip control."""
    if not renderer.limits.clip_control:
        pytest.skip("no clip control to compare with")
    rng = np.random.default_rng(5)
    cam = Camera(eye=[0.0, 1.0, 4.0], target=[0.0, 0.2, 0.0], resolution=(64, 48), samples=SAMPLES)
    sc = scene(cam, sphere((0.0, 0.3, 0.0), 0.8), tilted_plane(rng, 1.0, (0.0, 0.3, 0.0)))
    frag = Renderer(renderer.ctx, depth_mode="frag_depth").render(sc)
    clip = Renderer(renderer.ctx, depth_mode="clip_control").render(sc)
    assert np.array_equal(frag.color[..., 3], clip.color[..., 3])
    assert np.abs(frag.color - clip.color).max() <= 1.0 / 255.0


def test_a_sample_count_the_context_lacks_is_refused(renderer):
    sc = scene(Camera(eye=[0.0, 0.0, 4.0], target=[0.0, 0.0, 0.0], resolution=(16, 16), samples=64),
               sphere((0.0, 0.0, 0.0), 1.0))
    with pytest.raises(InputError, match=r"64 samples per pixel exceed this GL context's limit of \d+"):
        renderer.render(sc)
    two = renderer.with_limits(sample_counts=(4,), max_samples=4)
    with pytest.raises(InputError, match=r"draws frames of 1 or 4 samples per pixel, not 2"):
        two.render(sc.with_camera(sc.camera.with_samples(2)))


def test_samples_beyond_the_limit_exit_2(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[camera]\neye = [0, 0, 4]\ntarget = [0, 0, 0]\nresolution = [16, 16]\nsamples = 64\n'
                    '[[object]]\ntype = "sphere"\ncenter = [0, 0, 0]\nradius = 1\n')
    result = run("render", str(path), "-o", str(tmp_path / "o.png"), cwd=tmp_path)
    assert result.returncode == 2
    assert "samples" in result.stderr and "limit of" in result.stderr
    result = run("render", str(path), "--samples", "1", "-o", str(tmp_path / "o.png"), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert not (tmp_path / "bad.png").exists()
