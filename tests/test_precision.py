"""Resolution independence without a floor: every kind, zoomed 1e5 to 1e7 times into a
silhouette point, perspective and orthographic, against the float64 twin (silhouette
error bisected on the twin, depth), the choice of float32 or double per object and frame
(gpuobjects/precision.py), and the refusal beyond what float64 holds."""

from __future__ import annotations

import re

import numpy as np
import pytest

from gpuobjects import Camera, render_reference
from gpuobjects.compare.metrics import silhouette_error
from gpuobjects.compare.sweep import silhouette_point, zoomed
from gpuobjects.precision import BUDGET_DEPTH, BUDGET_PX, DOUBLE, FLOAT32, TWIN, TWO_FLOAT
from gpuobjects.primitives import KINDS
from support.frames import drawn_with_pass, interior
from support.scenes import scene, sphere

pytestmark = pytest.mark.gl

VIEW = np.array([0.45, 0.55, 1.0]) / np.linalg.norm([0.45, 0.55, 1.0])
ANGLE = 37.0            # degrees: a generic silhouette point (compare/stress_cells.py's ZOOM_ANGLE)


def framed(obj, projection, resolution=(64, 64)):
    """The object seen whole from 3.2 sizes away, and the silhouette point a zoom goes into."""
    lo, hi = obj.bounds()
    c, rho = 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo))
    cam = Camera(c + 3.2 * rho * VIEW, c, projection=projection, fov_y=40.0, view_height=2.6 * rho,
                 near=0.01 * rho, far=10.0 * rho, resolution=resolution)
    return cam, silhouette_point(scene(cam, obj), cam, angle=ANGLE)


def errors(renderer, sc):
    """(silhouette error px, max relative depth error one pixel from edges, the pass's precision)."""
    frame, chosen = drawn_with_pass(renderer, sc, lambda p: p.precision)
    ref = render_reference(sc)
    sil, _ = silhouette_error(frame.object_id > 0, ref.object_id > 0, sc, sc.camera)
    same = interior(ref.object_id, 1) & (frame.object_id > 0) & (ref.object_id > 0)
    depth = float((np.abs(frame.depth[same] - ref.depth[same]) / ref.depth[same]).max()) if same.any() else 0.0
    return sil, depth, chosen, int(same.sum())


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.TYPE)
def test_every_kind_stays_exact_zoomed_1e5_to_1e7_times(renderer, kind, projection):
    obj = kind.example(kind.EXAMPLES[0])
    cam, point = framed(obj, projection)
    for zoom in (1e5, 1e6, 1e7):
        cz = zoomed(cam, point, zoom)
        sil, depth, chosen, compared = errors(renderer, scene(cz, obj))
        assert chosen == DOUBLE, (zoom, chosen)
        assert compared > 500, (zoom, compared)
        assert sil <= BUDGET_PX and depth <= BUDGET_DEPTH, (kind.TYPE, projection, zoom, sil, depth)


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("drawn", ["sphere", "set"])
def test_a_sphere_a_hundred_million_views_wide_covers_every_pixel(renderer, drawn, projection):
    """Zoomed 1e5 and 1e7 times onto a point inside a sphere of radius 1000 (its bounding square
    1e8 and 1e10 views wide), every pixel the twin sees the sphere in shows it. Orthographic,
    the double variant's square went to the rasteriser as it was, and llvmpipe left three
    quarters of the frame empty; it is clamped to just beyond the viewport now, as the
    perspective square was already (shaders/primitives/sphere.glsl)."""
    from gpuobjects import SphereSet

    radius = 1000.0
    obj = sphere([0.0, 0.0, 0.0], radius) if drawn == "sphere" else SphereSet(np.zeros((1, 3)), np.array([radius]))
    inside = radius * np.array([0.3, np.sqrt(0.91), 0.0])
    for zoom in (1e5, 1e7):
        cam = Camera(inside + [0.5, 3.0, 2.0], inside, projection=projection, fov_y=40.0 / zoom,
                     view_height=2.0 / zoom, near=0.1, far=1e4, resolution=(64, 64))
        sc = scene(cam, obj)
        frame = renderer.render(sc)
        seen = render_reference(sc).object_id == 1
        assert seen.all(), (zoom, seen.mean())
        assert (frame.object_id == 1).all(), (zoom, (frame.object_id == 1).mean())


def test_an_unzoomed_object_runs_the_float_program_and_a_zoomed_one_the_double(renderer):
    sphere = KINDS[0].example()
    cam, point = framed(sphere, "perspective")
    for zoom, want in ((1.0, FLOAT32), (1e5, DOUBLE)):
        sc = scene(zoomed(cam, point, zoom), sphere)
        gpu = renderer.prepare(sc)
        try:
            renderer.draw(gpu, sc.camera, renderer.target(64, 64))
            assert gpu.passes[0].precision == want
        finally:
            gpu.release()
    def code(source):                    # the source without its comments
        return re.sub(r"//[^\n]*", "", source)

    double = ("PRECISE", "MESH_CLIP")      # (a mesh's triangles clipped in double: passes/mesh_clip.geom)
    float_sources = [code(p.source) for p in renderer.programs if not any(d in p.defines for d in double)]
    double_sources = [code(p.source) for p in renderer.programs if "PRECISE" in p.defines]
    assert float_sources and not any(re.search(r"\bdouble\b|\bdvec\d|\bdmat\d", s) for s in float_sources)
    assert double_sources and all(re.search(r"\bdvec3\b", s) for s in double_sources)


@pytest.mark.parametrize("kind", [k for k in KINDS if k.TYPE in ("quadric", "box", "cone", "conic")],
                         ids=lambda k: k.TYPE)
def test_no_jump_in_error_across_the_switch(renderer, kind):
    """A sweep of zooms through the switch from float32 to double: both targets hold at every
    one, and the choice switches once, from float32 to double."""
    obj = kind.example()
    cam, point = framed(obj, "perspective")
    chosen = []
    for zoom in np.geomspace(3.0, 3e4, 13):
        sil, depth, precision, _ = errors(renderer, scene(zoomed(cam, point, zoom), obj))
        assert sil <= BUDGET_PX and depth <= BUDGET_DEPTH, (zoom, precision, sil, depth)
        chosen.append(precision)
    assert FLOAT32 in chosen and DOUBLE in chosen
    assert chosen == sorted(chosen, key=[FLOAT32, DOUBLE].index), chosen     # float32 first, then double


def test_a_zoom_beyond_float64_is_refused_with_the_limit(tmp_path, capsys):
    from gpuobjects.cli import main

    path = tmp_path / "deep.toml"
    path.write_text('[camera]\neye = [0.0, 0.0, 5.0]\ntarget = [0.0, 1.0, 0.0]\nfov_y = 1e-11\n'
                    'resolution = [64, 64]\n[[object]]\ntype = "sphere"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n')
    status = main(["render", str(path), "-o", str(tmp_path / "out.png")])
    err = capsys.readouterr().err
    assert status == 2 and "beyond what float64 holds" in err and "the limit here is about fov_y" in err, err
    assert "deep.toml: object[0] (sphere): key 'fov_y'" in err and not (tmp_path / "out.png").exists()


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.TYPE)
def test_without_doubles_the_two_float_variant_casts_what_float32_cannot(renderer, kind, projection):
    """A context without GL_ARB_gpu_shader_fp64 (a stand-in for this one's limits: the GL 3.3
    floor) casts a zoomed object by the two-float variant, the double one rewritten onto pairs
    of floats (gpuobjects/gl/two_float.py): the same targets, 0.01 px and 1e-6, from a GLSL 3.30
    program with no double in it; the unzoomed frame still in float32."""
    r = renderer.with_limits(fp64=False)
    obj = kind.example(kind.EXAMPLES[0])
    cam, point = framed(obj, projection)
    sil, depth, chosen, compared = errors(r, scene(cam, obj))
    assert chosen == FLOAT32
    for zoom in (1e5, 1e7):
        sil, depth, chosen, compared = errors(r, scene(zoomed(cam, point, zoom), obj))
        assert chosen == TWO_FLOAT, (zoom, chosen)
        assert compared > 500, (zoom, compared)
        assert sil <= BUDGET_PX and depth <= BUDGET_DEPTH, (kind.TYPE, projection, zoom, sil, depth)
    two = [re.sub(r"//[^\n]*", "", p.source) for p in r.programs if "TWO_FLOAT" in p.defines]
    assert two and all(s.startswith("#version 330") for s in two)
    assert not any(re.search(r"\bdouble\b|\bdvec\d|\bdmat\d|fp64", s) for s in two)


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.TYPE)
def test_without_doubles_or_two_float_the_twin_casts_what_float32_cannot(renderer, kind, projection):
    """The last fallback (a view beyond two-float's 48 bits but within float64's, or a stand-in
    without the two-float variant): the object's float64 twin on the CPU
    (gpuobjects/gl/twin_pass.py), to the same targets."""
    r = renderer.with_limits(fp64=False, two_float=False)
    obj = kind.example(kind.EXAMPLES[0])
    cam, point = framed(obj, projection)
    for zoom in (1e5, 1e7):
        sil, depth, chosen, compared = errors(r, scene(zoomed(cam, point, zoom), obj))
        assert chosen == TWIN, (zoom, chosen)
        assert compared > 500, (zoom, compared)
        assert sil <= BUDGET_PX and depth <= BUDGET_DEPTH, (kind.TYPE, projection, zoom, sil, depth)


@pytest.mark.parametrize("limits, want", [({"fp64": False}, TWO_FLOAT), ({"fp64": False, "two_float": False}, TWIN)],
                         ids=["two-float", "twin"])
def test_without_doubles_the_frame_mixes_with_meshes_and_samples(renderer, limits, want):
    """Cast by the two-float variant or the twin, an object is depth tested against a mesh
    through it, keeps its id and normals, and at 4 samples casts each sample: the frame equals
    the one cast in double."""
    from support.scenes import plane_mesh

    sphere = KINDS[0].example()
    cam, point = framed(sphere, "perspective")
    cz = zoomed(cam, point, 1e4)
    lo, hi = sphere.bounds()
    c = 0.5 * (lo + hi)
    floor = plane_mesh(size=4.0, height=float(point[1]), offset=(float(c[0]), 0.0, float(c[2])))
    for samples in (1, 4):
        sc = scene(cz.with_samples(samples), sphere, floor)
        double = renderer.render(sc, normals=True)
        other = renderer.with_limits(**limits)
        frame, chosen = drawn_with_pass(other, sc, lambda p: p.precision)
        assert chosen == want
        twin = other.render(sc, normals=True)
        assert np.array_equal(double.object_id, twin.object_id)
        both = double.object_id == 1
        assert both.sum() > 500 and (double.object_id == 2).sum() > 500
        assert np.abs(double.depth[both] - twin.depth[both]).max() / double.depth[both].min() <= 1e-6
        assert np.abs(double.normal[both] - twin.normal[both]).max() <= 1e-5
        assert np.abs(double.color - twin.color).max() <= 2.0 / 255.0


def test_the_choice_without_doubles_is_two_float_then_the_twin():
    """Without doubles the two-float variant takes what float32 cannot hold, and the twin what
    two-float cannot (its 48 bits: a zoom of about 1e9 into a unit sphere here), before the
    refusal beyond float64."""
    from gpuobjects.precision import choose

    sphere = KINDS[0].example()
    cam, point = framed(sphere, "perspective", resolution=(512, 512))
    lo, hi = sphere.bounds()
    got = {}
    for zoom in (1.0, 1e5, 1e7, 1e9):
        cz = zoomed(cam, point, zoom)
        got[zoom] = choose(cz, cz.view_from_world(), lo, hi, curvature=sphere.curvature_radius(),
                           double_available=False, two_float_available=True)
        assert choose(cz, cz.view_from_world(), lo, hi, curvature=sphere.curvature_radius(),
                      double_available=True) == (FLOAT32 if zoom == 1.0 else DOUBLE)
    assert got == {1.0: FLOAT32, 1e5: TWO_FLOAT, 1e7: TWO_FLOAT, 1e9: TWIN}, got


def test_an_object_no_pixel_can_show_is_not_refused_however_far(renderer):
    """A sphere 1.2e13 to the side of a view that shows another (found by the fuzzer): float64
    could not hold its silhouette to 0.01 px there, and the frame was refused for an object it does
    not show. Outside the view by more than its rounding it is cast in float32 and the frame is
    the one without it; one that reaches into the view is not out of it (the refusal of one in
    view: test_a_zoom_beyond_float64_is_refused_with_the_limit)."""
    from gpuobjects.precision import choose, out_of_view
    from gpuobjects.scene import parse_scene

    body = ('[camera]\neye = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nresolution = [64, 40]\n'
            '[[object]]\ntype = "sphere"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n')
    far = '[[object]]\ntype = "sphere"\ncenter = [1.2e13, 0.0, 4.0]\nradius = 0.6\n'
    a, b = renderer.render(parse_scene(body + far)), renderer.render(parse_scene(body))
    np.testing.assert_array_equal(a.object_id, b.object_id)
    np.testing.assert_array_equal(a.depth, b.depth)
    assert (a.object_id == 1).sum() > 100

    cam = Camera([0.0, 0.0, 5.0], [0.0, 0.0, 0.0], resolution=(64, 40))
    v = cam.view_from_world()
    box = lambda c, r: (np.asarray(c) - r, np.asarray(c) + r)       # noqa: E731
    assert out_of_view(cam, v, *box([1.2e13, 0.0, 4.0], 0.6))          # beside the eye
    assert out_of_view(cam, v, *box([0.0, 0.0, 9.0], 0.5))             # behind it
    assert out_of_view(cam, v, *box([0.0, 0.0, -1e3], 0.5))            # past the far plane (100)
    assert not out_of_view(cam, v, *box([0.0, 0.0, 0.0], 1.0))
    edge = 5.0 * np.tan(np.radians(cam.fov_y) / 2.0)                  # the top edge of the view at z = 0
    assert not out_of_view(cam, v, *box([0.0, edge + 0.4, 0.0], 0.5))  # reaching into the view
    assert out_of_view(cam, v, *box([0.0, edge + 0.8, 0.0], 0.5))      # its far side 0.02 above it
    assert not out_of_view(cam, v, np.full(3, -np.inf), np.full(3, np.inf))
    assert choose(cam, v, *box([1.2e13, 0.0, 4.0], 0.6)) == FLOAT32


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_a_mesh_floor_a_billion_pixels_wide_covers_every_pixel(renderer, projection):
    """Zoomed 1e5 and 1e7 times onto a point of an 80-unit mesh floor, its two triangles 1e8 to
    1e10 pixels across: every pixel shows the floor, as the twin's do. Rasterised whole,
    llvmpipe left 6 % of the view empty at 1e5x and half of it at 1e7x; such triangles are
    clipped in double to just beyond the view first (MESH_CLIP, passes/mesh_clip.geom)."""
    from gpuobjects import Mesh
    from support.scenes import GREY

    corners = np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], dtype=np.float64) * 40.0
    floor = Mesh(corners, [[0, 2, 1], [0, 3, 2]], np.tile([0.0, 1.0, 0.0], (4, 1)), np.eye(4), GREY, "floor")
    target = np.array([0.37, 0.0, -0.21])
    for zoom in (1e5, 1e7):
        cam = Camera(target + [0.0, 0.8, 4.0], target, projection=projection, fov_y=40.0 / zoom,
                     view_height=2.0 / zoom, near=0.1, resolution=(48, 48))
        sc = scene(cam, floor)
        assert (render_reference(sc).object_id == 1).all()
        frame = renderer.render(sc)
        assert (frame.object_id == 1).all(), (zoom, (frame.object_id == 1).mean())


def test_clipped_triangles_draw_what_unclipped_ones_do(renderer, monkeypatch):
    """The clipping stage draws the frame the rasteriser draws from whole triangles where both
    can: every mesh of the default scene (shadows, a cube map, depth against the GPU Objects)
    through it at every frame, against the same frame without it: the same objects at every
    pixel but a few on edges, the same colour within 1/255 off them."""
    from gpuobjects.gl import passes
    from gpuobjects.gl.renderer import Renderer
    from gpuobjects.resources import default_scene_path
    from gpuobjects.scene import load_scene

    sc = load_scene(default_scene_path())
    whole = renderer.render(sc)
    monkeypatch.setattr(passes, "MESH_CLIP_PX", 0.0)
    r = Renderer(renderer.ctx)
    try:
        clipped = r.render(sc)
        assert any("MESH_CLIP" in p.defines for p in r.programs)
    finally:
        r.release()
    other = clipped.object_id != whole.object_id
    assert other.sum() <= 8, int(other.sum())
    off = np.abs(clipped.color[..., :3] - whole.color[..., :3]).max(-1)[interior(whole.object_id, 1)]
    assert off.max() <= 1.0 / 255.0, float(off.max()) * 255
