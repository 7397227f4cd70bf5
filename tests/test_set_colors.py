"""Per-instance colour of sets (gpuobjects/colors.py, SET_COLORS): each path shades each sphere
with its own albedo, colormapped values land on matplotlib's colours, bad keys exit 2."""

from __future__ import annotations

import numpy as np
import pytest

from support.frames import EdgeBand, interior
from support.scenes import CAMERA, Camera, error_of, scene
from gpuobjects import Renderer, SphereSet, render_reference
from gpuobjects import colors as set_colors
from gpuobjects.compare.stress_checks import surface_ids
from gpuobjects.gl.device import SplatOptions
from gpuobjects.lighting import Light, Material
from gpuobjects.loaders import generate_points

FLAT = (Light("ambient", intensity=1.0),)
"""Ambient light alone: a pixel's colour is its albedo times the light, so ratios are the albedo's."""
MATTE = Material("matte", (0.8, 0.8, 0.8), 0.0, 1.0)


@pytest.fixture(scope="module")
def paths(renderer):
    names = ("quads", "points", "splat") if renderer.has_compute else ("quads", "points")
    return {path: Renderer(renderer.ctx, sphere_path=path) for path in names}


def coloured_blob(n=600, seed=3):
    rng = np.random.default_rng(seed)
    centers = generate_points("blob", n, seed)
    return SphereSet(centers, 0.09 * rng.uniform(0.5, 1.5, n), MATTE, "blob", rng.uniform(0.02, 1.0, (n, 3)))


def test_pack_and_decode_are_srgb8_and_round_trip():
    c = np.array([[0.0, 0.5, 1.0], [0.2140, 0.0031308, 0.9]])
    words = set_colors.pack(c)
    assert words.dtype == np.uint32 and np.all(words >> 24 == 255)
    assert (words[0] & 0xFF, (words[0] >> 8) & 0xFF, (words[0] >> 16) & 0xFF) == (0, 188, 255)
    assert np.abs(set_colors.decode(words) - c).max() < 0.01
    np.testing.assert_array_equal(set_colors.pack(set_colors.decode(words)), words)


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_each_sphere_centre_pixel_has_its_own_colour(paths, projection):
    """Ambient light only: at the pixel through each sphere's centre the colour is that sphere's
    albedo times the light (its ratios are the colour's), on every path."""
    albedo = np.array([[1.0, 0.1, 0.1], [0.1, 0.9, 0.2], [0.15, 0.3, 1.0], [0.9, 0.8, 0.05]])
    centers = np.array([[-1.2, 0.0, 0.0], [-0.4, 0.0, 0.0], [0.4, 0.0, 0.0], [1.2, 0.0, 0.0]])
    cam = Camera(eye=[0.0, 0.0, 5.0], target=[0.0, 0.0, 0.0], projection=projection, view_height=1.5,
                 fov_y=20.0, near=0.1, far=20, resolution=(64, 16))
    sc = scene(cam, SphereSet(centers, 0.3, MATTE, "four", albedo), lights=FLAT)
    expected = set_colors.decode(set_colors.pack(albedo))
    columns = [int(round((x / (cam.half_extent[0] * (5.0 if projection == "perspective" else 1.0)) + 1) * 32 - 0.5))
               for x in centers[:, 0]]
    for name, r in paths.items():
        f = r.render(sc)
        for j, want in zip(columns, expected):
            got = f.color[8, j, :3]
            np.testing.assert_allclose(got, want, atol=1.5 / 255, err_msg=f"{name} column {j}")


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_every_path_shades_per_sphere_colours_as_the_twin(paths, projection):
    cam = Camera(eye=[0.4, 0.3, 3.0], target=[0, 0, 0], projection=projection, view_height=2.4, fov_y=40,
                 near=0.1, far=10, resolution=(80, 64))
    sc = scene(cam, coloured_blob())
    ref = render_reference(sc)
    band = EdgeBand(sc)
    keep = interior(surface_ids(sc, ref), 1) & (ref.object_id > 0)
    plain = Renderer(next(iter(paths.values())).ctx, sphere_path="quads").render(
        scene(cam, SphereSet(sc.objects[0].centers, sc.objects[0].radii, MATTE)))
    for name, r in paths.items():
        f = r.render(sc)
        assert band.off(f.object_id != ref.object_id).sum() == 0, name
        err = np.abs(f.color[keep, :3] - ref.color[keep, :3]).max()
        assert keep.sum() > 150 and err <= 2.0 / 255, (name, err * 255)
    # the colours are seen: the set without them differs widely
    assert np.abs(plain.color[keep, :3] - ref.color[keep, :3]).max() > 0.3


def test_colormap_values_land_on_matplotlibs_colours():
    import matplotlib

    values = np.array([0.0, 2.5, 5.0, 7.5, 10.0, 12.0])
    got = set_colors.colormap(values, "plasma", (0.0, 10.0))
    cmap = matplotlib.colormaps["plasma"]
    want = set_colors.srgb_decode(cmap(np.array([0.0, 0.25, 0.5, 0.75, 1.0, 1.0]))[:, :3])
    np.testing.assert_allclose(got, want, atol=1e-12)
    default = set_colors.colormap(values)           # viridis over the data's own range
    np.testing.assert_allclose(default[[0, -1]], set_colors.srgb_decode(
        matplotlib.colormaps["viridis"](np.array([0.0, 1.0]))[:, :3]), atol=1e-12)


def _spheres_scene(extra, tmp_path=None):
    return CAMERA + f"""
[[object]]
type = "spheres"
centers = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]
radius = 0.4
{extra}
"""


def test_scene_keys_read_colours_values_and_files(tmp_path):
    from gpuobjects.scene import parse_scene

    sc = parse_scene(_spheres_scene('colors = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]'), "s.toml")
    np.testing.assert_array_equal(sc.objects[0].colors, np.eye(3))
    sc = parse_scene(_spheres_scene('values = [1.0, 2.0, 3.0]\ncolormap = "coolwarm"\nvalue_range = [0.0, 4.0]'))
    np.testing.assert_allclose(sc.objects[0].colors, set_colors.colormap([1.0, 2.0, 3.0], "coolwarm", (0.0, 4.0)))
    np.save(tmp_path / "c.npy", np.full((3, 3), 0.25))
    np.save(tmp_path / "v.npy", np.array([3.0, 2.0, 1.0]))
    path = tmp_path / "s.toml"
    path.write_text(_spheres_scene('colors = "c.npy"'))
    from gpuobjects import load_scene
    assert np.all(load_scene(path).objects[0].colors == 0.25)
    path.write_text(_spheres_scene('values = "v.npy"'))
    assert load_scene(path).objects[0].colors.shape == (3, 3)
    assert parse_scene(_spheres_scene("")).objects[0].colors is None       # no colour asked: none carried


def test_ply_vertex_colours_are_srgb_decoded(tmp_path):
    import trimesh

    pc = trimesh.PointCloud(np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]]),
                            colors=np.array([[255, 0, 0, 255], [0, 128, 0, 255], [10, 20, 200, 255]], dtype=np.uint8))
    pc.export(tmp_path / "p.ply")
    path = tmp_path / "s.toml"
    path.write_text(CAMERA + '[[object]]\ntype = "spheres"\nfile = "p.ply"\nradius = 0.3\ncolors = "p.ply"\n')
    from gpuobjects import load_scene
    got = load_scene(path).objects[0]
    np.testing.assert_array_equal(got.pack_colors() & 0xFFFFFF,
                                  np.array([255, 128 << 8, 10 | 20 << 8 | 200 << 16], dtype=np.uint32))


@pytest.mark.parametrize("extra, key, words", [
    ('colors = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]', "colors", "3 colours"),
    ('colors = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 2.0, 1.0]]', "colors", "[0, 1]"),
    ('values = [1.0, 2.0, 3.0]\ncolormap = "no_such_map"', "colormap", "unknown colormap"),
    ('values = [1.0, 2.0, 3.0]\nvalue_range = [2.0, 2.0]', "value_range", "lo < hi"),
    ('values = [1.0, 2.0]', "values", "3 numbers"),
    ('colormap = "viridis"', "colormap", "give 'values'"),
    ('colors = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\nvalues = [1, 2, 3]', "values", "not both"),
])
def test_bad_colour_keys_name_file_object_and_key(extra, key, words):
    err = error_of(_spheres_scene(extra))
    assert err.exit_status == 2 and err.file == "bad.toml" and err.where == "object[0] (spheres)"
    assert err.key == key and words in err.message, err


def test_bad_colour_file_names_it(tmp_path):
    np.save(tmp_path / "c.npy", np.zeros((4, 3)))
    err = error_of(_spheres_scene('colors = "c.npy"'), tmp_path)
    assert err.key == "colors" and "c.npy" in err.message and "3 colours" in err.message
    assert err.where == "object[0] (spheres)" and err.file.endswith("bad.toml")


def test_colours_follow_the_set_through_windows_wide_spheres_samples_and_double(paths, renderer):
    """The splat path bound in two windows, its wide spheres (the pulled quads), four samples, and
    a view narrowed into double precision: every one shades each sphere with its own colour,
    as the quads do (the colours move with the spheres' cell order)."""
    if "splat" not in paths:
        pytest.skip("no GL 4.3")
    spheres = coloured_blob(1500, 5)
    close = Camera(eye=[0.2, 0.1, 1.1], target=[0, 0, 0], fov_y=60, near=0.45, far=10, resolution=(80, 64))
    sc = scene(close, spheres)
    ref = render_reference(sc)
    keep = interior(surface_ids(sc, ref), 1) & (ref.object_id > 0)
    windowed = Renderer(renderer.ctx, sphere_path="splat", splat=SplatOptions(max_side=6)).with_limits(
        storage_block=16 * 1400)                    # spheres over 6 pixels wide: the pulled quads
    gpu = windowed.prepare(sc)
    try:
        target = windowed.target(close.width, close.height)
        windowed.draw(gpu, close, target)
        (p,) = gpu.passes
        assert len(p.splat.windows()) == 2 and p.splat.wide_spheres() > 0
        f = target.read(close)
    finally:
        gpu.release()
    assert keep.sum() > 300 and np.abs(f.color[keep, :3] - ref.color[keep, :3]).max() <= 2.0 / 255
    sampled = scene(Camera(eye=[0.4, 0.3, 3.0], target=[0, 0, 0], fov_y=40, near=0.1, far=10, resolution=(48, 40),
                           samples=4), spheres)
    frames = {name: r.render(sampled).color for name, r in paths.items()}
    for name in ("points", "splat"):
        assert np.abs(frames[name] - frames["quads"]).max() <= 2.0 / 255, name
    # zoomed 1e5 times onto one sphere's edge: the double variant, the sphere's own colour
    c, r0 = spheres.centers[700], spheres.radii[700]
    eye = c + [0.0, 0.0, 3.0]
    zoom = Camera(eye=eye, target=c + [r0 * 0.5, 0.0, 0.0], fov_y=40e-5, near=0.01, far=10, resolution=(16, 16))
    sz = scene(zoom, SphereSet(spheres.centers[690:710], spheres.radii[690:710], MATTE, "", spheres.colors[690:710]))
    fz, rz = renderer.render(sz), render_reference(sz)
    hit = rz.object_id > 0
    assert hit.sum() > 100 and np.abs(fz.color[hit, :3] - rz.color[hit, :3]).max() <= 2.0 / 255


def test_a_pdb_set_colours_by_element_unless_told_otherwise(tmp_path):
    from gpuobjects import load_scene

    lines = "".join(f"ATOM  {i + 1:5d}  {e:<3s} ALA {c}   1    {i:8.3f}{0.0:8.3f}{0.0:8.3f}  1.00  0.00          {e:>2s}\n"
                    for i, (e, c) in enumerate([("C", "A"), ("O", "A"), ("N", "B"), ("S", "B")]))
    (tmp_path / "m.pdb").write_text(lines)
    path = tmp_path / "s.toml"
    path.write_text(CAMERA + '[[object]]\ntype = "spheres"\nfile = "m.pdb"\n')
    np.testing.assert_allclose(load_scene(path).objects[0].colors, set_colors.element_colors(["C", "O", "N", "S"]))
    path.write_text(CAMERA + '[[object]]\ntype = "spheres"\nfile = "m.pdb"\ncolor_by = "none"\n')
    assert load_scene(path).objects[0].colors is None                 # the material's colour, 16 bytes a sphere
    path.write_text(CAMERA + '[[object]]\ntype = "spheres"\nfile = "m.pdb"\ncolors = [[1, 0, 0], [0, 1, 0], '
                    '[0, 0, 1], [1, 1, 0]]\n')
    np.testing.assert_allclose(load_scene(path).objects[0].colors, [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0]])
    path.write_text(CAMERA + '[[object]]\ntype = "spheres"\nfile = "m.pdb"\ncolor_by = "chain"\n')
    got = load_scene(path).objects[0].colors
    assert np.all(got[0] == got[1]) and np.all(got[2] == got[3]) and np.any(got[0] != got[2])
    err = error_of(_spheres_scene('color_by = "element"'))
    assert err.exit_status == 2 and err.key == "color_by" and ".pdb" in err.message


def test_a_multisampled_splat_frame_comes_out_the_same_every_time(paths):
    """Four samples of a coloured set drawn again and again by the splat path, the frame read
    back each time: every frame is the first, bit for bit. Each sample's pass clears the
    per-pixel words the last one's resolve, repair and wide quads wrote; without the barrier
    before those clears (gpuobjects/gl/sphere_splat.py, ``_begin``) about one frame in a
    hundred on llvmpipe lost one sample of a pixel (0.25 off)."""
    if "splat" not in paths:
        pytest.skip("no GL 4.3")
    sampled = scene(Camera(eye=[0.4, 0.3, 3.0], target=[0, 0, 0], fov_y=40, near=0.1, far=10, resolution=(48, 40),
                           samples=4), coloured_blob(1500, 5))
    splat = paths["splat"]
    gpu = splat.prepare(sampled)
    cam = sampled.camera
    try:
        target = splat.target(cam.width, cam.height)
        frames = []
        for _ in range(400):
            splat.draw(gpu, cam, target)
            frames.append(target.read(cam).color)
    finally:
        gpu.release()
    first = frames[0]
    differing = [k for k, f in enumerate(frames) if not np.array_equal(f, first)]
    assert differing == []
    assert np.abs(first - paths["quads"].render(sampled).color).max() <= 2.0 / 255


def coloured_sets():
    """One coloured set of each kind, and a molecule (coloured by element)."""
    from gpuobjects import CylinderSet
    from gpuobjects.primitives.ellipsoids import EllipsoidSet
    from gpuobjects.primitives.molecule import Molecule

    rng = np.random.default_rng(8)
    starts = rng.uniform(-1.0, 1.0, (40, 3)) * [1.0, 0.6, 0.3]
    colours = rng.uniform(0.05, 1.0, (40, 2, 3))
    carbon = [[-1.17, 0.0, 0.0], [0.35, 0.0, 0.0], [0.85, 1.33, 0.0], [-1.54, -1.03, 0.0]]
    return {"spheres": coloured_blob(200),
            "cylinders": CylinderSet(starts, starts + rng.normal(size=(40, 3)) * 0.3, 0.12, True, MATTE,
                                     colors=colours),
            "ellipsoids": EllipsoidSet(starts, rng.uniform(0.05, 0.2, (40, 3)), material=MATTE, colors=colours[:, 0]),
            "molecule": Molecule(np.array(carbon) * 0.6, ("C", "C", "O", "H"), [(0, 1), (0, 3), (1, 2)],
                                 "ball_and_stick")}


@pytest.mark.parametrize("kind", ["spheres", "cylinders", "ellipsoids", "molecule"])
def test_coloured_sets_compile_and_shade_under_an_exact_light(paths, kind):
    """A coloured set beside an analytic sphere, under a light from behind the eye whose shadows
    are exact: every stage that decodes the colours compiles (its vertex and compute stages
    used to include the lighting, and with it the exact shadows' loop over occluders, which
    reads the fragment stage's object id: no program compiled), and the frame is the twin's."""
    cam = Camera(eye=[0.4, 0.3, 4.0], target=[0, 0, 0], fov_y=40, near=0.1, far=20, resolution=(80, 64))
    lights = (Light("ambient", intensity=0.3),
              Light("directional", vector=(-0.1, -0.075, -1.0), intensity=0.7, shadow="exact"))
    occluder = Material("grey", (0.5, 0.5, 0.5), 0.0, 1.0)
    from gpuobjects import Sphere

    sc = scene(cam, coloured_sets()[kind], Sphere.make([2.2, -1.4, -1.0], 0.3, occluder), lights=lights)
    ref = render_reference(sc)
    keep = interior(surface_ids(sc, ref), 1) & (ref.object_id == 1)
    assert keep.sum() > 100
    for name, r in paths.items():
        f = r.render(sc)
        err = np.abs(f.color[keep, :3] - ref.color[keep, :3]).max()
        assert err <= 2.0 / 255, (name, err * 255)
        if kind != "spheres":
            break                                   # the sphere paths draw the others alike
