"""Shadows (docs/shadows.md): the scene keys, the twin's shadow rays against the analytic
shadow, and GL's maps and exact shadow rays against the twin per pixel."""

from __future__ import annotations

import zlib
from dataclasses import replace

import numpy as np
import pytest
from scipy.ndimage import binary_dilation

from gpuobjects import Camera, Material, SphereSet
from gpuobjects.gl.renderer import Renderer
from gpuobjects.gl.shadows import directional_camera, scene_box
from gpuobjects.lighting import AmbientOcclusion, Light
from gpuobjects.primitives.kinds import MAX_EXACT_OCCLUDERS
from gpuobjects.reference import ambient_occlusion, light_visibility, render_reference, trace, visibility_frame
from gpuobjects.scene import Scene, parse_scene

from support.catalogue import CLOSED, make
from support.frames import interior
from support.programs import storage_blocks
from support.scenes import CAMERA, GREY, box_mesh, error_of, plane_mesh, sphere
from support.tolerances import COLOR_TOL

AMBIENT = 0.2
RADIUS = 0.5
HEIGHT = 1.0


def down(shadow, resolution=512):
    return (Light("ambient", intensity=AMBIENT),
            Light("directional", vector=(0.0, -1.0, 0.0), shadow=shadow, shadow_resolution=resolution))


def grounded(shadow, camera=None, resolution=512, *objects):
    """A sphere of radius 0.5 centred 1 above a mesh floor, lit straight down."""
    camera = camera or Camera(eye=[0.0, 3.0, 4.0], target=[0.0, 0.0, 0.0], fov_y=40.0, resolution=(96, 72))
    return Scene(camera, (plane_mesh(2.0), sphere([0.0, HEIGHT, 0.0], RADIUS), *objects), down(shadow, resolution))


def floor_points(sc):
    """(H, W, 3) world points the pixels see and (H, W) whether it is the floor (object 1)."""
    t, k, _, _, o, d, _ = trace(sc)
    p = (o + t[:, None] * d).reshape(sc.camera.height, sc.camera.width, 3)
    return p, (k == 0).reshape(sc.camera.height, sc.camera.width)


def under_disk(points):
    return np.hypot(points[..., 0], points[..., 2]) < RADIUS


def band(mask, pixels):
    """Pixels within ``pixels`` of an edge of ``mask``."""
    edge = mask ^ binary_dilation(mask) | mask ^ ~binary_dilation(~mask)
    return binary_dilation(edge, iterations=max(1, int(np.ceil(pixels))))


# -- scene keys ---------------------------------------------------------------------

def test_light_shadow_keys_parse():
    sc = parse_scene(CAMERA + """
[[light]]
type = "point"
position = [1.0, 2.0, 3.0]
shadow = "map"
shadow_resolution = 256
[[light]]
type = "directional"
direction = [0.0, -1.0, 0.0]
shadow = "exact"
""")
    assert [(l.shadow, l.shadow_resolution) for l in sc.lights] == [("map", 256), ("exact", 2048)]


@pytest.mark.parametrize("light, key, words", [
    ('type = "ambient"\nshadow = "map"', "shadow", "ambient light"),
    ('type = "directional"\ndirection = [0, -1, 0]\nshadow_resolution = 512', "shadow_resolution", "applies to"),
    ('type = "directional"\ndirection = [0, -1, 0]\nshadow = "soft"', "shadow", "soft"),
    ('type = "directional"\ndirection = [0, -1, 0]\nshadow = "map"\nshadow_resolution = 4', "shadow_resolution",
     "16"),
])
def test_bad_shadow_keys_name_the_light_and_key(light, key, words):
    exc = error_of(CAMERA + "[[light]]\n" + light + "\n")
    assert exc.key == key and "light[0]" in str(exc) and words in str(exc)


def test_more_than_eight_shadowed_lights_refused():
    lights = "".join(f'[[light]]\ntype = "point"\nposition = [{i}.0, 3.0, 0.0]\nshadow = "map"\n' for i in range(9))
    exc = error_of(CAMERA + lights)
    assert exc.key == "shadow" and "light[8]" in str(exc)


# -- the twin -------------------------------------------------------------------------

def test_twin_shadow_is_the_disk_under_the_sphere():
    """Lit straight down, the floor's shadowed points are exactly those under the sphere's disk,
    and they receive the ambient light alone."""
    sc = grounded("exact")
    points, floor = floor_points(sc)
    vis = visibility_frame(sc, light=1)
    assert floor.sum() > 2000 and under_disk(points)[floor].sum() > 100
    assert np.array_equal(vis[floor] == 0.0, under_disk(points)[floor])
    ref = render_reference(sc)
    shadowed = floor & under_disk(points)
    np.testing.assert_allclose(ref.color[shadowed, :3], np.broadcast_to(np.asarray(GREY.color) * AMBIENT, (shadowed.sum(), 3)),
                               rtol=0, atol=1e-12)
    unshadowed = render_reference(Scene(sc.camera, sc.objects, down("none")))
    assert np.array_equal(unshadowed.color[floor & ~under_disk(points)], ref.color[floor & ~under_disk(points)])


# -- GL against the twin ---------------------------------------------------------------

def shadowed_in(frame, floor):
    """Floor pixels the GL frame shades darker than halfway between ambient and lit."""
    lit = np.asarray(GREY.color) * (AMBIENT + 1.0)
    return floor & (frame.color[..., 1] < 0.5 * (lit[1] + GREY.color[1] * AMBIENT))


@pytest.mark.parametrize("shadow", ["exact", "map"])
def test_floor_shadow_against_the_disk(renderer, shadow):
    """The floor's shadowed pixels: those under the disk, off a 1-px band (exact) or the
    map's filter footprint (3 texels each side: the 3 x 3 filter, the normal offset)."""
    sc = grounded(shadow)
    frame = renderer.render(sc)
    points, floor = floor_points(sc)
    expected = floor & under_disk(points)
    if shadow == "exact":
        skip = band(expected, 1)
    else:
        cam = directional_camera(sc.lights[1], *scene_box(sc.objects, sc.camera), 512)
        texel = cam.view_height / 512
        r = np.hypot(points[..., 0], points[..., 2])
        skip = np.abs(r - RADIUS) < 3.0 * texel
    got = shadowed_in(frame, floor)
    wrong = (got != expected) & floor & ~skip
    assert not wrong.any(), f"{wrong.sum()} floor pixels shadowed wrongly, e.g. {np.argwhere(wrong)[:4].tolist()}"
    inside = expected & ~binary_dilation(~expected, iterations=2)
    assert inside.sum() > 50
    np.testing.assert_allclose(frame.color[inside, :3], np.broadcast_to(np.asarray(GREY.color) * AMBIENT, (inside.sum(), 3)),
                               atol=COLOR_TOL)


def compare_shadowed(renderer, sc, light=1, band_px=1.0, min_shadowed=30):
    """GL colour equals the twin's off the objects' edges and off ``band_px`` of the twin's
    shadow edges; returns the number of compared shadowed pixels."""
    frame = renderer.render(sc)
    ref = render_reference(sc)
    vis = visibility_frame(sc, light=light)
    shadow = np.nan_to_num(vis, nan=1.0) < 0.5
    compared = interior(ref.object_id, 1) & (ref.object_id > 0) & ~band(shadow, band_px)
    err = np.abs(frame.color[..., :3] - ref.color[..., :3]).max(axis=-1)
    assert err[compared].max() <= COLOR_TOL, (
        f"colour off by {err[compared].max() * 255:.1f}/255 at {np.argwhere(compared & (err > COLOR_TOL))[:4].tolist()}")
    assert (compared & shadow).sum() >= min_shadowed, f"only {(compared & shadow).sum()} shadowed pixels compared"
    return frame, ref


def texels_in_pixels(sc, light=1):
    """The map's texel over the frame's pixel at the scene's target: the map's band in pixels."""
    cam = directional_camera(sc.lights[light], *scene_box(sc.objects, sc.camera), sc.lights[light].shadow_resolution)
    texel = cam.view_height / cam.width
    pixel = 2.0 * np.linalg.norm(sc.camera.eye - sc.camera.target) * sc.camera.half_extent[1] / sc.camera.height
    return 3.0 * texel / pixel + 1.0


@pytest.mark.parametrize("label", [*CLOSED, "circle"])
@pytest.mark.parametrize("shadow", ["exact", "map"])
def test_every_kind_casts_onto_the_floor(renderer, label, shadow):
    rng = np.random.default_rng(zlib.crc32(label.encode()))
    caster = make(label, rng, scale=0.8, offset=(0.0, 1.3, 0.0))
    light = Light("directional", vector=tuple(np.array([0.3, -1.0, 0.2]) / np.linalg.norm([0.3, -1.0, 0.2])),
                  shadow=shadow, shadow_resolution=1024)
    cam = Camera(eye=[0.0, 5.0, 2.5], target=[0.0, 0.0, 0.0], fov_y=50.0, resolution=(96, 72))
    sc = Scene(cam, (plane_mesh(2.5), caster), (Light("ambient", intensity=AMBIENT), light))
    compare_shadowed(renderer, sc, band_px=1.0 if shadow == "exact" else texels_in_pixels(sc), min_shadowed=5)


@pytest.mark.parametrize("shadow", ["exact", "map"])
def test_objects_shadow_each_other(renderer, shadow):
    """A GPU Object shadowing another (the sphere on a box), a mesh shadowing a GPU Object
    (a mesh slab over a second sphere): every receiver against the twin."""
    rng = np.random.default_rng(5)
    box = make("box", rng, scale=0.5, offset=(-0.6, 0.3, 0.0))
    slab = box_mesh([0.8, 1.6, 0.0], [0.8, 0.1, 0.8])
    cam = Camera(eye=[0.0, 3.0, 4.5], target=[0.0, 0.5, 0.0], fov_y=45.0, resolution=(96, 72))
    lights = (Light("ambient", intensity=AMBIENT),
              Light("directional", vector=(0.0, -1.0, 0.0), shadow=shadow, shadow_resolution=1024))
    sc = Scene(cam, (plane_mesh(2.5), box, sphere([-0.6, 1.4, 0.0], 0.3), sphere([0.8, 0.6, 0.0], 0.3), slab), lights)
    frame, ref = compare_shadowed(renderer, sc, band_px=1.0 if shadow == "exact" else texels_in_pixels(sc),
                                  min_shadowed=15)
    vis = visibility_frame(sc, light=1)
    for receiver in (2, 4):     # the box under the first sphere, the second sphere under the slab
        assert np.sum((ref.object_id == receiver) & (vis == 0.0)) > 5


@pytest.mark.parametrize("facing", ["up", "down"])
@pytest.mark.parametrize("light_type, shadow", [("directional", "map"), ("directional", "exact"), ("point", "map")])
def test_a_one_sided_open_mesh_casts_from_either_side(renderer, facing, light_type, shadow):
    """An open one-sided mesh (``double_sided = false``: the camera sees its front only), a
    square roof over an analytic floor, its front towards the light or away from it: it casts
    its shadow either way (every surface blocks light, as in pbrt and Cycles; one-sidedness is
    the camera's), the map's as the twin's."""
    from gpuobjects import Mesh
    from gpuobjects.primitives import Parallelogram

    v = np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], dtype=np.float64) * 0.6
    faces, up = ([[0, 2, 1], [0, 3, 2]], 1.0) if facing == "up" else ([[0, 1, 2], [0, 2, 3]], -1.0)
    at = np.eye(4)
    at[:3, 3] = [0.0, 1.2, 0.0]
    roof = Mesh(v, faces, np.tile([0.0, up, 0.0], (4, 1)), at, GREY, "roof", double_sided=False)
    floor = Parallelogram([-2.5, 0.0, 2.5], [5.0, 0.0, 0.0], [0.0, 0.0, -5.0], GREY)
    key = Light("directional", vector=tuple(np.array([1.0, -1.0, 0.2]) / np.linalg.norm([1.0, -1.0, 0.2])),
                shadow=shadow, shadow_resolution=1024) if light_type == "directional" else \
        Light("point", vector=(-2.0, 3.0, 0.3), shadow=shadow, shadow_resolution=512)
    cam = Camera(eye=[0.0, 5.0, 2.5], target=[0.0, 0.0, 0.0], fov_y=50.0, resolution=(96, 72))
    sc = Scene(cam, (floor, roof), (Light("ambient", intensity=AMBIENT), key))
    band_px = texels_in_pixels(sc) if light_type == "directional" else 3.0
    frame, ref = compare_shadowed(renderer, sc, band_px=band_px, min_shadowed=60)
    vis = visibility_frame(sc, light=1)
    assert np.sum((ref.object_id == 1) & (vis == 0.0)) > 150        # the roof's shadow on the floor


def test_implicit_surfaces_cast_exactly_onto_the_floor_each_other_and_themselves(renderer):
    """Implicit surfaces of three expressions are exact occluders: a genus-2 surface over the
    floor (light through its holes), a metaball pair over a third surface (implicit on implicit,
    each program holding every expression of the scene) and its upper ball over its lower (on
    itself), a CSG object with an implicit leaf beside them (which casts through the map, its
    program's chunk one with the occluders'). Every pixel off a 1-pixel band of the twin's shadow
    edges, and off the map's band about the CSG object's shadow, is the twin's colour. Before,
    implicit surfaces cast through the map (of 128 texels here), whose edge lay pixels off the
    twin's."""
    from gpuobjects.primitives import Box, Csg, Implicit
    from gpuobjects.primitives.csg_tree import parse_tree
    from support.scenes import RED

    def moved(x, y, z, s=1.0, flat=False):
        m = np.diag([s, s, s, 1.0])
        if flat:                                # its y axis along the world's z: lying on its side
            m[1:3, 1:3] = [[0.0, -s], [s, 0.0]]
        m[:3, 3] = (x, y, z)
        return m

    genus2 = Implicit.make("((x^2 + y^2)^2 - x^2 + y^2)^2 + z^2 - 0.04", [[-1.15, -0.55, -0.21], [1.15, 0.55, 0.21]],
                           moved(-0.9, 1.0, 0.3, 0.8, flat=True), RED, "genus 2")
    balls = Implicit.make("0.5 - exp(-4 * (x^2 + (y - 0.55)^2 + z^2)) - exp(-4 * (x^2 + (y + 0.55)^2 + z^2))",
                          [[-0.5, -1.05, -0.5], [0.5, 1.05, 0.5]], moved(0.9, 1.5, 0.2, 0.7), RED, "balls")
    below = Implicit.make("x^2 + y^2 / 0.1 + z^2 - 1", [[-1.05, -0.33, -1.05], [1.05, 0.33, 1.05]],
                          moved(0.9, 0.45, 0.2, 0.7), GREY, "lens")
    bitten = Csg((Implicit.make("x^2 + y^2 + z^2 - 0.16", [[-0.45] * 3, [0.45] * 3], moved(0.0, 0.5, -1.3)),
                  Box([0.2, 0.7, -1.1], [0.2, 0.2, 0.2], np.eye(3), RED)), ("ball", "bite"),
                 parse_tree("difference(ball, bite)"), name="bitten")
    light = Light("directional", vector=tuple(np.array([0.6, -1.0, 0.2]) / np.linalg.norm([0.6, -1.0, 0.2])),
                  shadow="exact", shadow_resolution=128)
    cam = Camera(eye=[0.0, 4.0, 3.5], target=[0.0, 0.5, 0.0], fov_y=50.0, resolution=(128, 96))
    objects = (plane_mesh(2.5), genus2, balls, below, bitten)
    sc = Scene(cam, objects, (Light("ambient", intensity=AMBIENT), light))
    frame = renderer.render(sc)
    ref = render_reference(sc)
    vis = visibility_frame(sc, light=1)
    shadow = np.nan_to_num(vis, nan=1.0) < 0.5
    t, k, _, _, o, d, _ = trace(sc)
    seen = np.isfinite(t)
    by_csg = np.zeros(seen.shape, dtype=bool)
    by_csg[seen] = light_visibility(Scene(cam, (bitten,), sc.lights), o[seen] + t[seen, None] * d[seen], cam.eye,
                                    [light])[0] < 0.5
    by_csg = by_csg.reshape(shadow.shape)
    compared = interior(ref.object_id, 1) & (ref.object_id > 0) & ~band(shadow, 1.0) & \
        ~band(by_csg, texels_in_pixels(sc)) & ~by_csg
    err = np.abs(frame.color[..., :3] - ref.color[..., :3]).max(axis=-1)
    assert err[compared].max() <= COLOR_TOL, (
        f"colour off by {err[compared].max() * 255:.1f}/255 at {np.argwhere(compared & (err > COLOR_TOL))[:4].tolist()}")
    facing = ref.normal @ -np.asarray(light.vector) > 0.0      # shadowed, not merely turned away
    for receiver, what in ((1, "the floor under the implicit surfaces"), (4, "the lens under the balls"),
                           (3, "the lower ball under the upper (a surface on itself)")):
        n = (compared & shadow & facing & (ref.object_id == receiver)).sum()
        assert n >= 5, f"only {n} shadowed pixels of {what} compared"


@pytest.mark.parametrize("shadow", ["exact", "map"])
def test_csg_hole_lets_light_through(renderer, shadow):
    """A plate with a hole (CSG difference) over the floor: light through the hole, the
    plate's shadow about it, off a 1-pixel band of the twin's edge for `exact` (its shadow rays
    walk the tree, shaders/csg/occluder.glsl), off the map's texels for `map`."""
    sc = parse_scene("""
[camera]
eye = [0.0, 3.0, 3.5]
target = [0.0, 0.0, 0.0]
fov_y = 45.0
resolution = [96, 72]
[[light]]
type = "ambient"
intensity = 0.2
[[light]]
type = "directional"
direction = [0.0, -1.0, 0.0]
shadow = "%s"
shadow_resolution = 1024
[[object]]
type = "box"
center = [0.0, -0.05, 0.0]
half_extents = [2.0, 0.05, 2.0]
[[object]]
type = "csg"
tree = "difference(plate, hole)"
[object.shapes.plate]
type = "box"
center = [0.0, 1.0, 0.0]
half_extents = [0.8, 0.05, 0.8]
[object.shapes.hole]
type = "cylinder"
start = [0.0, 0.8, 0.0]
end = [0.0, 1.2, 0.0]
radius = 0.4
""" % shadow)
    compare_shadowed(renderer, sc, band_px=1.0 if shadow == "exact" else texels_in_pixels(sc))
    vis = visibility_frame(sc, light=1)
    points, floor = floor_points(sc)
    r = np.hypot(points[..., 0], points[..., 2])
    assert np.all(vis[floor & (r < 0.35)] == 1.0) and np.all(vis[floor & (r > 0.45) & (np.abs(points[..., 0]) < 0.75)
                                                                   & (np.abs(points[..., 2]) < 0.75)] == 0.0)


def test_csg_objects_cast_exactly_on_the_floor_on_others_and_on_themselves(renderer):
    """Under an exact light a CSG object's shadow rays walk its tree (shaders/csg/occluder.glsl):
    the classic (a cube and a ball, three bores) over the floor, a sphere over it, a second CSG
    object (a box minus a ball) beside it. Every pixel off a 1-pixel band of the twin's shadow
    edges is the twin's colour, among them the floor under both, the classic under the sphere
    and in its own bores, the box under the classic. Before, CSG objects cast through the map,
    texels off the twin's edge."""
    from gpuobjects.primitives import Box, Csg, Sphere as Ball
    from gpuobjects.primitives.csg_tree import parse_tree

    rng = np.random.default_rng(7)
    classic = make("csg classic", rng, scale=0.6, offset=(-0.3, 1.0, 0.0))
    teal = Material("teal", (0.1, 0.6, 0.6), 0.3, 20.0)
    bitten = Csg((Box([0.9, 0.35, 0.3], [0.35, 0.35, 0.35], np.eye(3), teal), Ball.make([1.15, 0.65, 0.55], 0.3, teal)),
                 ("cube", "ball"), parse_tree("difference(cube, ball)"), name="bitten")
    light = Light("directional", vector=tuple(np.array([0.5, -1.0, 0.2]) / np.linalg.norm([0.5, -1.0, 0.2])),
                  shadow="exact", shadow_resolution=128)
    cam = Camera(eye=[0.0, 3.5, 3.2], target=[0.0, 0.6, 0.0], fov_y=50.0, resolution=(128, 96))
    sc = Scene(cam, (plane_mesh(2.5), classic, sphere([-0.6, 2.1, 0.1], 0.25), bitten),
               (Light("ambient", intensity=AMBIENT), light))
    compare_shadowed(renderer, sc, band_px=1.0, min_shadowed=30)
    ref = render_reference(sc)
    vis = visibility_frame(sc, light=1)
    shadowed = (np.nan_to_num(vis, nan=1.0) < 0.5) & (ref.normal @ -np.asarray(light.vector) > 0.0)
    for receiver, what in ((1, "the floor"), (2, "the classic"), (4, "the bitten box")):
        n = (shadowed & interior(ref.object_id, 1) & (ref.object_id == receiver)).sum()
        assert n >= 5, f"only {n} shadowed pixels of {what} facing the light"
    # CSG occluders alone (no analytic one: the frame declares no array of them)
    compare_shadowed(renderer, Scene(cam, (plane_mesh(2.5), classic), sc.lights), band_px=1.0, min_shadowed=30)


def test_exact_occluders_share_a_budget_of_rows():
    """A CSG object takes 5 + 13 rows a leaf + its codes of the exact occluders' 768 (64
    primitives'); beyond them the light falls back to a map, saying so; a CSG object with an
    implicit leaf casts through the map (an implicit leaf's caster inlined beside the implicit
    occluders' took llvmpipe minutes to compile) and takes none."""
    from gpuobjects.primitives import Csg, Implicit
    from gpuobjects.primitives.csg_tree import parse_tree
    from gpuobjects.primitives.kinds import MAX_EXACT_OCCLUDER_ROWS, exact_fallback, exact_occluders, occluder_rows

    balls = [sphere([0.1 * i, 0.0, 0.0], 0.2) for i in range(24)]
    names = tuple(f"b{i}" for i in range(24))
    big = Csg(tuple(balls), names, parse_tree(f"union({', '.join(names)})"))
    assert big.occluder_row_count() == 5 + 13 * 24 + -(-len(big.codes) // 4)
    fits = [big] + [sphere([0.0, 1.0 + i, 0.0], 0.1) for i in range(30)]
    assert occluder_rows(fits) == big.occluder_row_count() + 30 * 12 <= MAX_EXACT_OCCLUDER_ROWS
    assert not exact_fallback(fits)
    beyond = fits + [sphere([0.0, -1.0 - i, 0.0], 0.1) for i in range(8)]
    assert occluder_rows(beyond) > MAX_EXACT_OCCLUDER_ROWS and exact_fallback(beyond)
    union = "".join(f'[object.shapes.b{i}]\ntype = "sphere"\ncenter = [{0.1 * i}, 0.0, 0.0]\nradius = 0.2\n'
                    for i in range(24))

    def text(spheres):
        return (CAMERA + '[[light]]\ntype = "directional"\ndirection = [0, -1, 0]\nshadow = "exact"\n' +
                "".join(f'[[object]]\ntype = "sphere"\ncenter = [0.0, {1.0 + i}, 0.0]\nradius = 0.1\n'
                        for i in range(spheres)) +
                f'[[object]]\ntype = "csg"\ntree = "union({", ".join(names)})"\n' + union)

    assert any("light[0]" in w and f"take {occluder_rows(beyond)}" in w and "map" in w
               for w in parse_scene(text(38)).warnings)
    assert parse_scene(text(30)).warnings == ()
    implicit = Csg((Implicit.make("x^2 + y^2 + z^2 - 1", [[-1.1] * 3, [1.1] * 3]), balls[0]), ("f", "b"),
                   parse_tree("union(f, b)"))
    assert exact_occluders([implicit, big]) == [big]


def test_sphere_sets_cast_the_same_shadow_by_every_path(renderer):
    centers = np.array([[x, 1.0, z] for x in (-0.8, 0.0, 0.8) for z in (-0.8, 0.0, 0.8)])
    spheres = SphereSet(centers, np.full(len(centers), 0.3), Material("red", (0.9, 0.2, 0.15), 0.5, 40.0))
    cam = Camera(eye=[0.0, 5.0, 2.0], target=[0.0, 0.0, 0.0], fov_y=50.0, resolution=(128, 96))
    sc = Scene(cam, (plane_mesh(2.0), spheres), down("map", 1024))
    frames = {}
    for path in ("quads", "points", "splat"):
        r = Renderer(renderer.ctx, sphere_path=path)
        try:
            frames[path], _ = compare_shadowed(r, sc, band_px=texels_in_pixels(sc), min_shadowed=10)
        finally:
            r.release()
    assert np.abs(frames["quads"].color - frames["splat"].color).max() <= 1.0 / 255
    assert np.abs(frames["quads"].color - frames["points"].color).max() <= 1.0 / 255


def cloud(rng, kind="spheres", n=300):
    """``n`` members of ``kind`` (a set's, or a molecule's atoms bonded in a chain) of sizes 0.05
    to 0.15 in a slab over the floor, some touching or overlapping."""
    from gpuobjects import CylinderSet
    from gpuobjects.primitives.ellipsoids import EllipsoidSet
    from gpuobjects.primitives.molecule import Molecule

    red = Material("red", (0.9, 0.2, 0.15), 0.5, 40.0)
    centers = rng.uniform([-1.0, 0.6, -1.0], [1.0, 1.4, 1.0], (n, 3))
    sizes = rng.uniform(0.05, 0.15, n)
    if kind == "cylinders":
        return CylinderSet(centers, centers + rng.normal(size=(n, 3)) * 0.15, sizes * 0.5, bool(n % 2), red)
    if kind == "ellipsoids":
        q = rng.normal(size=(n, 4))
        return EllipsoidSet(centers, sizes[:, None] * rng.uniform(0.4, 1.0, (n, 3)),
                            q / np.linalg.norm(q, axis=1, keepdims=True), red)
    if kind == "molecule":      # ball and stick: atoms of 0.25 of carbon's 1.7 A, scaled to 0.1
        walk = np.cumsum(rng.normal(size=(n, 3)) * 0.12, axis=0) * [1.0, 0.4, 1.0] + [0.0, 1.0, 0.0]
        return Molecule(walk, ["C"] * n, [(i, i + 1) for i in range(n - 1)], "ball_and_stick",
                        angstrom=0.235)
    return SphereSet(centers, sizes, red)


SET_PATHS = [("spheres", "quads"), ("spheres", "points"), ("spheres", "splat"), ("cylinders", "quads"),
             ("cylinders", "splat"), ("ellipsoids", "quads"), ("ellipsoids", "splat"), ("molecule", "quads")]


@pytest.mark.parametrize("kind, path", SET_PATHS)
def test_sets_cast_exactly_on_the_floor_on_others_and_on_themselves(renderer, kind, path):
    """A cloud of 300 members of a set (sphere, open cylinder, ellipsoid; a molecule's 100 atoms
    and their bonds) over an analytic floor, beside a box, under an exact slanted light: every
    path's frame is the twin's off the objects' edges and a 1-pixel band of the shadows' (by
    the walk of the sets' grid: no map is drawn at all), and the set shadows the floor, the box
    and its own members."""
    from gpuobjects.primitives import Parallelogram

    rng = np.random.default_rng(7)
    box = make("box", rng, scale=0.35, offset=(0.9, 0.35, 0.9))
    floor = Parallelogram([-2.5, 0.0, 2.5], [5.0, 0.0, 0.0], [0.0, 0.0, -5.0], GREY)
    light = Light("directional", vector=tuple(np.array([0.4, -1.0, 0.3]) / np.linalg.norm([0.4, -1.0, 0.3])),
                  shadow="exact")
    cam = Camera(eye=[0.0, 4.0, 3.5], target=[0.0, 0.5, 0.0], fov_y=50.0, resolution=(128, 96))
    sc = Scene(cam, (floor, cloud(rng, kind, 100 if kind == "molecule" else 300), box),
               (Light("ambient", intensity=AMBIENT), light))
    r = Renderer(renderer.ctx, sphere_path=path if kind == "spheres" else "auto",
                 set_path=path if kind in ("cylinders", "ellipsoids") else "auto")
    try:
        least = {"spheres": 300, "cylinders": 150, "ellipsoids": 100, "molecule": 25}[kind]
        frame, ref = compare_shadowed(r, sc, band_px=1.0, min_shadowed=least)
        assert r.shadows.maps_drawn == 0
    finally:
        r.release()
    vis = visibility_frame(sc, light=1)
    for receiver, least in ((1, 200), (2, 30), (3, 20)):      # the floor, the set itself, the box
        assert np.sum((ref.object_id == receiver) & (vis == 0.0)) > least, receiver


def test_sets_of_every_kind_in_one_grid_cast_exactly(renderer):
    """A set of each kind (spheres, cylinders, ellipsoids: 100 members each, their clouds
    interleaved) over an analytic floor in one grid, each cell's members listed kind by kind
    (``OCC_SETS_MIXED``): the frame is the twin's off the edges and a 1-pixel band of the
    shadows', and each set shadows the floor."""
    from gpuobjects.primitives import Parallelogram

    rng = np.random.default_rng(11)
    floor = Parallelogram([-2.5, 0.0, 2.5], [5.0, 0.0, 0.0], [0.0, 0.0, -5.0], GREY)
    light = Light("directional", vector=tuple(np.array([0.4, -1.0, 0.3]) / np.linalg.norm([0.4, -1.0, 0.3])),
                  shadow="exact")
    cam = Camera(eye=[0.0, 4.0, 3.5], target=[0.0, 0.5, 0.0], fov_y=50.0, resolution=(128, 96))
    sets = tuple(cloud(rng, kind, 100) for kind in ("spheres", "cylinders", "ellipsoids"))
    sc = Scene(cam, (floor, *sets), (Light("ambient", intensity=AMBIENT), light))
    r = Renderer(renderer.ctx)
    try:
        compare_shadowed(r, sc, band_px=1.0, min_shadowed=200)
        assert r.shadows.maps_drawn == 0
    finally:
        r.release()
    alone = [visibility_frame(replace(sc, objects=(floor, s)), light=1) for s in sets]
    ref = render_reference(sc)
    for v in alone:         # each set's own shadow falls on the floor where the floor is seen
        assert np.sum((ref.object_id == 1) & (v == 0.0)) > 100


def test_auto_draws_sets_by_the_splat_path_under_an_exact_light(renderer):
    """Under an exact light every set takes the splat path where its path is ``auto`` (it shades
    each pixel once; the quads shade each fragment, the walk included), under a map light the
    paths ``auto`` takes for sets this small, and an explicit path is kept; the frames agree
    within the paths' 1/255."""
    from gpuobjects.primitives import Parallelogram

    rng = np.random.default_rng(4)
    floor = Parallelogram([-2.5, 0.0, 2.5], [5.0, 0.0, 0.0], [0.0, 0.0, -5.0], GREY)
    cam = Camera(eye=[0.0, 4.0, 3.5], target=[0.0, 0.5, 0.0], fov_y=50.0, resolution=(96, 72))
    objects = (floor, cloud(rng, "spheres", 200), cloud(rng, "cylinders", 200), sphere([1.6, 0.3, 1.2], 0.3))
    paths = {}
    for shadow, options in (("exact", {}), ("map", {}), ("exact", {"sphere_path": "quads", "set_path": "quads"})):
        sc = Scene(cam, objects, (Light("ambient", intensity=AMBIENT), Light("directional", vector=(0.3, -1.0, 0.2),
                                                                              shadow=shadow)))
        r = Renderer(renderer.ctx, **options)
        g = r.prepare(sc)
        try:
            target = r.target(cam.width, cam.height)
            before = g.memory_bytes()
            r.draw(g, cam, target)
            paths[shadow, bool(options)] = ([p.frame_path for p in g.passes[1:]], target.read(cam))
            # the exact light's grid is the scene's: 16 bytes a row (a sphere 1, a cylinder 2)
            assert (g.memory_bytes() - before >= 16 * 600) == (shadow == "exact")
        finally:
            g.release()
            r.release()
    assert paths["exact", False][0] == ["splat", "splat", "quads"]       # a single sphere keeps its quad
    assert paths["map", False][0] == ["quads", "quads", "quads"]
    assert paths["exact", True][0] == ["quads", "quads", "quads"]
    assert np.abs(paths["exact", False][1].color - paths["exact", True][1].color).max() <= 1.0 / 255


def test_a_set_too_big_for_the_storage_blocks_casts_through_the_map(renderer):
    """Where the grid's buffers exceed the context's storage block size, or the context has
    fewer binding points or fragment storage blocks than a frame walking the grid binds, the
    sets cast through the map instead, and the renderer says so once, naming the limit."""
    from gpuobjects.primitives import Parallelogram

    floor = Parallelogram([-2.5, 0.0, 2.5], [5.0, 0.0, 0.0], [0.0, 0.0, -5.0], GREY)
    cam = Camera(eye=[0.0, 4.0, 3.5], target=[0.0, 0.5, 0.0], fov_y=50.0, resolution=(96, 72))
    centers = np.array([[x, 1.0, z] for x in (-0.8, 0.0, 0.8) for z in (-0.8, 0.0, 0.8)])
    sc = Scene(cam, (floor, SphereSet(centers, np.full(9, 0.3), GREY)), down("exact", 1024))
    mapped = texels_in_pixels(sc)
    for limits, band_px, why in (({"storage_block": 64}, mapped, "storage block size"),
                                 ({"storage": (16, 16, 16, 16)}, mapped, "BUFFER_BINDINGS >= 22; it has 16"),
                                 ({"storage": (80, 16, 8, 16)}, mapped, "FRAGMENT_SHADER_STORAGE_BLOCKS >= 12; it has 8"),
                                 ({}, 1.0, None)):
        r = renderer.with_limits(**limits)
        try:
            if limits:
                with pytest.warns(UserWarning, match=r"sets cast through the map .*" + why):
                    compare_shadowed(r, sc, band_px=band_px, min_shadowed=10)
            else:
                compare_shadowed(r, sc, band_px=band_px, min_shadowed=10)
            assert r.shadows.maps_drawn == (1 if limits else 0)
        finally:
            r.release()


def test_a_frame_walking_the_grid_binds_no_more_storage_than_it_asks_for(renderer):
    """Every program of frames whose exact light walks the sets' grid (spheres by each path,
    cylinders and ellipsoids by quads and splat, a molecule; one sample and four; zoomed into
    double) binds storage within the grid's STORAGE, which a context is asked for before the
    grid is made: binding points, and blocks in a fragment shader."""
    from gpuobjects.gl.set_occluders import STORAGE
    from gpuobjects.primitives import Parallelogram

    rng = np.random.default_rng(5)
    floor = Parallelogram([-2.5, 0.0, 2.5], [5.0, 0.0, 0.0], [0.0, 0.0, -5.0], GREY)
    light = Light("directional", vector=tuple(np.array([0.4, -1.0, 0.3]) / np.linalg.norm([0.4, -1.0, 0.3])),
                  shadow="exact")
    cam = Camera(eye=[0.0, 4.0, 3.5], target=[0.0, 0.5, 0.0], fov_y=50.0, resolution=(48, 36))
    bindings, fragment, walked = set(), 0, 0
    for kind, path in SET_PATHS:
        sc = Scene(cam, (floor, cloud(rng, kind, 40)), (Light("ambient", intensity=AMBIENT), light))
        r = Renderer(renderer.ctx, sphere_path=path if kind == "spheres" else "auto",
                     set_path=path if kind in ("cylinders", "ellipsoids") else "auto")
        try:
            for view in (cam, cam.with_samples(4), replace(cam, fov_y=50.0 * 1e-4)):
                r.render(sc, view)
            for program in r.programs:
                if "#define OCC_SETS " not in program.source:
                    continue
                walked += 1
                stages = program.source.split("#version")[1:]
                for part in stages:
                    bindings |= storage_blocks(part)
                fragment = max(fragment, len(storage_blocks(stages[-1])))
        finally:
            r.release()
    assert walked > 0 and 21 in bindings           # the grid was walked, in double too
    assert max(bindings) < STORAGE[0], sorted(bindings)
    assert fragment <= STORAGE[1], fragment


def test_several_exact_lights_test_the_occluders_at_one_call(renderer):
    """Three exact lights (two directional, one point) over a floor, a sphere, a box, a torus
    and a sphere set: one loop over the lights tests the occluders (``SHADOW_EXACT_LOOP``, so the
    program holds their routines once, not once a light), and the frame is the twin's off the
    edges and a 1-pixel band of each light's shadows, each light casting."""
    from gpuobjects.primitives import Parallelogram

    rng = np.random.default_rng(9)
    floor = Parallelogram([-2.5, 0.0, 2.5], [5.0, 0.0, 0.0], [0.0, 0.0, -5.0], GREY)
    objects = (floor, sphere([-0.7, 0.9, 0.2], 0.35), make("box", rng, scale=0.35, offset=(0.8, 0.4, -0.3)),
               make("torus", rng, scale=0.4, offset=(0.0, 0.6, -1.0)),
               SphereSet(rng.uniform([-1.2, 1.3, -0.6], [1.2, 1.7, 0.6], (60, 3)), 0.08, GREY))
    lights = (Light("ambient", intensity=AMBIENT),
              Light("directional", vector=tuple(np.array([0.5, -1.0, 0.2]) / np.linalg.norm([0.5, -1.0, 0.2])),
                    intensity=0.4, shadow="exact"),
              Light("point", vector=(-1.5, 3.0, 1.0), intensity=0.4, shadow="exact"),
              Light("directional", vector=tuple(np.array([-0.6, -1.0, -0.3]) / np.linalg.norm([-0.6, -1.0, -0.3])),
                    intensity=0.3, shadow="exact"))
    cam = Camera(eye=[0.0, 4.0, 3.5], target=[0.0, 0.4, 0.0], fov_y=50.0, resolution=(128, 96))
    sc = Scene(cam, objects, lights)
    frame = renderer.render(sc)
    assert any(p.defines.get("SHADOW_EXACT_LOOP") == 3 for p in renderer.programs)
    ref = render_reference(sc)
    edges = np.zeros(ref.object_id.shape, dtype=bool)
    for light in (1, 2, 3):
        vis = visibility_frame(sc, light=light)
        shadow = np.nan_to_num(vis, nan=1.0) < 0.5
        edges |= band(shadow, 1.0)
        assert np.sum((ref.object_id == 1) & shadow) > 200, light       # each light's shadow on the floor
    compared = interior(ref.object_id, 1) & (ref.object_id > 0) & ~edges
    err = np.abs(frame.color[..., :3] - ref.color[..., :3]).max(axis=-1)
    assert compared.sum() > 3000 and err[compared].max() <= COLOR_TOL, (
        f"colour off by {err[compared].max() * 255:.1f}/255 at {np.argwhere(compared & (err > COLOR_TOL))[:4].tolist()}")


def test_point_light_cube(renderer):
    """A point light above the sphere: its shadow on the floor is the disk's central projection."""
    for shadow in ("exact", "map"):
        lights = (Light("ambient", intensity=AMBIENT),
                  Light("point", vector=(0.1, 2.5, 0.2), shadow=shadow, shadow_resolution=512))
        sc = grounded(shadow)
        sc = Scene(sc.camera, sc.objects, lights)
        compare_shadowed(renderer, sc, band_px=1.0 if shadow == "exact" else 4.0)


@pytest.mark.parametrize("light", ["directional", "point"])
def test_a_still_lights_maps_are_drawn_once_and_kept(renderer, light):
    """A map depends on the light and the scene, not the camera: frames of one uploaded scene
    from three cameras draw it once (a cube's six faces together), and each frame is bit for
    bit the frame of a renderer that draws its maps afresh; another scene's map is drawn again."""
    lights = (Light("ambient", intensity=AMBIENT),
              Light("directional", vector=(0.3, -1.0, 0.2), shadow="map", shadow_resolution=256)
              if light == "directional" else Light("point", vector=(0.4, 2.5, 0.3), shadow="map",
                                                   shadow_resolution=128))
    sc = Scene(CAMERA, (plane_mesh(2.0), sphere([0.0, HEIGHT, 0.0], RADIUS)), lights)
    cams = [Camera(eye=e, target=[0.0, 0.3, 0.0], fov_y=40.0, resolution=(80, 64))
            for e in ([0.0, 3.0, 4.0], [2.5, 2.0, 3.0], [-3.0, 1.5, 2.0])]
    kept = Renderer(renderer.ctx)
    gpu = kept.prepare(sc)
    try:
        before = kept.shadows.maps_drawn
        for cam in cams:
            target = kept.target(cam.width, cam.height)
            kept.draw(gpu, cam, target)
            frame = target.read(cam)
            fresh = Renderer(renderer.ctx)
            again = fresh.render(sc.with_camera(cam))
            assert fresh.shadows.maps_drawn == 1
            fresh.release()
            assert np.array_equal(frame.color, again.color) and np.array_equal(frame.depth, again.depth)
            unshadowed = (lights[0], replace(lights[1], shadow="none"))
            assert (frame.color != kept.render(Scene(cam, sc.objects, unshadowed)).color).any()   # the map is read
        assert kept.shadows.maps_drawn - before == 1
        other = kept.prepare(Scene(CAMERA, (plane_mesh(2.0), sphere([0.3, HEIGHT, 0.0], RADIUS)), lights))
        try:
            kept.draw(other, cams[0], kept.target(cams[0].width, cams[0].height))
            assert kept.shadows.maps_drawn - before == 2
        finally:
            other.release()
    finally:
        gpu.release()
        kept.release()


@pytest.mark.parametrize("shadow", ["map", "exact"])
def test_gathered_filter_is_the_fetched_one_bit_for_bit(renderer, shadow):
    """A directional light's 3 x 3 filter read by textureGather (where GLSL 4.00 is) gives the
    frame of nine texelFetch calls bit for bit, at the map's clamped edge too: a map of 32 texels
    under a slanting light, so the floor's border pixels filter across the map's edge."""
    if renderer.limits.version < 400:
        pytest.skip("textureGather needs GL 4.0")
    lights = (Light("ambient", intensity=AMBIENT),
              Light("directional", vector=(0.5, -1.0, 0.3), shadow=shadow, shadow_resolution=32))
    camera = Camera(eye=[0.0, 4.0, 3.0], target=[0.0, 0.0, 0.0], fov_y=50.0, resolution=(96, 72))
    sc = Scene(camera, (plane_mesh(2.0), box_mesh([0.4, 0.3, -0.5], [0.3, 0.6, 0.3]), sphere([0.0, HEIGHT, 0.0], RADIUS)),
               lights)
    frames = []
    for gather in (True, False):
        r = Renderer(renderer.ctx)
        r.shadows.gather = gather
        frames.append(r.render(sc))
        sources = [p.source for p in r.programs]
        assert any("textureGather" in s for s in sources) == gather
        r.release()
    gathered, fetched = frames
    assert np.array_equal(gathered.color, fetched.color) and np.array_equal(gathered.depth, fetched.depth)
    unshadowed = Renderer(renderer.ctx).render(Scene(camera, sc.objects, (lights[0], replace(lights[1], shadow="none"))))
    assert (gathered.color != unshadowed.color).any()      # the map is read


def test_exact_shadow_edge_at_a_thousandfold_zoom(renderer):
    """Zoomed 1000x onto the shadow's edge, the exact shadow's edge is the disk's, off 1 px."""
    edge = np.array([RADIUS, 0.0, 0.0])
    base = Camera(eye=[0.0, 3.0, 4.0], target=[0.0, 0.0, 0.0], fov_y=40.0, resolution=(64, 64))
    cam = Camera(eye=edge + (base.eye - base.target), target=edge, fov_y=40.0 / 1000.0, near=0.1,
                 resolution=(64, 64))
    sc = grounded("exact", cam)
    frame = renderer.render(sc)
    points, floor = floor_points(sc)
    expected = floor & under_disk(points)
    assert 0.2 < expected.mean() < 0.8
    wrong = (shadowed_in(frame, floor) != expected) & ~band(expected, 1)
    assert not wrong.any(), f"{wrong.sum()} pixels off the disk's edge at 1000x"


def test_multisampled_frame_keeps_the_shadow(renderer):
    sc = grounded("exact")
    one = renderer.render(sc)
    four = renderer.render(Scene(sc.camera.with_samples(4), sc.objects, sc.lights))
    points, floor = floor_points(sc)
    inside = floor & under_disk(points)
    inside &= ~binary_dilation(~inside, iterations=2)
    np.testing.assert_allclose(four.color[inside, :3], one.color[inside, :3], atol=COLOR_TOL)


def test_no_shadow_no_shadow_code(renderer):
    """A frame without a shadowed light builds programs without any shadow code."""
    fresh = Renderer(renderer.ctx)
    try:
        fresh.render(grounded("none"))
        sources = [p.source for p in fresh.programs]
        assert sources and not any("apply_shadows" in s or "u_shadow" in s for s in sources)
        fresh.render(grounded("exact"))
        assert any("apply_shadows" in p.source for p in fresh.programs)
    finally:
        fresh.release()


def test_exact_occluder_limit_falls_back_with_a_warning():
    many = "".join(f'[[object]]\ntype = "sphere"\ncenter = [{i * 0.1}, 0.0, 0.0]\nradius = 0.01\n'
                   for i in range(MAX_EXACT_OCCLUDERS + 1))
    sc = parse_scene(CAMERA + '[[light]]\ntype = "directional"\ndirection = [0, -1, 0]\nshadow = "exact"\n' + many)
    assert any("light[0]" in w and "map" in w for w in sc.warnings)


# -- ambient occlusion -------------------------------------------------------------------

def occlusion_of(renderer, sc, ao):
    """The darkening SSAO gives each pixel: 1 - colour with it / colour without (intensity 1)."""
    plain = renderer.render(sc).color[..., :3].mean(axis=-1)
    dark = renderer.render(Scene(sc.camera, sc.objects, sc.lights, ambient_occlusion=ao)).color[..., :3].mean(axis=-1)
    return np.where(plain > 0, 1.0 - dark / np.maximum(plain, 1e-12), 0.0)


AO_CAMERA = Camera(eye=[0.0, 2.0, 3.0], target=[0.0, 0.3, 0.0], fov_y=40.0, resolution=(96, 72))
AO_LIGHTS = (Light("ambient", intensity=1.0),)


def test_ssao_leaves_a_flat_floor_alone(renderer):
    ao = AmbientOcclusion(radius=0.5, samples=32, intensity=1.0)
    occ = occlusion_of(renderer, Scene(AO_CAMERA, (plane_mesh(2.0),), AO_LIGHTS), ao)
    assert np.abs(occ).max() <= 1.0 / 255


def test_ssao_against_the_ray_traced_twin(renderer):
    """A sphere resting on a mesh floor: the screen-space occlusion of every pixel against the
    twin's ray-traced occlusion (256 rays), on the floor about the contact and on the sphere."""
    ao = AmbientOcclusion(radius=0.5, samples=32, intensity=1.0)
    sc = Scene(AO_CAMERA, (plane_mesh(2.0), sphere([0.0, 0.5, 0.0], 0.5)), AO_LIGHTS)
    occ = occlusion_of(renderer, sc, ao)
    ref = ambient_occlusion(Scene(sc.camera, sc.objects, sc.lights, ambient_occlusion=ao), ao, rays=256)
    seen = interior(np.nan_to_num(ref, nan=-1.0) >= 0, 2) & np.isfinite(ref)
    assert ref[seen].max() > 0.4 and occ[seen].max() > 0.4       # the contact is dark in both
    err = np.abs(occ - ref)[seen]
    assert err.mean() < 0.03, f"mean occlusion error {err.mean():.3f}"
    assert np.percentile(err, 99) < 0.25


def test_ssao_darkens_gpu_objects_and_meshes_alike(renderer):
    """The same box on the floor, once a mesh and once analytic: the same darkening, since
    both write the same exact depth and normals."""
    ao = AmbientOcclusion(radius=0.4, samples=16, intensity=0.8)
    analytic = parse_scene(CAMERA + '[[object]]\ntype = "box"\ncenter = [0.0, 0.3, 0.0]\n'
                           'half_extents = [0.3, 0.3, 0.3]\n').objects[0]
    floor = plane_mesh(2.0)
    a = occlusion_of(renderer, Scene(AO_CAMERA, (floor, box_mesh([0.0, 0.3, 0.0], [0.6, 0.6, 0.6])), AO_LIGHTS), ao)
    b = occlusion_of(renderer, Scene(AO_CAMERA, (floor, analytic), AO_LIGHTS), ao)
    ids = renderer.render(Scene(AO_CAMERA, (floor, analytic), AO_LIGHTS)).object_id
    inner = interior(ids, 3) & (ids > 0)
    assert a[inner].max() > 0.1
    assert np.abs(a - b)[inner].max() <= 2.0 / 255


@pytest.mark.parametrize("body, key", [
    ("radius = 0.0", "radius"), ("samples = 65", "samples"), ("intensity = 1.5", "intensity"), ("blur = 2", "blur"),
])
def test_bad_ambient_occlusion_keys(body, key):
    exc = error_of(CAMERA + "[ambient_occlusion]\n" + body + "\n")
    assert exc.key == key and "ambient_occlusion" in str(exc)


def test_zoom_into_a_shadow_edge(renderer, tmp_path):
    """`zoom --at` a shadow pixel: the exact edge stays on the twin's at every zoom, the map's
    drifts off by pixels once its texels are larger than the frame's."""
    from gpuobjects.compare import zoom_shadow

    sc = grounded("map", resolution=512)
    points, floor = floor_points(sc)
    shadowed = np.argwhere(floor & under_disk(points) & ~band(under_disk(points), 3))
    row, col = shadowed[len(shadowed) // 2]
    at = (col + 0.5, row + 0.5)
    assert zoom_shadow.shadow_light_at(sc, sc.camera, at) == 1
    rows = zoom_shadow.run(renderer, sc, tmp_path, (1.0, 100.0), at, 1, cell=64)
    error = {(r["path"], r["zoom"]): r["edge_error_px"] for r in rows}
    assert error[("exact", 1.0)] <= 0.05 and error[("exact", 100.0)] <= 0.05
    assert error[("map 128", 100.0)] > 1.0 and error[("map 128", 100.0)] > error[("map 128", 1.0)]
    assert {p.name for p in tmp_path.iterdir()} >= {"contact_sheet.png", "shadow_edge_error_vs_zoom.png", "zoom.csv"}


def test_a_caster_beyond_the_maps_reach_does_not_refuse_the_frame(renderer):
    """A sphere 3e13 to the side of the shadows scene (the fuzzer found one at 1.19e13): the frame's own
    view holds it at 4 x 4 pixels, but the directional light's map, clipped to the camera's far
    distance, sees it far outside and its precision check refused the frame with a key ('height')
    the scene does not have. Outside the map's view it is now float32 (precision.out_of_view);
    the frame's geometry is the one without the far sphere."""
    from gpuobjects.resources import default_scene_path

    text = (default_scene_path().parent / "shadows.toml").read_text()
    base = parse_scene(text, default_scene_path().parent / "shadows.toml")
    i = next(k for k, o in enumerate(base.objects) if o.TYPE == "sphere")
    far = replace(base.objects[i], center=np.array([3e13, 0.6, 0.2]))
    cam = base.camera.with_resolution(4, 4)
    with_far = replace(base, objects=base.objects[:i] + (far,) + base.objects[i + 1:]).with_camera(cam)
    without = replace(base, objects=base.objects[:i] + base.objects[i + 1:]).with_camera(cam)
    a, b = renderer.render(with_far), renderer.render(without)
    ids = np.where(a.object_id > i, a.object_id - 1, a.object_id)     # the far sphere's index gone
    assert not np.any(a.object_id == i + 1)
    np.testing.assert_array_equal(ids, b.object_id)
    np.testing.assert_array_equal(a.depth, b.depth)


def lit_scene_text(s: float) -> str:
    """Every kind of light and shadow over a mesh floor, a sphere, a cylinder and a set of spheres,
    the whole scene (camera, lights, sizes) ``s`` times its unit size."""
    from gpuobjects.resources import scene_dir

    def v(*xs):
        return "[" + ", ".join(repr(x * s) for x in xs) + "]"

    return f"""
[camera]
eye = {v(0.0, 3.0, 6.0)}
target = {v(0.0, 0.0, 0.0)}
near = {0.1 * s!r}
far = {100.0 * s!r}
resolution = [96, 64]
[[light]]
type = "ambient"
intensity = 0.15
[[light]]
type = "directional"
direction = [-0.3, -1.0, -0.2]
intensity = 0.5
shadow = "exact"
[[light]]
type = "directional"
direction = [0.6, -1.0, -0.1]
intensity = 0.3
shadow = "map"
shadow_resolution = 256
[[light]]
type = "point"
position = {v(1.0, 3.0, 2.0)}
intensity = 0.4
shadow = "map"
shadow_resolution = 128
[ambient_occlusion]
radius = {0.35 * s!r}
samples = 8
[[object]]
type = "mesh"
file = "{scene_dir() / 'meshes' / 'plane.obj'}"
transform = [{v(5, 0, 0, 0)}, {v(0, 1, 0, 0)}, {v(0, 0, 5, 0)}, [0, 0, 0, 1]]
[[object]]
type = "sphere"
center = {v(0.0, 1.0, 0.0)}
radius = {0.5 * s!r}
[[object]]
type = "cylinder"
start = {v(-1.8, 0.0, 0.5)}
end = {v(-1.8, 1.2, 0.5)}
radius = {0.3 * s!r}
[[object]]
type = "spheres"
centers = [{v(1.5, 0.3, 0.0)}, {v(1.9, 0.25, 0.6)}, {v(1.2, 0.2, 0.9)}]
radius = {0.25 * s!r}
"""


@pytest.mark.parametrize("path", ["quads", "splat"])
def test_a_lit_scene_is_one_picture_from_1e_9_to_1e9(renderer, path):
    """Shadows and occlusion at any size: a shadow ray started 1e-4 (times 1 + the point's
    distance from the eye) along, so every exact shadow of a scene of 1e-4 was lost; a
    directional map covered at least a square of 1e-6, so its texels were coarser than a scene
    of 1e-7; a point light's cube reached 1e-6 beyond it. The scene at 1e-9 to 1e9 of its size
    must be the same picture."""
    r = Renderer(renderer.ctx, sphere_path=path)
    ref = np.asarray(r.render(parse_scene(lit_scene_text(1.0))).color)[..., :3]
    assert (ref.max(-1) > 0.5).sum() > 500 and (ref.max(-1) < 0.25).sum() > 500     # lit and shadowed
    for s in (1e-9, 1e-6, 1e-4, 1e4, 1e9):
        got = np.asarray(r.render(parse_scene(lit_scene_text(s))).color)[..., :3]
        off = np.abs(got - ref).max(-1)
        assert off.max() < 1.0 / 255.0, (s, int((off >= 1.0 / 255.0).sum()))


def every_kind_lit(label, scale, offset=(0.0, 0.0, 0.0), key="exact"):
    """The catalogue's ``label`` above a mesh floor, lit by a key light (``key``: exact shadows or
    a map), a point light's cube map and ambient occlusion, the whole scene ``scale`` times its
    unit size and moved by ``offset``."""
    from scipy.spatial.transform import Rotation

    from gpuobjects import Mesh
    from gpuobjects.primitives import catalogue
    from support.scenes import RED

    kind, variant = next((k, v) for name, k, v in catalogue() if name == label)
    s, o = scale, np.asarray(offset, dtype=np.float64)
    rotation = Rotation.from_euler("xyz", [20.0, 30.0, 10.0], degrees=True).as_matrix()
    obj = kind.example(variant, scale=s, offset=tuple(o + [0.0, 1.4 * s, 0.0]), rotation=rotation, material=RED)
    corners = np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], dtype=np.float64) * 4.0 * s
    moved = np.eye(4)
    moved[:3, 3] = o
    floor = Mesh(corners, [[0, 2, 1], [0, 3, 2]], np.tile([0.0, 1.0, 0.0], (4, 1)), moved, GREY, "floor")
    camera = Camera(eye=o + np.array([0.0, 3.0, 6.5]) * s, target=o + np.array([0.0, 0.8, 0.0]) * s, fov_y=40.0,
                    near=0.1 * s, far=100.0 * s, resolution=(96, 64))
    lights = (Light("ambient", intensity=0.15),
              Light("directional", vector=(-0.4, -1.0, -0.3), intensity=0.5, shadow=key),
              Light("point", vector=tuple(o + np.array([1.5, 4.0, 2.0]) * s), intensity=0.4, shadow="map",
                    shadow_resolution=128))
    return Scene(camera, (floor, obj), lights, ambient_occlusion=AmbientOcclusion(radius=0.35 * s, samples=8))


def _labels():
    from gpuobjects.primitives import catalogue

    return [name for name, _, _ in catalogue()]


@pytest.mark.parametrize("label", _labels())
def test_every_kind_is_one_lit_picture_at_1e_9_and_1e9(renderer, label):
    """Every kind of the catalogue as occluder and receiver of exact shadows, in a point light's
    cube map and under ambient occlusion: the scene at 1e-9 and 1e9 of its size is its unit-size
    picture within 1/255 away from the silhouettes (which float32 places to its rounding)."""
    ref = renderer.render(every_kind_lit(label, 1.0))
    assert (ref.object_id == 2).sum() > 50, "the object is in view"
    inside = interior(ref.object_id, 1)
    for s in (1e-9, 1e9):
        got = renderer.render(every_kind_lit(label, s))
        off = np.abs(np.asarray(got.color)[..., :3] - np.asarray(ref.color)[..., :3]).max(-1)
        assert off[inside].max() < 1.0 / 255.0, (s, int((off[inside] >= 1.0 / 255.0).sum()))


@pytest.mark.parametrize("label", _labels())
@pytest.mark.parametrize("key", ["exact", "map"])
def test_every_kind_is_one_lit_picture_1e7_and_3e8_from_the_origin(renderer, label, key):
    """The same scene moved 1e7 and 3e8 from the origin, its key light's shadow exact or a map:
    a directional map covered at least 1e-6 of the box's distance from the origin, a square of 300
    for this unit scene at 3e8, its texels far coarser than the scene's (the kinds that cast
    through a map, meshes, sets, CSG and implicit surfaces, with an exact key too). The picture must
    be the one at the origin within 1/255 away from the silhouettes."""
    ref = renderer.render(every_kind_lit(label, 1.0, key=key))
    inside = interior(ref.object_id, 1)
    for offset in ((1e7, 0.0, 0.0), (-3e8, 1e8, 2e8)):
        got = renderer.render(every_kind_lit(label, 1.0, offset, key))
        off = np.abs(np.asarray(got.color)[..., :3] - np.asarray(ref.color)[..., :3]).max(-1)
        assert off[inside].max() < 1.0 / 255.0, (offset, int((off[inside] >= 1.0 / 255.0).sum()))


# -- exact shadows at any zoom ---------------------------------------------------------

ZOOM_LIGHTS = {"straight down": Light("directional", vector=(0.0, -1.0, 0.0), shadow="exact"),
               "slanted": Light("directional", vector=(-0.3, -1.0, 0.2), shadow="exact"),
               "point": Light("point", vector=(0.7, 3.0, 0.4), shadow="exact")}


def zoom_floor(kind):
    """A floor at y = 0 drawn by ``kind``'s pass: a mesh, an analytic parallelogram, a sphere of
    radius 1000 (its top), a sphere set's member of that size, a CSG box less a sphere."""
    from gpuobjects.primitives import Parallelogram
    if kind == "mesh":
        return plane_mesh(2.0)
    if kind == "parallelogram":
        return Parallelogram([-2.0, 0.0, 2.0], [4.0, 0.0, 0.0], [0.0, 0.0, -4.0], GREY)
    if kind == "sphere":
        return sphere([0.0, -1000.0, 0.0], 1000.0, GREY)
    if kind == "sphere set":
        return SphereSet(np.array([[0.0, -1000.0, 0.0], [3.0, 0.5, 3.0]]), np.array([1000.0, 0.2]), GREY)
    return parse_scene(CAMERA + """
[[material]]
name = "grey"
color = [0.5, 0.5, 0.5]
[[object]]
type = "csg"
tree = "difference(slab, hole)"
[object.shapes.slab]
type = "box"
center = [0.0, -0.5, 0.0]
half_extents = [2.0, 0.5, 2.0]
material = "grey"
[object.shapes.hole]
type = "sphere"
center = [-1.5, 0.0, -1.5]
radius = 0.2
material = "grey"
""").objects[0]


def zoomed_onto_the_edge(light, floor, zoom, size=64, caster=None):
    """The sphere of :func:`grounded` (or ``caster``) over ``floor`` under ``light``, the camera
    zoomed ``zoom`` times onto a point of its shadow's edge on the floor (found by bisection on
    the twin, outwards along x from under the origin)."""
    base = Camera(eye=[0.3, 3.0, 4.0], target=[0.0, 0.0, 0.0], fov_y=40.0, resolution=(size, size))
    lights = (Light("ambient", intensity=AMBIENT), light)
    objects = (floor, caster or sphere([0.0, HEIGHT, 0.0], RADIUS))

    def on_floor(x):            # the floor's point below (x, 0, 0)
        t, _, _ = floor.first_hit(np.array([[x, 10.0, 0.0]]), np.array([[0.0, -1.0, 0.0]]), np.zeros(1),
                                  np.full(1, np.inf))
        return np.array([x, 10.0 - t[0], 0.0])

    lo, hi = 0.0, 1.9           # x along the floor from under the sphere's centre: shadowed to lit
    for _ in range(80):
        x = 0.5 * (lo + hi)
        lit = light_visibility(Scene(base, objects, lights), on_floor(x)[None], base.eye, [light])[0][0]
        lo, hi = (lo, x) if lit > 0.5 else (x, hi)
    edge = on_floor(lo)
    cam = Camera(eye=edge + (np.asarray(base.eye) - base.target), target=edge, fov_y=40.0 / zoom, near=0.1,
                 resolution=(size, size))
    return Scene(cam, objects, lights)


def assert_the_twins_edge(frame, sc, on_floor, zoom):
    """The floor's shadowed pixels (green below the middle of its range), between a fifth and
    four fifths of it, are the twin's off a 1-pixel band of its edge."""
    expected = on_floor & (visibility_frame(sc, light=1) < 0.5)
    assert on_floor.mean() > 0.9 and 0.2 < expected.sum() / on_floor.sum() < 0.8, (zoom, on_floor.mean())
    green = frame.color[..., 1]
    shadowed = on_floor & (green < 0.5 * (green[on_floor].min() + green[on_floor].max()))
    wrong = (shadowed != expected) & on_floor & ~band(expected, 1)
    assert not wrong.any(), f"{wrong.sum()} pixels off the twin's shadow at {zoom:g}x"


@pytest.mark.parametrize("floor", ["mesh", "parallelogram", "sphere", "sphere set", "csg"])
@pytest.mark.parametrize("light", list(ZOOM_LIGHTS))
def test_an_exact_shadows_edge_is_the_twins_at_1e5_and_1e7_zoom(renderer, light, floor):
    """Zoomed 1e5 and 1e7 times onto a shadow's edge, the exact shadow is the twin's off a 1-px
    band, on every pass's floor and under every kind of light. The shadow ray used to leave from
    the shaded point in float32 and aim at the light's float32 vector against float32 occluders:
    each rounding, 2^-24 of the distance from the eye, is 50 to 300 pixels of a 1e7 zoom, and
    the edge wandered off by as many (755 to 1,294 of 4,096 pixels wrong on the mesh floor)."""
    for zoom in (1e5, 1e7):
        sc = zoomed_onto_the_edge(ZOOM_LIGHTS[light], zoom_floor(floor), zoom)
        frame = renderer.render(sc)
        t, k, *_ = trace(sc)
        on_floor = (k == 0).reshape(frame.object_id.shape) & (frame.object_id == 1)
        assert_the_twins_edge(frame, sc, on_floor, zoom)


def zoom_caster(kind):
    """A set of ``kind`` over the origin, its values not float32's (each rounding, 2^-24 of a
    unit, is some 10 pixels of a 1e7 zoom), the member over the origin casting the edge."""
    from gpuobjects import CylinderSet
    from gpuobjects.primitives.ellipsoids import EllipsoidSet

    centers = np.array([[0.01234567891, HEIGHT + 0.00987654321, -0.0111111111], [1.3, 1.2, -1.4], [-1.5, 0.9, 1.2],
                        [0.2345678912, HEIGHT + 0.5432198765, 0.1987654321]])
    sizes = np.array([RADIUS, 0.2, 0.3, 0.1234567891])
    if kind == "cylinders":
        tilt = np.array([0.1234567, 0.0765432, 0.6543219]) * sizes[:, None]
        mids = centers + np.array([[4.8e-8, 0.0, 0.0]] + [[0.0, 0.0, 0.0]] * 3)   # float32 rounds its x by 6e-8
        return CylinderSet(mids - tilt, mids + tilt, sizes * 0.7654321, True, GREY)
    if kind == "ellipsoids":
        q = np.array([[0.9876543, 0.1234567, 0.0456789, 0.0987654]] * 4)
        return EllipsoidSet(centers, sizes[:, None] * [1.0, 0.6543211, 0.8765433],
                            q / np.linalg.norm(q, axis=1, keepdims=True), GREY)
    return SphereSet(centers, sizes, GREY)


@pytest.mark.parametrize("light", list(ZOOM_LIGHTS))
@pytest.mark.parametrize("kind", ["spheres", "cylinders", "ellipsoids"])
def test_a_sets_exact_shadow_is_the_twins_at_1e5_and_1e7_zoom(renderer, kind, light):
    """A set's shadow walks its grid in double there, against its members' rows to 48 bits
    (float32 and its residual)."""
    caster = zoom_caster(kind)
    for zoom in (1e5, 1e7):
        sc = zoomed_onto_the_edge(ZOOM_LIGHTS[light], zoom_floor("parallelogram"), zoom, caster=caster)
        frame = renderer.render(sc)
        on_floor = frame.object_id == 1
        assert_the_twins_edge(frame, sc, on_floor, zoom)


def test_a_zoomed_multisampled_frame_keeps_the_exact_edge(renderer):
    """At 4 samples each sample's shadow ray leaves from its own point in double: the resolved
    frame's shadow is the twin's off a 1-px band at 1e7x."""
    sc = zoomed_onto_the_edge(ZOOM_LIGHTS["slanted"], zoom_floor("mesh"), 1e7)
    sc = replace(sc, camera=replace(sc.camera, samples=4))
    frame = renderer.render(sc)
    expected = visibility_frame(replace(sc, camera=replace(sc.camera, samples=1)), light=1) < 0.5
    green = frame.color[..., 1]
    shadowed = green < 0.5 * (green.min() + green.max())
    assert 0.2 < expected.mean() < 0.8
    wrong = (shadowed != expected) & ~band(expected, 1)
    assert not wrong.any(), f"{wrong.sum()} pixels off the twin's shadow"


def test_exact_shadow_rays_go_double_only_where_float32_would_move_the_edge(renderer):
    """Unzoomed, no program holds SHADOW_PRECISE (every frame is what it was, bit for bit:
    tests/test_frame_hashes.py); zoomed 1e5 times, every shading program does, and by the
    estimate the switch lies between a zoom of 100 and 10,000 at 64 pixels."""
    from gpuobjects import precision

    for zoom, precise in ((1.0, False), (1e5, True)):
        r = Renderer(renderer.ctx)
        sc = zoomed_onto_the_edge(ZOOM_LIGHTS["point"], zoom_floor("mesh"), zoom)
        try:
            r.render(sc)
            shading = [p for p in r.programs if "lighting_at" in p.source and "DEPTH_ONLY" not in p.defines]
        finally:
            r.release()
        assert len(shading) == 2 and all(("SHADOW_PRECISE" in p.defines) == precise for p in shading), zoom
        estimate = precision.shadow_rounding_px(sc.camera, sc.camera.view_from_world(), *scene_box(sc.objects, sc.camera))
        assert (estimate > precision.BUDGET_PX) == precise
    base = zoomed_onto_the_edge(ZOOM_LIGHTS["point"], zoom_floor("mesh"), 1.0).camera
    for zoom, over in ((100.0, False), (1e4, True)):
        cam = replace(base, fov_y=base.fov_y / zoom)
        assert (precision.shadow_rounding_px(cam, cam.view_from_world(), -np.ones(3), np.ones(3))
                > precision.BUDGET_PX) == over


def test_without_doubles_a_zoomed_exact_shadow_stays_float32_and_says_so(renderer):
    sc = zoomed_onto_the_edge(ZOOM_LIGHTS["slanted"], zoom_floor("parallelogram"), 1e5)
    with pytest.warns(UserWarning, match=r"exact shadows are cast in float32 .*no doubles"):
        frame = renderer.with_limits(fp64=False).render(sc)
    assert (frame.object_id == 1).mean() > 0.9


@pytest.mark.parametrize("floor", ["mesh", "parallelogram"])
@pytest.mark.parametrize("zoom", [1e3, 1e6])
def test_a_wall_on_the_floor_lets_no_light_under_it(renderer, floor, zoom):
    """An open wall standing on the floor, lit from its far side at 45 degrees, shadows the
    floor behind it out to its height (the analytic shadow), right up to its foot. The shadow
    ray used to start 1e-4 of its distance from the eye along against every occluder, so the
    wall missed the floor points closer to it than that: a lit band along its foot, 9 pixels
    wide at 1000x (light leaking under walls). It starts there against the object it leaves
    only, and a few hundred steps of its precision along against the others."""
    from gpuobjects.primitives import Parallelogram

    wall = Parallelogram([0.0, 0.0, -1.0], [0.0, 0.0, 2.0], [0.0, 1.0, 0.0], GREY)
    light = Light("directional", vector=(-1.0, -1.0, 0.0), shadow="exact")
    # seen from above its foot, the wall edge on: the floor both sides of it
    cam = Camera(eye=[0.0, 3.0, 0.5], target=[0.0, 0.0, 0.0], fov_y=40.0 / zoom, near=0.1, resolution=(64, 64))
    sc = Scene(cam, (zoom_floor(floor), wall), (Light("ambient", intensity=AMBIENT), light))
    frame = renderer.render(sc)
    t, k, _, _, o, d, _ = trace(sc)
    p = (o + t[:, None] * d).reshape(64, 64, 3)
    on_floor = (k == 0).reshape(64, 64) & (frame.object_id == 1)
    behind = on_floor & (p[..., 0] < 0.0) & (p[..., 0] > -1.0)
    assert behind.sum() > 1000 and (on_floor & ~behind).sum() > 1000, (behind.sum(), on_floor.sum())
    green = frame.color[..., 1]
    shadowed = green < 0.5 * (green[on_floor].min() + green[on_floor].max())
    wrong = (shadowed != behind) & on_floor & ~band(behind, 1)
    twin = (visibility_frame(sc, light=1) < 0.5) != behind
    assert not (twin | wrong)[on_floor & ~band(behind, 1)].any(), (
        f"floor pixels off the wall's shadow: the twin's {twin[on_floor & ~band(behind, 1)].sum()}, GL's {wrong.sum()}")


def _exact_labels():
    from gpuobjects.primitives.kinds import exact_occluders

    return [label for label in _labels() if exact_occluders([every_kind_lit(label, 1.0).objects[1]])]


@pytest.mark.parametrize("label", _exact_labels())
def test_every_exact_occluders_edge_is_the_twins_at_1e7_zoom(renderer, label):
    """Every kind that casts exactly, over a floor, zoomed 1e7 times onto a point of its
    shadow's edge: no pixel off the twin's edge beyond a 1-pixel band (its rows reach the shadow
    rays in double there, and are unpacked and cast in double by its own routine), over an
    analytic floor (the mesh floor's, tests/test_precision.py)."""
    from gpuobjects.primitives import Parallelogram

    base = every_kind_lit(label, 1.0)
    key = base.lights[1]
    lights = (Light("ambient", intensity=AMBIENT), key)
    objects = (Parallelogram([-4.0, 0.0, 4.0], [8.0, 0.0, 0.0], [0.0, 0.0, -8.0], GREY), base.objects[1])
    eye = base.camera.eye

    def lit(q):
        return light_visibility(Scene(base.camera, objects, lights), q[None], eye, [key], receivers=0)[0][0] > 0.5

    lo, hi = objects[1].bounds()
    toward = np.asarray(key.vector) / np.linalg.norm(key.vector)        # where the light goes
    under = 0.5 * (lo + hi) + toward * (0.5 * (lo[1] + hi[1]) / -toward[1])
    grid = [under + [x, 0.0, z] for x in np.linspace(-0.6, 0.6, 13) for z in np.linspace(-0.6, 0.6, 13)]
    inside = next(q for q in grid if not lit(q))                         # a floor point in the shadow
    a, b = 0.0, 6.0                                                      # along +x out of it: to a lit one
    for _ in range(70):
        m = 0.5 * (a + b)
        a, b = (a, m) if lit(inside + [m, 0.0, 0.0]) else (m, b)
    edge = inside + [a, 0.0, 0.0]
    for offset in ([0.0, 0.8, 4.0], [4.0, 0.8, 0.0], [0.0, 0.8, -4.0], [-4.0, 0.8, 0.0]):
        sc = Scene(Camera(eye=edge + offset, target=edge, fov_y=40.0 / 1e7, near=0.1, resolution=(48, 48)),
                   objects, lights)
        t, k, *_ = trace(sc)
        if (k == 0).all():                                               # the floor fills the view
            break
    else:
        raise AssertionError("no view of the edge shows the floor alone")
    frame = renderer.render(sc)
    on_floor = frame.object_id == 1
    expected = on_floor & (visibility_frame(sc, light=1) < 0.5)
    assert on_floor.mean() > 0.9 and 0.2 < expected.sum() / on_floor.sum() < 0.8
    green = frame.color[..., 1]
    shadowed = green < 0.5 * (green[on_floor].min() + green[on_floor].max())
    wrong = (shadowed != expected) & on_floor & ~band(expected, 1)
    assert not wrong.any(), f"{wrong.sum()} pixels off the twin's shadow"
