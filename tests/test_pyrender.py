"""The pyrender plug-in: GPU Objects drawn in pyrender's own framebuffer,
checked against the float64 twin of the same scene (pyrender's meshes as
gpuobjects meshes), and against analysis."""

from __future__ import annotations

import numpy as np
import pytest

from gpuobjects import Camera
from gpuobjects.reference import render_reference
from gpuobjects.scene import Scene

from support.frames import erode, interior

pyrender = pytest.importorskip("pyrender")
gpr = pytest.importorskip("gpuobjects.pyrender")

pytestmark = pytest.mark.gl

from support.pyrender_scene import EYE, H, SPHERE, TARGET, W, pyrender_scene, twin
@pytest.fixture(scope="module")
def plugin(renderer):
    with gpr.OffscreenRenderer(W, H) as r:
        yield r


def is_red(color):
    """The sphere's red, not the meshes' blue (by the majority of a pixel's samples)."""
    c = color.astype(np.int32)
    return c[..., 0] > c[..., 2]


def mesh_depth_tolerance(depth):
    """Half a pixel's depth change in x plus in y, and 1e-5 relative."""
    d = np.where(np.isfinite(depth), depth, np.nan)
    gy = np.fmax(np.abs(d[2:] - d[1:-1]), np.abs(d[:-2] - d[1:-1]))
    gx = np.fmax(np.abs(d[:, 2:] - d[:, 1:-1]), np.abs(d[:, :-2] - d[:, 1:-1]))
    tol = np.full(depth.shape, np.inf)
    tol[1:-1, 1:-1] = 0.5 * (gy[:, 1:-1] + gx[1:-1, :]) + 1e-5 * d[1:-1, 1:-1]
    return tol


CAMERAS = {
    "perspective": lambda: pyrender.PerspectiveCamera(yfov=np.radians(45.0), znear=0.5, zfar=30.0),
    "infinite far": lambda: pyrender.PerspectiveCamera(yfov=np.radians(45.0), znear=0.5),
    "orthographic": lambda: pyrender.OrthographicCamera(xmag=2.0 * W / H, ymag=2.0, znear=0.5, zfar=30.0),
}


def sample_offsets(renderer):
    """Where pyrender's 4 samples lie in a pixel (this driver's 4x pattern, read from a
    framebuffer of gpuobjects' own context)."""
    return renderer.multisample_target(8, 8, 4).sampling.offsets()


def sample_references(scene, camera, offsets):
    """The twin's frame through each sample of the pixel (``offsets``)."""
    return [render_reference(scene, camera, offset=tuple(offset)) for offset in offsets]


def same_at_every_sample(refs, ids):
    """Pixels whose every sample (the twin's frames ``refs``, :func:`sample_references`) sees
    the object ``ids`` (the centre's) shows."""
    same = np.ones(ids.shape, dtype=bool)
    for ref in refs:
        same &= ref.object_id == ids
    return same


def kept_sample_depth_error(depth, refs, mask):
    """The GPU Objects cast one ray per sample of pyrender's framebuffer, and pyrender's read
    back keeps one sample's depth per pixel: the largest relative error over ``mask`` against
    the twin's ray through that sample (``refs``, :func:`sample_references`), for the sample
    that fits (one for the whole frame)."""
    return min((np.abs(depth[mask] - ref.depth[mask]) / ref.depth[mask]).max() for ref in refs)


@pytest.mark.parametrize("kind", CAMERAS)
def test_visible_surface_per_pixel_equals_the_twin(plugin, renderer, kind):
    scene = pyrender_scene(CAMERAS[kind]())
    color, depth = plugin.render(scene, [SPHERE])
    assert color.shape == (H, W, 3) and color.dtype == np.uint8 and depth.dtype == np.float32
    ts, camera = twin(scene, kind)
    ref = render_reference(ts, camera)
    sphere_id = 3
    # away from silhouettes and the intersection curve (MSAA blends edge pixels)
    band = erode(ref.object_id == sphere_id, 1) | erode((ref.object_id != sphere_id), 1)
    mine = is_red(color)
    theirs = ref.object_id == sphere_id
    assert theirs[band].sum() > 400 and (~theirs[band]).sum() > 400
    assert np.array_equal(mine[band], theirs[band]), f"{np.sum(mine[band] != theirs[band])} pixels differ"
    # the sphere's depth is exact at the sample pyrender keeps (24-bit buffer: ~1e-6 relative here)
    inside = erode(theirs, 1)
    assert kept_sample_depth_error(depth, sample_references(ts, camera, sample_offsets(renderer)), inside) < 1e-5
    # pyrender's meshes: its multisampled depth resolves to one sample, up to
    # 3/8 pixel off the centre the twin casts through
    meshes = interior(ref.object_id, 1) & ref.coverage & ~theirs
    assert np.abs(depth[meshes] - ref.depth[meshes]).max() <= mesh_depth_tolerance(ref.depth)[meshes].max()
    assert np.all(np.abs(depth[meshes] - ref.depth[meshes]) <= mesh_depth_tolerance(ref.depth)[meshes])
    assert np.all(depth[~ref.coverage & erode(~ref.coverage, 1)] == 0.0)


def test_intersection_curve_where_analysis_puts_it(plugin):
    """The sphere meets the plane y = 0 in a circle: on its near arc, the
    plane lies just outside it on screen and the sphere just inside."""
    scene = pyrender_scene(CAMERAS["perspective"]())
    color, _ = plugin.render(scene, [SPHERE])
    mine = is_red(color)
    camera = gpr.camera_from_pyrender(scene, W, H)
    c, r = SPHERE.center, SPHERE.radius
    rho = np.sqrt(r * r - c[1] ** 2)
    angles = np.linspace(0.0, 2.0 * np.pi, 720, endpoint=False)
    radial = np.stack([np.cos(angles), np.zeros_like(angles), np.sin(angles)], axis=1)
    points = c * [1, 0, 1] + rho * radial
    near_arc = np.einsum("ik,ik->i", radial, EYE - points) > 0.5 * np.linalg.norm(EYE - points, axis=1)
    inside_box = np.all(np.abs(points - [0.9, 0.0, 0.6]) < [0.45, 1.0, 0.45], axis=1)
    keep = near_arc & ~inside_box

    def pixel(p):
        v = np.c_[p, np.ones(len(p))] @ camera.view_from_world().T
        clip = v @ camera.clip_from_view().T
        ndc = clip[:, :2] / clip[:, 3:]
        return np.stack([(ndc[:, 0] + 1) * 0.5 * W, (1 - ndc[:, 1]) * 0.5 * H], axis=1)

    on = pixel(points[keep])
    outward = pixel(points[keep] + 1e-3 * radial[keep]) - on
    outward /= np.linalg.norm(outward, axis=1, keepdims=True)
    checked = 0
    for p, n in zip(on, outward):
        out, inn = (p + 1.6 * n).astype(int), (p - 1.6 * n).astype(int)
        if not (0 <= min(out.min(), inn.min()) and max(out[0], inn[0]) < W and max(out[1], inn[1]) < H):
            continue
        assert not mine[out[1], out[0]] and mine[inn[1], inn[0]], f"curve off at pixel {p}"
        checked += 1
    assert checked > 100


def test_the_callers_context_and_state_survive(plugin, renderer):
    """gpuobjects' own context renders the same frame before and after the plug-in runs."""
    from support.scenes import scene as build

    small = build(Camera(EYE, TARGET, resolution=(48, 36)), SPHERE)
    before = renderer.render(small)
    plugin.render(pyrender_scene(CAMERAS["perspective"]()), [SPHERE])
    after = renderer.render(small)
    assert np.array_equal(before.color, after.color) and np.array_equal(before.depth, after.depth)
    # and the plug-in renders the same twice (no GL state left behind by either)
    scene = pyrender_scene(CAMERAS["perspective"]())
    a = plugin.render(scene, [SPHERE])
    b = plugin.render(scene, [SPHERE])
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_without_objects_it_is_pyrender(plugin):
    """No GPU Objects: pyrender's own picture; the depth is pyrender's, for a perspective camera."""
    scene = pyrender_scene(CAMERAS["perspective"]())
    color, depth = plugin.render(scene, [])
    assert not is_red(color).any()
    ts, camera = twin(scene, "perspective")
    ref = render_reference(Scene(camera, ts.objects[:2]), camera)
    hit = interior(ref.object_id, 1)
    assert np.all(np.abs(depth[hit] - ref.depth[hit]) <= mesh_depth_tolerance(ref.depth)[hit])


def test_depth_only_and_rgba_flags(plugin):
    scene = pyrender_scene(CAMERAS["perspective"]())
    color, depth = plugin.render(scene, [SPHERE], flags=pyrender.RenderFlags.RGBA)
    assert color.shape == (H, W, 4)
    only = plugin.render(scene, [SPHERE], flags=pyrender.RenderFlags.DEPTH_ONLY)
    assert np.array_equal(only, depth)


def test_centred_intrinsics_camera_equals_the_perspective_one(plugin):
    fy = 0.5 * H / np.tan(np.radians(22.5))
    a = plugin.render(pyrender_scene(CAMERAS["perspective"]()), [SPHERE])
    b = plugin.render(pyrender_scene(pyrender.IntrinsicsCamera(fy, fy, W / 2, H / 2, znear=0.5, zfar=30.0)),
                      [SPHERE])
    assert np.abs(a[0].astype(int) - b[0].astype(int)).max() <= 1
    np.testing.assert_allclose(a[1], b[1], rtol=1e-5)


@pytest.mark.parametrize("camera, message", [
    (lambda: pyrender.PerspectiveCamera(yfov=0.8, aspectRatio=2.0), "aspectRatio"),
    (lambda: pyrender.IntrinsicsCamera(100.0, 100.0, 10.0, H / 2), "principal point"),
])
def test_cameras_it_cannot_draw_are_refused(plugin, camera, message):
    with pytest.raises(ValueError, match=message):
        plugin.render(pyrender_scene(camera()), [SPHERE])


def test_segmentation_is_refused(plugin):
    with pytest.raises(ValueError, match="SEG"):
        plugin.render(pyrender_scene(CAMERAS["perspective"]()), [SPHERE], flags=pyrender.RenderFlags.SEG)


def test_lights_follow_pyrenders_scale():
    scene = pyrender.Scene(ambient_light=[0.2, 0.1, 0.0])
    pose = np.eye(4)
    scene.add(pyrender.DirectionalLight(color=[1.0, 0.5, 0.25], intensity=2.0), pose=pose)
    pose[:3, 3] = [0.0, 0.0, 3.0]
    scene.add(pyrender.PointLight(intensity=9.0), pose=pose)
    lights = {light.type: light for light in gpr.lights_from_pyrender(scene, [SPHERE])}
    np.testing.assert_allclose(lights["ambient"].radiance, [0.2, 0.1, 0.0])
    np.testing.assert_allclose(lights["directional"].radiance, np.array([1.0, 0.5, 0.25]) * 2.0 / np.pi)
    np.testing.assert_allclose(lights["directional"].vector, [0.0, 0.0, -1.0])
    r2 = np.sum((np.array([0.0, 0.0, 3.0]) - SPHERE.center) ** 2)
    np.testing.assert_allclose(lights["point"].intensity, 9.0 / (np.pi * r2))


@pytest.fixture(scope="module")
def sphere_set_twin(renderer):
    """A 2,000-sphere set in the pyrender scene and the twin's view of it, which the three paths
    share (five casts of the twin through the set, made once, not nine per path): (spheres, the
    pyrender scene, the twin's camera, its frame at the pixel centres, its frames at each of
    pyrender's samples)."""
    from gpuobjects import SphereSet

    rng = np.random.default_rng(5)
    centers = rng.uniform([-1.5, 0.0, -1.5], [1.5, 1.2, 1.5], size=(2000, 3))
    spheres = SphereSet(centers, np.full(2000, 0.06), material=SPHERE.material)
    scene = pyrender_scene(CAMERAS["perspective"]())
    ts, camera = twin(scene, "perspective")
    sc = Scene(camera, ts.objects[:2] + (spheres,))
    return spheres, scene, camera, render_reference(sc, camera), sample_references(sc, camera, sample_offsets(renderer))


@pytest.mark.parametrize("path", ["quads", "points", "splat"])
def test_sphere_sets_by_each_path_equal_the_twin(sphere_set_twin, path):
    """A 2,000-sphere set in pyrender's framebuffer, by quads, by points (at
    pyrender's depth mapping) and by the compute splat path (its depth atomics
    run forward in pyrender's mapping)."""
    spheres, scene, camera, ref, refs = sphere_set_twin
    with gpr.OffscreenRenderer(W, H, sphere_path=path) as r:
        assert r.renderer.sphere_path_for(spheres) == path
        color, depth = r.render(scene, [spheres])
    # every sample of the pixel sees the same object (the spheres are a few pixels wide)
    inside = interior(ref.object_id, 1) & same_at_every_sample(refs, ref.object_id)
    theirs = ref.object_id == 3
    assert theirs[inside].sum() > 300
    assert np.array_equal(is_red(color)[inside], theirs[inside])
    s = inside & theirs
    assert kept_sample_depth_error(depth, refs, s) < 1e-5


def test_silhouettes_are_antialiased_by_pyrenders_samples(plugin, renderer):
    """In pyrender's multisampled framebuffer every sample casts its own ray: each pixel's
    display colour is the mean over the samples of the twin's colour at that sample, encoded
    as pyrender encodes (``pow(linear, 1 / 2.2)``) and averaged by pyrender's resolve;
    edge pixels included (no meshes here, so every colour is the twin's)."""
    import pyrender as pr

    scene = pr.Scene(ambient_light=[0.15, 0.15, 0.15], bg_color=[0.0, 0.0, 0.0, 0.0])
    from gpuobjects.camera import look_at

    pose = np.linalg.inv(look_at(EYE, TARGET, [0.0, 1.0, 0.0]))
    scene.add(CAMERAS["perspective"](), pose=pose)
    scene.add(pr.DirectionalLight(intensity=3.0), pose=pose)
    color, _ = plugin.render(scene, [SPHERE])
    camera = gpr.camera_from_pyrender(scene, W, H)
    ts = Scene(camera, (SPHERE,), gpr.lights_from_pyrender(scene, (SPHERE,)))
    from gpuobjects.reference import unstable_pixels

    expected = np.zeros((H, W, 3))
    unstable = np.zeros((H, W), dtype=bool)
    hits = np.zeros((H, W))
    offsets = sample_offsets(renderer)
    for offset in offsets:
        ref = render_reference(ts, camera, offset=tuple(offset))
        display = np.clip(np.maximum(ref.color[..., :3], 0.0) ** (1.0 / gpr.OUTPUT_GAMMA), 0.0, 1.0)  # 8-bit buffer
        expected += np.where(ref.coverage[..., None], display, 0.0)
        hits += ref.coverage
        unstable |= unstable_pixels(ts, camera, eps_px=1e-3, offset=tuple(offset))
    expected *= 255.0 / len(offsets)
    edge = (hits > 0) & (hits < len(offsets)) & ~unstable
    assert edge.sum() >= 60
    err = np.abs(color.astype(np.float64) - expected).max(axis=-1)
    assert err[~unstable].max() <= 2.0, f"{err[~unstable].max():.2f} levels off at {np.argwhere(err > 2)[:4].tolist()}"


def test_a_failed_or_forgotten_plugin_frees_its_context(renderer):
    """A construction that fails (an unknown sphere path) frees what it made
    and puts the caller's context back; one never deleted is deleted by the
    garbage collector with a ResourceWarning, and the caller's frames stay the
    same through both."""
    import gc
    import warnings

    from support.scenes import scene as build

    small = build(Camera(EYE, TARGET, resolution=(48, 36)), SPHERE)
    before = renderer.render(small)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(ValueError, match="sphere"):
            gpr.OffscreenRenderer(W, H, sphere_path="nonsense")
        gc.collect()
    assert not [w for w in caught if issubclass(w.category, ResourceWarning)]
    after_failure = renderer.render(small)
    forgotten = gpr.OffscreenRenderer(W, H)
    forgotten.render(pyrender_scene(CAMERAS["perspective"]()), [SPHERE])
    with pytest.warns(ResourceWarning, match="not deleted"):
        del forgotten
        gc.collect()
    after_leak = renderer.render(small)
    for frame in (after_failure, after_leak):
        assert np.array_equal(before.color, frame.color) and np.array_equal(before.depth, frame.depth)


def test_gpu_objects_cast_into_and_receive_pyrenders_shadows(plugin):
    """Under RenderFlags.SHADOWS_DIRECTIONAL and a light straight down: a GPU Object sphere
    shadows pyrender's floor (dark exactly under its disk, off the maps' band), and a pyrender
    mesh slab shadows a GPU Object box under it; without the flag neither shadow is there."""
    from gpuobjects.camera import look_at
    from gpuobjects.primitives import Box
    import trimesh

    floor = trimesh.Trimesh(np.array([[-3, 0, -3], [3, 0, -3], [3, 0, 3], [-3, 0, 3]], dtype=np.float64),
                            [[0, 2, 1], [0, 3, 2]], process=False)
    slab = trimesh.creation.box(extents=[0.8, 0.1, 0.8])
    slab.apply_translation([1.2, 1.6, 0.0])
    scene = pyrender.Scene(ambient_light=[0.15, 0.15, 0.15], bg_color=[0.0, 0.0, 0.0, 0.0])
    grey = pyrender.MetallicRoughnessMaterial(baseColorFactor=[0.8, 0.8, 0.8, 1.0], metallicFactor=0.0,
                                              roughnessFactor=1.0)
    for mesh in (floor, slab):
        scene.add(pyrender.Mesh.from_trimesh(mesh, material=grey, smooth=False))
    eye = np.array([0.0, 4.0, 4.0])
    scene.add(pyrender.PerspectiveCamera(yfov=np.radians(45.0), znear=0.5, zfar=30.0),
              pose=np.linalg.inv(look_at(eye, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0])))
    down = np.linalg.inv(look_at([0.0, 5.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -1.0]))
    scene.add(pyrender.DirectionalLight(intensity=3.0), pose=down)
    ball = SPHERE.__class__.make([-1.0, 1.0, 0.0], 0.5, SPHERE.material)
    block = Box(np.array([1.2, 0.3, 0.0]), np.array([0.5, 0.3, 0.5]), material=SPHERE.material)
    flags = pyrender.RenderFlags.SHADOWS_DIRECTIONAL
    lit, depth = plugin.render(scene, [ball, block])
    shaded, _ = plugin.render(scene, [ball, block], flags=flags)
    camera = gpr.camera_from_pyrender(scene, W, H)
    o, d = camera.world_rays()
    p = o + (depth / (d @ camera.forward))[..., None] * d
    on_floor = (np.abs(p[..., 1]) < 0.05) & (depth > 0)
    r = np.hypot(p[..., 0] + 1.0, p[..., 2])
    under = on_floor & (r < 0.5 - 0.12)
    clear = on_floor & (r > 0.5 + 0.12) & (np.abs(p[..., 0] - 1.2) > 0.6)
    brightness = shaded.astype(np.float64).sum(axis=-1)
    before = lit.astype(np.float64).sum(axis=-1)
    assert under.sum() > 20 and clear.sum() > 200
    assert np.all(brightness[under] < 0.6 * before[under]), "the sphere casts no shadow on pyrender's floor"
    assert np.abs(brightness[clear] - before[clear]).max() <= 3 * 3, "shadow where the sphere casts none"
    top = (np.abs(p[..., 1] - 0.6) < 0.05) & (np.abs(p[..., 0] - 1.2) < 0.3) & (np.abs(p[..., 2]) < 0.3)
    assert top.sum() > 10
    assert np.all(brightness[top] < 0.6 * before[top]), "pyrender's slab casts no shadow on the GPU Object"
