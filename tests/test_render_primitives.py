"""Layer 2 for the analytic primitives: GL frames against the float64 twin
per pixel, at random poses over seven decades of scale, in perspective and
orthographic; spans against the twin's; bounding-area tightness."""

from __future__ import annotations

import numpy as np
import pytest

from support.scenes import LIGHTS, Camera, box_mesh, plane_mesh, scene
from gpuobjects import render_reference
from gpuobjects.primitives import Box, Cylinder, Quadric, Tetrahedron
from gpuobjects.reference import unstable_pixels
from support.catalogue import CLOSED, LABELS, camera_for, facing, make, tilted_plane
from support.frames import check_against_twin

pytestmark = pytest.mark.gl

SCALES = [10.0 ** k for k in range(-3, 4)]          # seven decades


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("kind", LABELS)
def test_primitive_matches_twin_over_seven_decades(renderer, kind, projection):
    """Depth <= 1e-5 relative, normals <= 0.01 degree, coverage exact off the
    1e-3 px band, at one random pose per scale; every other pose also cut
    by a tilted mesh plane, so the mixing with meshes is checked too."""
    rng = np.random.default_rng([LABELS.index(kind), projection == "orthographic"])
    for i, s in enumerate(SCALES):
        offset = s * rng.uniform(-20.0, 20.0, 3)
        obj = make(kind, rng, s, offset)
        cam = camera_for(rng, s, offset, projection, facing=facing(obj))
        objects = (obj, tilted_plane(rng, s, offset)) if i % 2 else (obj,)
        frame, ref, mask = check_against_twin(renderer, scene(cam, *objects), depth_rtol=1e-5, normal_deg=0.01,
                                              min_pixels=40)
        assert (mask & (ref.object_id == 1)).sum() >= 40, f"scale {s:g}: the primitive is barely visible"


@pytest.mark.parametrize("kind", CLOSED)
def test_spans_bracket_the_twins(renderer, kind):
    """Entry and exit of the first (and second) span per pixel equal the twin's."""
    rng = np.random.default_rng(100 + CLOSED.index(kind))
    for s in (1e-2, 1.0, 1e2):
        offset = s * rng.uniform(-5.0, 5.0, 3)
        obj = make(kind, rng, s, offset)
        cam = camera_for(rng, s, offset, "perspective", resolution=(56, 44))
        sc = scene(cam, obj)
        gl = renderer.spans(sc)
        o, d = cam.world_rays()
        spans = obj.spans(o.reshape(-1, 3), d.reshape(-1, 3))
        twin = np.full((len(spans), 2, 2), np.nan)
        twin[:, :spans.shape[1]] = spans[:, :2]
        twin = twin.reshape(gl.shape)
        unstable = unstable_pixels(sc)
        has_gl = np.isfinite(gl[..., 0, 0])
        has_twin = np.isfinite(twin[..., 0, 0])
        assert not (has_gl != has_twin)[~unstable].any(), "a pixel has a span in one and not the other"
        both = np.isfinite(gl) & np.isfinite(twin)
        both &= ~unstable[..., None, None]
        assert both.sum() >= 200
        err = np.abs(gl[both] - twin[both]) / np.maximum(np.abs(twin[both]), s)
        assert err.max() <= 1e-5, f"span end off by {err.max():.3g} (relative)"
        assert np.all(gl[..., 0][both[..., 0]] <= gl[..., 1][both[..., 1]] + 1e-6 * s * 10)


@pytest.mark.parametrize("obj", [
    Box([0.0, 0.0, 0.0], [2.0, 1.5, 1.8]),
    Quadric(np.diag([1 / 4.0, 1 / 2.25, 1 / 3.0, -1.0])),
    Cylinder.make([0.0, -2.0, 0.0], [0.0, 2.0, 0.0], 1.5),
    Tetrahedron.regular([0.0, 2.5, 0.0], [0.0, -1.0, 0.0], 7.0),
], ids=lambda o: o.TYPE)
def test_camera_inside_a_solid_sees_its_inner_faces(renderer, obj):
    """The eye inside: the bound still covers the screen, the far side is
    drawn at its analytic depth, its outward normal points away from the eye."""
    cam = Camera(eye=[0.1, 0.2, 0.3], target=[0.4, -0.1, -1.0], fov_y=70.0, near=0.05, resolution=(64, 48))
    frame, ref, _ = check_against_twin(renderer, scene(cam, obj), min_pixels=1500)
    assert frame.coverage.all()
    o, d = cam.world_rays()
    assert np.all(np.einsum("ijk,ijk->ij", ref.normal, d) > 0.0), "the inner faces face away from the eye"


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("kind", ["box", "quadric ellipsoid", "cylinder", "cone", "tetrahedron", "quadric hyperboloid"])
def test_primitive_crossing_the_near_plane_is_cut_cleanly(renderer, kind, projection):
    rng = np.random.default_rng(7)
    obj = make(kind, rng, 1.0, (0.0, 0.0, 0.0))
    cam = Camera(eye=[0.3, 0.2, 3.0], target=[0.0, 0.0, 0.0], projection=projection, view_height=3.0, fov_y=50.0,
                 near=2.8, far=10.0, resolution=(72, 60))
    frame, ref, _ = check_against_twin(renderer, scene(cam, obj), min_pixels=100)
    o, d = cam.world_rays()
    inner = np.einsum("ijk,ijk->ij", np.nan_to_num(ref.normal), d) > 0.0
    assert (inner & frame.coverage).sum() > 20, "the cut should show the inside"


def test_primitives_beside_meshes_occlude_both_ways(renderer):
    """A box in front of a mesh plane and a mesh box in front of a cylinder, one frame."""
    cam = Camera(eye=[0.0, 1.2, 6.0], target=[0.0, 0.2, 0.0], fov_y=40.0, resolution=(120, 80))
    sc = scene(cam, plane_mesh(size=3.0, height=-0.5), Box([-1.0, 0.0, 1.0], [0.5, 0.5, 0.5], [0, 1, 0, 25]),
               Cylinder.make([1.2, -0.5, -0.5], [1.2, 1.2, -0.5], 0.6), box_mesh([1.0, 0.2, 0.8], [0.6, 0.6, 0.6]))
    frame, ref, _ = check_against_twin(renderer, sc)
    for k in range(1, 5):
        assert (frame.object_id == k).sum() > 100


def test_bounding_areas_are_tight_and_never_the_whole_screen(renderer):
    """Fragments invoked per covered pixel on a standard view: at least 1
    (the bound covers the shape: checked per pixel above) and at most 2.5
    (an open hyperboloid in its box and a cone seen along its axis are the loosest)."""
    rng = np.random.default_rng(3)
    cam = Camera(eye=[1.5, 2.0, 5.0], target=[0.0, 0.0, 0.0], fov_y=40.0, resolution=(160, 120))
    for kind in LABELS:
        obj = make(kind, rng)
        sc = scene(cam, obj)
        fragments = renderer.bound_fragments(sc)[1]
        covered = render_reference(sc).coverage.sum()
        assert covered > 500, kind
        assert 0.99 * covered <= fragments <= 2.5 * covered, f"{kind}: {fragments / covered:.2f} fragments per pixel"


def test_program_holds_only_its_primitive(renderer):
    """A primitive's program includes its own chunk, not the others'."""
    cam = Camera(eye=[0.0, 0.0, 5.0], target=[0.0, 0.0, 0.0], resolution=(32, 32))
    gpu = renderer.prepare(scene(cam, Box([0, 0, 0], [1, 1, 1])))
    from gpuobjects.gl.passes import View

    program = gpu.passes[0].program(View(cam, LIGHTS, normals=False, mesh_writes_depth=False))
    gpu.release()
    assert "hits_box" in program.source
    assert "hits_quadric" not in program.source and "axial_hits" not in program.source


def test_gallery_scene_matches_twin(renderer):
    """The shipped gallery (every primitive beside the ground mesh) against the
    twin, at a reduced size; the torus is left out (its brute-force mesh twin is slow)."""
    from dataclasses import replace

    from gpuobjects import load_scene
    from gpuobjects.resources import scene_dir

    sc = load_scene(scene_dir() / "gallery.toml")
    sc = replace(sc, objects=tuple(o for o in sc.objects if o.name != "torus"))
    sc = sc.with_camera(sc.camera.with_resolution(128, 72))
    frame, ref, _ = check_against_twin(renderer, sc, min_pixels=2000)
    assert len(np.unique(frame.object_id)) == len(sc.objects) + 1, "every object must be visible"
