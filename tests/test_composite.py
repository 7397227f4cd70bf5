"""Depth plates: the Z conventions round-trip, `gpuobjects composite` keeps
the nearer per pixel, a pyrender plate composited equals the plug-in's
in-context frame, and plates that do not fit exit 2 and write nothing."""

from __future__ import annotations

import numpy as np
import OpenImageIO as oiio
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpuobjects import Camera
from gpuobjects.cli import main
from gpuobjects.composite import PLATE_DEPTHS, camera_to_plate_depth, plate_to_camera_depth

from support.frames import interior

W, H = 128, 96
CAMERAS = {
    "perspective": Camera([0.6, 2.2, 4.0], [0.0, 0.0, 0.0], fov_y=45.0, near=0.5, far=30.0, resolution=(W, H)),
    "orthographic": Camera([0.6, 2.2, 4.0], [0.0, 0.0, 0.0], projection="orthographic", view_height=4.0,
                           near=0.5, far=30.0, resolution=(W, H)),
}


# -- the conventions, no GL --------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(kind=st.sampled_from(sorted(CAMERAS)), convention=st.sampled_from(PLATE_DEPTHS),
       depth=st.floats(0.5, 29.0), seed=st.integers(0, 2 ** 16))
def test_each_convention_round_trips(kind, convention, depth, seed):
    """Depths inside [near, far) (window depth 1 is the far plane: nothing)."""
    camera = CAMERAS[kind]
    rng = np.random.default_rng(seed)
    d = np.minimum(depth * rng.uniform(1.0, 1.03, size=(H, W)), 29.9)
    z = camera_to_plate_depth(d, camera, convention)
    back = plate_to_camera_depth(z, camera, convention)
    np.testing.assert_allclose(back, d, rtol=1e-12 if convention != "ndc" else 1e-9)
    # stored as float32, as an EXR holds it
    back32 = plate_to_camera_depth(z.astype(np.float32), camera, convention)
    bound = 1e-6 if convention != "ndc" or kind == "orthographic" else 2e-7 * (d / camera.near).max() + 1e-6
    assert np.max(np.abs(back32 - d) / d) < bound


def test_conventions_mean_what_they_say():
    camera = CAMERAS["perspective"]
    d = np.full((H, W), 5.0)
    dist = camera_to_plate_depth(d, camera, "distance")
    # the corner ray is the longest; the centre rays have cos ~ 1
    assert dist[0, 0] > dist[H // 2, W // 2] > 5.0 - 1e-9
    _, dirs = camera.view_rays()
    np.testing.assert_allclose(dist * -dirs[..., 2], 5.0)
    ndc = camera_to_plate_depth(d, camera, "ndc")
    n, f = camera.near, camera.far
    np.testing.assert_allclose(ndc, (f + n) / (2 * (f - n)) - f * n / ((f - n) * 5.0) + 0.5)


@pytest.mark.parametrize("convention, empty", [("camera", [0.0, -1.0, np.nan, np.inf]),
                                               ("distance", [0.0, -2.0, np.nan, np.inf]),
                                               ("ndc", [1.0, np.inf, np.nan])])
def test_empty_plate_pixels_are_infinitely_far(convention, empty):
    z = np.array(empty, dtype=np.float32).reshape(1, -1)
    camera = CAMERAS["perspective"].with_resolution(len(empty), 1)
    assert np.all(np.isinf(plate_to_camera_depth(z, camera, convention)))


# -- the command -------------------------------------------------------------
SCENE = """
[camera]
eye = [0.6, 2.2, 4.0]
target = [0.0, 0.0, 0.0]
fov_y = 45.0
near = 0.5
far = 30.0
resolution = [{w}, {h}]

[[material]]
name = "red"
color = [1.0, 0.08, 0.05]
specular = 0.2
shininess = 32.0

{lights}

[[object]]
type = "sphere"
center = [0.2, 0.3, 0.1]
radius = 0.8
material = "red"
"""


def write_scene(path, lights="", w=W, h=H):
    path.write_text(SCENE.format(w=w, h=h, lights=lights))
    return path


def write_plate(path, color, z, channels=("R", "G", "B", "A", "Z")):
    h, w = z.shape
    planes = {"R": color[..., 0], "G": color[..., 1], "B": color[..., 2], "A": color[..., 3], "Y": color[..., 0],
              "Z": z}
    data = np.stack([planes[c] for c in channels], axis=-1).astype(np.float32)
    spec = oiio.ImageSpec(w, h, len(channels), oiio.FLOAT)
    spec.channelnames = channels
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), spec) and out.write_image(np.ascontiguousarray(data))
    out.close()
    return path


def read_exr(path):
    inp = oiio.ImageInput.open(str(path))
    spec = inp.spec()
    px = inp.read_image(oiio.FLOAT).reshape(spec.height, spec.width, spec.nchannels)
    inp.close()
    return px, tuple(spec.channelnames)


@pytest.fixture(scope="module")
def mesh_plate(renderer):
    """A plate from gpuobjects itself: a tilted plane mesh, camera depth."""
    from support.scenes import plane_mesh, scene

    frame = renderer.render(scene(CAMERAS["perspective"], plane_mesh(size=3.0, height=0.0)))
    return frame


@pytest.mark.gl
def test_composite_keeps_the_nearer_in_every_convention(tmp_path, renderer, mesh_plate):
    from support.scenes import plane_mesh

    from gpuobjects.scene import Scene, load_scene

    scene_path = write_scene(tmp_path / "s.toml")
    camera = CAMERAS["perspective"]
    outputs = {}
    for convention in PLATE_DEPTHS:
        z = camera_to_plate_depth(mesh_plate.depth, camera, convention)
        plate = write_plate(tmp_path / f"plate_{convention}.exr", mesh_plate.color, z)
        out = tmp_path / f"out_{convention}.exr"
        assert main(["composite", str(plate), str(scene_path), "-o", str(out), "--plate-depth", convention]) == 0
        px, names = read_exr(out)
        assert names == ("R", "G", "B", "A", "Z")
        outputs[convention] = (px[..., :4], plate_to_camera_depth(px[..., 4], camera, convention))
    # the reference: one frame of plane and sphere together, the twin-checked renderer's
    loaded = load_scene(scene_path)
    together = renderer.render(Scene(camera, (plane_mesh(size=3.0, height=0.0),) + loaded.objects, loaded.lights))
    inside = interior(together.object_id, 1)
    for convention, (color, depth) in outputs.items():
        rel = np.abs(depth[inside] - together.depth[inside]) / together.depth[inside]
        assert rel.max() < 1e-5, (convention, rel.max())
        sphere_px = inside & (together.object_id == 2)
        assert sphere_px.sum() > 1000
        assert np.abs(color[sphere_px, :3] - together.color[sphere_px, :3]).max() < 1e-5
        plane_px = inside & (together.object_id == 1)
        assert np.array_equal(color[plane_px], mesh_plate.color[plane_px])


@pytest.mark.gl
def test_composite_at_four_samples_is_per_sample(tmp_path, renderer, mesh_plate):
    """``--samples 4``: per sample, the nearer of the plate's pixel and the GPU Object's ray
    through that sample, then the box filter. Against the twin through the GPU's own sample
    positions, edge pixels included; the plate's own pixels stay bit for bit, Z is the pixel
    centre's."""
    from gpuobjects.reference import render_reference, unstable_pixels
    from gpuobjects.scene import load_scene
    from support.tolerances import COLOR_TOL

    if 4 not in renderer.limits.sample_counts:
        pytest.skip("no 4-sample frames here")
    camera = CAMERAS["perspective"]
    scene_path = write_scene(tmp_path / "s.toml")
    plate = write_plate(tmp_path / "plate.exr", mesh_plate.color, mesh_plate.depth.astype(np.float32))
    out, one = tmp_path / "out.exr", tmp_path / "one.exr"
    assert main(["composite", str(plate), str(scene_path), "-o", str(out), "--samples", "4"]) == 0
    assert main(["composite", str(plate), str(scene_path), "-o", str(one)]) == 0
    px, _ = read_exr(out)
    px1, _ = read_exr(one)
    assert np.array_equal(px[..., 4], px1[..., 4])
    sphere_scene = load_scene(scene_path)
    expected = np.zeros((H, W, 4))
    doubtful = np.zeros((H, W), dtype=bool)
    hits = np.zeros((H, W))
    offsets = renderer.multisample_target(8, 8, 4).sampling.offsets()
    plate_depth = mesh_plate.depth.astype(np.float32).astype(np.float64)
    for offset in offsets:
        ref = render_reference(sphere_scene, camera, offset=tuple(offset))
        ours = ref.coverage & (ref.depth < plate_depth)
        expected += np.where(ours[..., None], ref.color, mesh_plate.color)
        hits += ours
        doubtful |= unstable_pixels(sphere_scene, camera, eps_px=1e-3, offset=tuple(offset))
        with np.errstate(invalid="ignore"):         # inf - inf where neither holds anything
            doubtful |= ref.coverage & (np.abs(ref.depth - plate_depth) < 1e-4 * plate_depth)
    expected /= len(offsets)
    edge = (hits > 0) & (hits < len(offsets)) & ~doubtful
    assert edge.sum() >= 60
    err = np.abs(px[..., :4] - expected).max(axis=-1)
    assert err[~doubtful].max() <= COLOR_TOL, f"{err[~doubtful].max() * 255:.2f}/255 off"
    untouched = (hits == 0) & ~doubtful
    assert np.array_equal(px[untouched, :4], mesh_plate.color[untouched])


@pytest.mark.gl
def test_a_pyrender_plate_composited_equals_the_in_context_frame(tmp_path, renderer):
    """pyrender renders its meshes alone; the plate (linear colour, camera Z)
    composited with the sphere equals the plug-in's one-framebuffer frame."""
    pytest.importorskip("pyrender")
    from gpuobjects import pyrender as gpr
    from support.pyrender_scene import SPHERE, pyrender_scene
    import pyrender

    scene = pyrender_scene(pyrender.PerspectiveCamera(yfov=np.radians(45.0), znear=0.5, zfar=30.0))
    with gpr.OffscreenRenderer(W, H) as plugin:
        in_context, in_depth = plugin.render(scene, [SPHERE], flags=pyrender.RenderFlags.RGBA)
        alone, alone_depth = plugin.render(scene, [], flags=pyrender.RenderFlags.RGBA)
    lights = gpr.lights_from_pyrender(scene, [SPHERE])
    toml = []
    for light in lights:
        toml.append(f'[[light]]\ntype = "{light.type}"\ncolor = {list(light.color)}\nintensity = {light.intensity!r}')
        if light.type == "directional":
            toml.append(f"direction = {list(light.vector)}")
    scene_path = write_scene(tmp_path / "s.toml", "\n".join(toml))
    linear = (alone.astype(np.float64) / 255.0)
    linear[..., :3] **= gpr.OUTPUT_GAMMA
    plate = write_plate(tmp_path / "plate.exr", linear, alone_depth.astype(np.float32))
    out = tmp_path / "out.exr"
    assert main(["composite", str(plate), str(scene_path), "-o", str(out)]) == 0
    px, _ = read_exr(out)
    encoded = np.round(255.0 * np.clip(px[..., :3], 0, 1) ** (1.0 / gpr.OUTPUT_GAMMA))
    from support.pyrender_scene import twin
    ts, camera = twin(scene, "perspective")
    from gpuobjects.reference import render_reference

    ref = render_reference(ts, camera)
    inside = interior(ref.object_id, 1)
    assert np.abs(encoded[inside] - in_context[inside, :3]).max() <= 1
    # the sphere's Z is the pixel centre's (pyrender's own depth read back keeps one of its samples')
    z = px[..., 4]
    hit = inside & (ref.object_id == 3)
    rel = np.abs(z[hit] - ref.depth[hit]) / ref.depth[hit]
    assert rel.max() < 1e-5, rel.max()


@pytest.mark.parametrize("case, message", [
    ("size", "plate is 64 x 48 pixels but the scene's camera renders 128 x 96"),
    ("no z", "lacks channel(s) Z"),
    ("no rgb", "lacks channel(s) R, G, B"),
    ("ndc negative", "lie outside [0, 1]"),
    ("ndc of camera depth", "lie outside [0, 1]"),
    ("missing", "plate not found"),
    ("not an image", "cannot read the plate"),
    ("png output", "use a .exr name"),
])
def test_plates_that_do_not_fit_exit_2_and_write_nothing(tmp_path, capsys, case, message):
    scene_path = write_scene(tmp_path / "s.toml")
    color = np.zeros((H, W, 4), dtype=np.float32)
    z = np.full((H, W), 3.0, dtype=np.float32)
    plate = tmp_path / "plate.exr"
    out = tmp_path / "out.exr"
    args = []
    if case == "size":
        write_plate(plate, color[:48, :64], z[:48, :64])
    elif case == "no z":
        write_plate(plate, color, z, channels=("R", "G", "B", "A"))
    elif case == "no rgb":
        write_plate(plate, color, z, channels=("Y", "Z"))
    elif case == "ndc negative":
        write_plate(plate, color, np.full((H, W), -0.5, dtype=np.float32))
        args = ["--plate-depth", "ndc"]
    elif case == "ndc of camera depth":
        write_plate(plate, color, z)
        args = ["--plate-depth", "ndc"]
    elif case == "not an image":
        plate.write_text("not an image")
    elif case == "png output":
        write_plate(plate, color, z)
        out = tmp_path / "out.png"
    if case == "size":
        out.write_bytes(b"keep me")
    status = main(["composite", str(plate), str(scene_path), "-o", str(out), *args])
    err = capsys.readouterr().err
    assert status == 2 and message in err and "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1
    if case == "size":
        assert out.read_bytes() == b"keep me"     # an existing output is never clobbered by a failed run
    else:
        assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]


@pytest.mark.gl
@pytest.mark.parametrize("convention", PLATE_DEPTHS)
def test_a_scene_over_its_own_plate_keeps_the_plate(tmp_path, convention, capsys, renderer):
    """Ties (the same surface, its Z formed from the same depth) keep the plate, bit for bit."""
    from gpuobjects.scene import load_scene

    scene_path = write_scene(tmp_path / "s.toml", w=48, h=36)
    frame = renderer.render(load_scene(scene_path))
    camera = CAMERAS["perspective"].with_resolution(48, 36)
    z = camera_to_plate_depth(frame.depth, camera, convention).astype(np.float32)
    plate = write_plate(tmp_path / "plate.exr", frame.color, z)
    out = tmp_path / "out.exr"
    assert main(["composite", str(plate), str(scene_path), "-o", str(out), "--plate-depth", convention]) == 0
    assert "nearer than the plate at 0 of" in capsys.readouterr().err
    again, _ = read_exr(out)
    assert np.array_equal(again[..., :4], frame.color)
    assert np.array_equal(again[..., 4], z, equal_nan=True)
