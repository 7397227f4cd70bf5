"""Layer 2: GL rendering on the headless context checked per pixel against
the float64 twin (depth, coverage, visible object, normals, colour)."""

from __future__ import annotations

import numpy as np
import pytest

from support.scenes import GREY, RED, Camera, SphereSet, box_mesh, plane_mesh, scene, sphere
from support.frames import check_against_twin, interior, relative_depth_error
from gpuobjects import Material, Renderer, render_reference
from gpuobjects.reference import unstable_pixels

pytestmark = pytest.mark.gl


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("resolution", [(160, 96), (75, 130)])
def test_sphere_depth_and_coverage_match_twin(renderer, projection, resolution):
    cam = Camera(eye=[0.7, 0.9, 4.5], target=[0.1, 0.0, 0.0], projection=projection, fov_y=40.0,
                 view_height=3.2, near=0.5, far=20.0, resolution=resolution)
    sc = scene(cam, sphere([0.15, -0.1, 0.2], 1.1),
               sphere([-1.2, 0.6, -1.0], 0.5, GREY), sphere([1.5, -0.2, -2.0], 0.7, GREY))
    check_against_twin(renderer, sc)


def test_sphere_cut_by_mesh_plane_shows_analytic_intersection(renderer):
    """The visible surface per pixel equals the twin's, so the circle where
    the plane cuts the sphere lies where analysis puts it."""
    cam = Camera(eye=[0.0, 2.2, 4.0], target=[0.0, 0.0, 0.0], fov_y=45.0, resolution=(160, 120))
    sc = scene(cam, plane_mesh(size=3.0, height=0.0), sphere([0.0, 0.3, 0.0], 1.0))
    frame, ref, _ = check_against_twin(renderer, sc)
    # Pixels on both sides of the intersection circle are present: the curve was resolved.
    sphere_px = ref.object_id == 2
    plane_px = ref.object_id == 1
    assert sphere_px.sum() > 1000 and plane_px.sum() > 1000
    # Where the plane hides the lower cap, the sphere's analytic depth is behind the plane.
    # Check the boundary row by row: the first sphere pixel under the equator matches.
    boundary = sphere_px & np.roll(plane_px, -1, axis=0)
    assert boundary.sum() > 20


def test_mesh_in_front_of_sphere_and_sphere_in_front_of_mesh(renderer):
    cam = Camera(eye=[0.0, 0.5, 6.0], target=[0.0, 0.0, 0.0], fov_y=40.0, resolution=(140, 100))
    sc = scene(cam, box_mesh([-0.9, 0.0, 1.0], [0.8, 0.8, 0.8]), sphere([-0.6, 0.0, 0.0], 0.9),
               box_mesh([1.0, 0.0, -0.5], [1.2, 1.2, 1.2]), sphere([0.8, 0.1, 0.6], 0.5))
    frame, ref, _ = check_against_twin(renderer, sc)
    for k in range(1, 5):
        assert (frame.object_id == k).sum() > 100, f"object {k} is hidden; the test would prove nothing"


def test_near_far_1e6_sphere_on_plane_far_away_has_no_z_fighting(renderer):
    """near = 1, far = 1e6; a sphere of radius 300 resting on a plane 3e5
    away: per pixel the nearer surface wins as in the twin, even where the
    two are within a few 1e-5 of each other in depth."""
    d = 3.0e5
    cam = Camera(eye=[0.0, 0.1 * d, d], target=[0.0, 150.0, 0.0], fov_y=0.2, near=1.0, far=1e6,
                 resolution=(160, 120))
    plane = plane_mesh(size=2e4, height=0.0)
    sc = scene(cam, plane, sphere([0.0, 300.0, 0.0], 300.0))
    frame = renderer.render(sc)
    ref = render_reference(sc)
    unstable = unstable_pixels(sc)
    # Pixels where the twin's two surfaces are closer than float32 can order
    # are undecidable for any depth buffer; count them and keep them few.
    o, dirs = cam.world_rays()
    t_plane, _, _ = plane.first_hit(o.reshape(-1, 3), dirs.reshape(-1, 3), np.zeros(o.size // 3),
                                    np.full(o.size // 3, np.inf))
    t_sphere, _, _ = sc.objects[1].first_hit(o.reshape(-1, 3), dirs.reshape(-1, 3), np.zeros(o.size // 3),
                                             np.full(o.size // 3, np.inf))
    with np.errstate(invalid="ignore"):
        gap = np.abs(t_plane - t_sphere).reshape(ref.depth.shape) / ref.depth
    undecidable = gap < 1e-6
    assert undecidable.sum() < 0.01 * gap.size
    checked = ~unstable & ~undecidable
    both = np.isfinite(t_plane) & np.isfinite(t_sphere)
    assert (both.reshape(gap.shape) & checked).sum() > 3000, "too few pixels where both surfaces overlap"
    wrong = (frame.object_id != ref.object_id) & checked
    assert not wrong.any(), f"{wrong.sum()} pixels z-fight"
    rel = relative_depth_error(frame, ref, interior(ref.object_id) & (ref.object_id > 0))
    assert rel.max() < 1e-5


def test_world_offset_1e5_keeps_depth_exact(renderer):
    """Camera and objects 1e5 from the origin: depth error stays <= 1e-5 relative."""
    offset = np.array([1.0e5, -0.7e5, 0.4e5])
    cam = Camera(eye=offset + [0.5, 1.5, 4.0], target=offset, fov_y=45.0, resolution=(120, 90))
    sc = scene(cam, plane_mesh(size=3.0, height=-0.5, offset=offset), sphere(offset + [0.2, 0.2, 0.0], 0.8))
    check_against_twin(renderer, sc)


def test_camera_inside_sphere_shows_far_side(renderer):
    """Eye inside the sphere: the bounding area becomes the viewport and the
    inner (far) surface is drawn, lit on the side it is seen from."""
    cam = Camera(eye=[0.1, 0.2, 0.3], target=[0.0, 0.0, -1.0], fov_y=60.0, near=0.05, resolution=(64, 48))
    sc = scene(cam, sphere([0.0, 0.0, 0.0], 2.0), plane_mesh(size=1.0, height=-0.3, offset=(0, 0, -1.0)))
    frame, ref, _ = check_against_twin(renderer, sc, min_pixels=500)
    assert frame.coverage.all()


@pytest.mark.parametrize("path", ["quads", "points"])
@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_sphere_crossing_near_plane_is_cut_cleanly(renderer, projection, path):
    """The near plane cuts the sphere: where the front hit lies before near,
    the far (inner) surface behind the cut is shown, as for a mesh (by the
    points path too, which must leave such a sphere to its quads)."""
    cam = Camera(eye=[0.0, 0.0, 3.0], target=[0.0, 0.0, 0.0], projection=projection, view_height=3.0,
                 fov_y=50.0, near=2.6, far=10.0, resolution=(96, 80))
    sc = scene(cam, sphere([0.2, 0.0, 0.0], 1.0), plane_mesh(size=2.0, height=-0.2))
    frame, ref, _ = check_against_twin(Renderer(renderer.ctx, sphere_path=path), sc)
    o, d = cam.world_rays()
    inner = (ref.normal.reshape(-1, 3) * d.reshape(-1, 3)).sum(-1).reshape(ref.depth.shape) > 0
    assert (inner & (ref.object_id == 1)).sum() > 50, "the cut should show the inside"


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_a_mesh_crossing_near_is_cut_in_the_fallback_depth_mode_too(fallback_renderer, projection):
    """Without glClipControl the clip volume's z runs over [-w, w], so an
    orthographic mesh just before near was not clipped (its depth clamped to
    0, in front of everything): the mesh pass discards what lies before near."""
    cam = Camera(eye=[0.0, 1.0, 3.0], target=[0.0, 0.0, 0.0], projection=projection, view_height=3.0,
                 fov_y=50.0, near=2.6, far=10.0, resolution=(96, 80))
    sc = scene(cam, sphere([0.2, 0.0, 0.0], 0.6), plane_mesh(size=2.0, height=-0.2))
    check_against_twin(fallback_renderer, sc)


def test_sphere_set_from_inline_centres_one_draw(renderer):
    rng = np.random.default_rng(7)
    centers = rng.uniform(-1.5, 1.5, (60, 3))
    radii = rng.uniform(0.05, 0.3, 60)
    cam = Camera(eye=[0.0, 0.0, 6.0], target=[0.0, 0.0, 0.0], resolution=(128, 128))
    sc = scene(cam, SphereSet(centers, radii, RED))
    check_against_twin(renderer, sc)
    gpu = renderer.prepare(sc)
    assert gpu.memory_bytes() == 16 * 60, "16 bytes per sphere on the GPU"
    gpu.release()


def test_frag_depth_fallback_equals_clip_control(renderer, fallback_renderer):
    """Without glClipControl both passes write gl_FragDepth; the frame must not change."""
    cam = Camera(eye=[0.3, 1.5, 4.0], target=[0.0, 0.0, 0.0], resolution=(100, 80))
    sc = scene(cam, plane_mesh(size=2.0, height=0.0), sphere([0.0, 0.2, 0.0], 0.9),
               box_mesh([1.0, 0.3, 0.5], [0.5, 0.5, 0.5]))
    a = renderer.render(sc)
    b = fallback_renderer.render(sc)
    assert fallback_renderer.depth_mode == "frag_depth"
    both = a.coverage & b.coverage
    assert (a.object_id != b.object_id).sum() <= 3
    np.testing.assert_allclose(a.depth[both], b.depth[both], rtol=1e-6)
    check_against_twin(fallback_renderer, sc)


def test_materials_reach_the_pixels(renderer):
    """Per-object material colour: two spheres, two colours, both as the twin shades them."""
    cam = Camera(eye=[0.0, 0.0, 5.0], target=[0.0, 0.0, 0.0], resolution=(96, 64))
    blue = Material("blue", (0.1, 0.2, 0.9), 0.0, 1.0)
    sc = scene(cam, sphere([-1.0, 0.0, 0.0], 0.8), sphere([1.0, 0.0, 0.0], 0.8, blue))
    frame, _, _ = check_against_twin(renderer, sc)
    left = frame.color[frame.object_id == 1, :3].mean(axis=0)
    right = frame.color[frame.object_id == 2, :3].mean(axis=0)
    assert left[0] > left[2] and right[2] > right[0]


def test_frames_of_different_sizes_do_not_leak_viewports(renderer):
    """Regression: moderngl stores the viewport on the bound framebuffer, so
    a frame of another size in between must not clip the next frame."""
    sc = scene(Camera(eye=[0.0, 0.0, 0.5], target=[0.0, 0.0, 0.0], fov_y=60.0, near=0.05, resolution=(64, 48)),
               sphere([0.0, 0.0, 0.0], 2.0))
    small = sc.with_camera(sc.camera.with_resolution(40, 30))
    assert renderer.render(sc).coverage.all()
    assert renderer.render(small).coverage.all()
    assert renderer.render(sc).coverage.all()


@pytest.mark.parametrize("samples", [1, 4])
def test_a_frame_leaves_gl_state_as_other_code_expects(renderer, samples):
    """After a frame (clip distance 0 on, scissors, the sample mask, reversed Z's clip control
    and GREATER depth test inside it), the context is at GL's defaults again: another
    program's triangle that writes no clip distance covers its whole viewport, at the depth
    range GL's default clip control gives."""
    import moderngl

    from gpuobjects.gl.context import GL_CLIP_DISTANCE0, GL_SAMPLE_MASK

    if samples not in (1, *renderer.limits.sample_counts):
        pytest.skip(f"no {samples} samples here")
    rng = np.random.default_rng(3)
    cam = Camera(eye=[0.0, 0.5, 4.0], target=[0.0, 0.0, 0.0], resolution=(48, 40), samples=samples)
    blob = SphereSet(rng.uniform(-1.0, 1.0, (300, 3)), np.full(300, 0.08))
    sc = scene(cam, blob, sphere([0.0, 0.0, 0.0], 0.5), plane_mesh(height=-0.6))
    Renderer(renderer.ctx, sphere_path="splat" if renderer.limits.has_splat else "quads").render(sc)
    ctx, raw = renderer.ctx, renderer.raw
    assert not raw.is_enabled(GL_CLIP_DISTANCE0) and not raw.is_enabled(GL_SAMPLE_MASK)
    assert not raw.is_enabled(0x0C11) and not raw.is_enabled(0x0BE2)       # scissor test, blend
    assert raw.get_integer(0x0B74) == 0x0201                                  # depth func: LESS
    if renderer.limits.clip_control:
        assert raw.get_integer(0x935D) == 0x935E                              # clip depth: -1 to 1
    prog = ctx.program(vertex_shader="""#version 330
        void main() {
            vec2 xy = vec2(float((gl_VertexID & 1) << 2), float((gl_VertexID & 2) << 1)) - 1.0;
            gl_Position = vec4(xy, -0.5, 1.0);
        }""", fragment_shader="#version 330\nout vec4 c; void main() { c = vec4(1.0); }")
    fbo = ctx.framebuffer(color_attachments=[ctx.texture((16, 16), 4)], depth_attachment=ctx.depth_texture((16, 16)))
    fbo.use()
    ctx.viewport = (0, 0, 16, 16)
    fbo.clear(depth=1.0)
    ctx.vertex_array(prog, []).render(moderngl.TRIANGLES, vertices=3)
    drawn = np.frombuffer(fbo.read(components=4), dtype=np.uint8).reshape(16, 16, 4)
    depth = np.frombuffer(fbo.read(attachment=-1, components=1, dtype="f4"), dtype=np.float32)
    fbo.release()
    prog.release()
    assert (drawn == 255).all()
    np.testing.assert_allclose(depth, 0.25, atol=1e-6)       # z = -0.5 at GL's default depth range


@pytest.mark.parametrize("samples", [1, 4])
def test_a_frame_the_context_cannot_make_is_refused_naming_the_file(renderer, monkeypatch, tmp_path, samples):
    """A frame under the context's size limit whose attachments it still cannot allocate (llvmpipe
    here makes no texture over 1.5 GiB: an 11000 x 11000 frame) was a traceback from moderngl,
    "the framebuffer is not complete"; it is refused before any upload, naming the scene's file,
    the camera's resolution, the frame and what to do."""
    import moderngl

    from gpuobjects import InputError, load_scene
    from support.scenes import CAMERA, SPHERE

    path = tmp_path / "scene.toml"
    path.write_text(CAMERA.replace("[64, 48]", "[64, 48]\nsamples = %d" % samples) + SPHERE)
    sc = load_scene(path)
    r = Renderer(renderer.ctx)
    real = r.ctx.framebuffer

    def refuse(color_attachments=(), depth_attachment=None):
        if depth_attachment is not None and depth_attachment.samples == (samples if samples > 1 else 0):
            raise moderngl.Error("the framebuffer is not complete (INCOMPLETE_ATTACHMENT)")
        return real(color_attachments=color_attachments, depth_attachment=depth_attachment)

    monkeypatch.setattr(r.ctx, "framebuffer", refuse)
    with pytest.raises(InputError) as refused:
        r.check_limits(sc)
    assert str(refused.value.file) == str(path) and refused.value.where == "camera" and refused.value.key == "resolution"
    said = str(refused.value)
    assert "cannot hold a 64 x 48 frame" in said and "not complete" in said
    assert ("of 4 samples per pixel" in said and "fewer samples" in said) if samples > 1 else "samples" not in said
    monkeypatch.undo()
    assert r.render(sc).coverage.sum() > 0          # the context itself is unharmed


@pytest.mark.parametrize("name", ["mixed_occlusion.toml", "gallery.toml"])
def test_meshes_drawn_after_the_ray_cast_passes_give_the_scene_orders_frame(renderer, name):
    """``mesh_order="last"`` (``auto`` on llvmpipe, whose depth-writing ray-cast fragments are
    tested late: meshes after them are rejected before they are shaded) draws every ray-cast
    pass first and every mesh after, each group in the scene's order; the example scenes'
    frames (colour, depth, ids) are the scene order's bit for bit, at one sample and at four."""
    from dataclasses import replace

    from gpuobjects.resources import scene_dir
    from gpuobjects.scene import load_scene

    sc = load_scene(scene_dir() / name)
    scene_order, last = (Renderer(renderer.ctx, mesh_order=order) for order in ("scene", "last"))
    try:
        gpu = last.prepare(sc)
        kinds = [p.RAY_CAST for p in gpu.drawn]
        assert kinds == sorted(kinds, reverse=True) and False in kinds and True in kinds
        assert sorted(map(id, gpu.drawn)) == sorted(map(id, gpu.passes))
        assert [p for p in gpu.drawn if not p.RAY_CAST] == [p for p in gpu.passes if not p.RAY_CAST]
        auto = renderer.prepare(sc)
        ids = [p.object_id for p in auto.drawn]
        auto.release()
        assert ids == [p.object_id for p in (gpu.drawn if renderer.limits.late_depth_test else gpu.passes)]
        gpu.release()
        for samples in (1, 4):
            cam = replace(sc.camera, samples=samples)
            a, b = scene_order.render(sc, cam), last.render(sc, cam)
            assert (a.object_id != 0).any() and np.isin(a.object_id, [p.object_id for p in gpu.passes
                                                                       if not p.RAY_CAST]).any()
            for x, y in ((a.color, b.color), (a.object_id, b.object_id), (a.window_depth, b.window_depth)):
                assert np.array_equal(x, y), (name, samples, int((x != y).sum()))
    finally:
        scene_order.release()
        last.release()
