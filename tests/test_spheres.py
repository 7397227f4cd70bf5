"""Large sphere sets: the three drawing paths against the twin, and the loaders.

The instanced-quad path, the points path and the compute splat path must
give the twin's depth (1e-6 relative, away from edges) and coverage (off
the 1e-3 px band), and the quads' colour within 1/255 off that band, in perspective and
orthographic, with wide spheres sent to the splat path's indirect draw,
the eye inside a sphere, spheres cut by the near plane and a mesh through
the set.
"""

from __future__ import annotations

import gzip

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from support.scenes import Camera, plane_mesh, scene
from gpuobjects import InputError, Renderer, SphereSet, load_scene, render_reference
from gpuobjects.compare.stress_checks import surface_ids
from gpuobjects.gl.device import PointsOptions, SplatOptions
from gpuobjects.gl.passes import SpherePass
from gpuobjects.gl.sphere_cells import SetCells, group_bounds, point_groups
from gpuobjects.gl.sphere_splat import SplatPath
from gpuobjects.loaders import generate_points, load_points, pdb_element, read_pdb_atoms
from gpuobjects.resources import scene_dir
from gpuobjects.viewer import orbit
from support.scenes import CAMERA, error_of

from support.frames import EdgeBand, interior


@pytest.fixture(scope="module")
def paths(renderer):
    if not renderer.has_compute:
        pytest.skip("no GL 4.3: the splat path is not available")
    return {path: Renderer(renderer.ctx, sphere_path=path) for path in ("quads", "points", "splat")}


def blob(n=1500, seed=2, radius=0.09):
    rng = np.random.default_rng(seed)
    c = generate_points("blob", n, seed)
    radii = radius * rng.uniform(0.5, 1.5, n)
    return SphereSet(c, radii)


CASES = {
    "perspective": (Camera(eye=[0.4, 0.3, 3.0], target=[0, 0, 0], fov_y=40, near=0.1, far=10,
                           resolution=(80, 64)), False),
    "orthographic": (Camera(eye=[0.4, 0.3, 3.0], target=[0, 0, 0], projection="orthographic", view_height=2.4,
                            near=0.1, far=10, resolution=(80, 64)), False),
    "mesh through it": (Camera(eye=[0.4, 0.9, 3.0], target=[0, 0, 0], fov_y=40, near=0.1, far=10,
                               resolution=(80, 64)), True),
    "close: wide spheres and the near plane": (Camera(eye=[0.2, 0.1, 1.1], target=[0, 0, 0], fov_y=60, near=0.45,
                                                      far=10, resolution=(80, 64)), False),
    "eye inside a sphere": (None, False),
}


DEPTH_TOLERANCE = {"eye inside a sphere": 1e-5}
"""The eye 0.02 inside a sphere whose centre is stored, as every centre of a set, as a float32
offset from the set's anchor 1 unit away: the eye-to-centre vector carries 6e-8 of that unit,
up to 1e-5 of the depths seen (the stress matrix's float32 floor for this case)."""


def _scene(case):
    cam, with_mesh = CASES[case]
    spheres = blob()
    if cam is None:             # the eye inside sphere 0
        c = spheres.centers[0]
        cam = Camera(eye=c + [0.0, 0.0, 0.2 * spheres.radii[0]], target=c + [0.0, 0.0, -1.0], fov_y=70,
                     near=1e-3, far=10, resolution=(80, 64))
    objects = (spheres, plane_mesh(1.5, 0.05)) if with_mesh else (spheres,)
    return scene(cam, *objects)


@pytest.mark.parametrize("case", list(CASES))
def test_every_path_matches_the_twin(paths, case):
    sc = _scene(case)
    ref = render_reference(sc)
    band = EdgeBand(sc, raster_eps_px=1.0 / 256)
    keep = interior(surface_ids(sc, ref), 1) & (ref.object_id > 0)
    frames = {}
    for name, r in paths.items():
        f = frames[name] = r.render(sc)
        wrong = band.off(f.object_id != ref.object_id)
        assert wrong.sum() == 0, (name, int(wrong.sum()))
        same = keep & (f.object_id == ref.object_id)
        rel = np.abs(f.depth[same] - ref.depth[same]) / ref.depth[same]
        assert same.sum() > 150 and rel.max() <= DEPTH_TOLERANCE.get(case, 1e-6), (name, rel.max())
        assert np.isfinite(f.color).all()
    for name in ("points", "splat"):
        same = frames["quads"].object_id == frames[name].object_id
        assert same.any(), name
        over = same & (np.abs(frames["quads"].color - frames[name].color).max(axis=-1) > 1.0 / 255)
        assert not band.off(over).any(), (name, np.abs(frames["quads"].color[same] - frames[name].color[same]).max())


def splat(renderer, **options) -> Renderer:
    """A splat-path renderer on the same context with these :class:`SplatOptions`."""
    return Renderer(renderer.ctx, sphere_path="splat", splat=SplatOptions(**options))


def test_splat_path_sends_wide_spheres_to_quads_and_survives_overflow(paths):
    sc = _scene("close: wide spheres and the near plane")
    r = paths["splat"]
    gpu = r.prepare(sc)
    try:
        target = r.target(sc.camera.width, sc.camera.height)
        r.draw(gpu, sc.camera, target)
        (p,) = gpu.passes
        assert p.path == "splat" and 0 < p.splat.wide_spheres() < len(sc.objects[0])
        expected = target.read(sc.camera)
    finally:
        gpu.release()
    f = splat(r, big_capacity=4).render(sc)                  # the list overflows: quads draw the frame too
    np.testing.assert_array_equal(f.object_id, expected.object_id)
    ref = render_reference(sc)        # the two formulations round differently: compare away from edges
    keep = interior(surface_ids(sc, ref), 1) & (ref.object_id > 0)
    np.testing.assert_allclose(f.depth[keep], expected.depth[keep], rtol=1e-6)


@pytest.mark.parametrize("case", ["perspective", "close: wide spheres and the near plane", "mesh through it"])
def test_a_set_beyond_one_storage_buffer_is_drawn_window_by_window(paths, case):
    """A storage-buffer limit of 1,400 spheres for a set of 1,500 (llvmpipe's
    128 MiB holds 8.4 M; the frame's per-pixel buffers still fit): the splat
    path binds the set window by window, wide spheres included, and draws the
    very same frame as with the whole set bound."""
    sc = _scene(case)
    whole = paths["splat"].render(sc)
    windowed = paths["splat"].with_limits(storage_block=16 * 1400)
    gpu = windowed.prepare(sc)
    windows = gpu.passes[0].splat.windows()
    gpu.release()
    assert windows == [(0, 1280), (1280, 220)]
    assert sum(owned for _, owned in windows) == len(sc.objects[0])
    f = windowed.render(sc)
    np.testing.assert_array_equal(f.object_id, whole.object_id)
    np.testing.assert_array_equal(f.depth, whole.depth)
    np.testing.assert_array_equal(f.color, whole.color)
    windowed.release()


def _pixel_spheres(r, sc, marked=False):
    """Draw ``sc`` by the splat path; the set's sphere (its index in the set) at each pixel, -1 for
    none; with ``marked``, also how many pixels the resolve marked for the repair."""
    gpu = r.prepare(sc)
    try:
        r.draw(gpu, sc.camera, r.target(sc.camera.width, sc.camera.height))
        (p,) = [p for p in gpu.passes if isinstance(p, SpherePass)]
        raw = p.splat.pixel_words((sc.camera.width, sc.camera.height))
        index = (raw & 0x7FFFFFFF).astype(np.int64) - 1
        seen = np.where(index >= 0, p.order[np.maximum(index, 0)], -1)
        return (seen, int((raw >> 31).sum())) if marked else seen
    finally:
        gpu.release()


def _with_duplicates(spheres, dup):
    """The set with spheres ``dup`` appended once more: each such pair ties at every pixel."""
    return SphereSet(np.concatenate([spheres.centers, spheres.centers[dup]]),
                     np.concatenate([spheres.radii, spheres.radii[dup]]))


def test_splat_ties_resolve_to_the_later_sphere_every_frame(paths):
    """Spheres given twice tie bit for bit at every pixel they cover: the pixel
    takes the later copy (the larger index), however the work was scheduled,
    with the set bound whole or window by window; and the copies draw the
    frame of the set without them."""
    base = blob()
    dup = np.arange(0, len(base), 3)
    sc = scene(CASES["perspective"][0], _with_duplicates(base, dup))
    seen = _pixel_spheres(paths["splat"], sc)
    first_copies = set(dup.tolist())
    assert (seen >= len(base)).sum() > 500                   # the copies are seen...
    assert not np.isin(seen, list(first_copies)).any()        # ...and never their first copy
    windowed = paths["splat"].with_limits(storage_block=16 * 1400)      # the copies in the second window
    try:
        np.testing.assert_array_equal(_pixel_spheres(windowed, sc), seen)
    finally:
        windowed.release()
    plain = paths["splat"].render(scene(CASES["perspective"][0], base))
    f = paths["splat"].render(sc)
    np.testing.assert_array_equal(f.depth, plain.depth)
    np.testing.assert_array_equal(f.color, plain.color)


@pytest.mark.parametrize("case", ["perspective", "orthographic", "mesh through it", "duplicates"])
@pytest.mark.parametrize("fault", ["mark_every_pixel", "late_stores"])
def test_splat_repair_draws_the_same_frame(paths, case, fault):
    """Every pixel marked by the resolve, or every index left as lost races
    would leave it (the resolve must find each wrong one), then settled by the
    repair pass and its tile draw: the very frame, and the very sphere at each
    pixel, of the ordinary draw."""
    if case == "duplicates":            # ties at every pixel: the repair too takes the later copy
        sc = scene(CASES["perspective"][0], _with_duplicates(blob(), np.arange(0, 1500, 3)))
    else:
        sc = _scene(case)
    frame, seen = paths["splat"].render(sc), _pixel_spheres(paths["splat"], sc)
    faulty_renderer = splat(paths["splat"], **{fault: True})
    faulty, marked = _pixel_spheres(faulty_renderer, sc, marked=True)
    assert marked > 0.5 * (seen >= 0).sum()
    np.testing.assert_array_equal(faulty, seen)
    f = faulty_renderer.render(sc)
    np.testing.assert_array_equal(f.object_id, frame.object_id)
    np.testing.assert_array_equal(f.depth, frame.depth)
    np.testing.assert_array_equal(f.color, frame.color)


def test_splat_ties_beyond_their_list_go_through_the_repair(paths):
    """More ties than the list holds: the whole frame goes through the repair,
    and the frame and the sphere at each pixel stay those of a list that fits."""
    sc = scene(CASES["perspective"][0], _with_duplicates(blob(), np.arange(0, 1500, 3)))
    frame, seen = paths["splat"].render(sc), _pixel_spheres(paths["splat"], sc)
    small = splat(paths["splat"], tie_capacity=4)
    overflowed, marked = _pixel_spheres(small, sc, marked=True)
    assert marked == (seen >= 0).sum()
    np.testing.assert_array_equal(overflowed, seen)
    f = small.render(sc)
    np.testing.assert_array_equal(f.depth, frame.depth)
    np.testing.assert_array_equal(f.color, frame.color)


def test_splat_culling_phases_never_change_the_frame(paths):
    """A sparse set takes fewer culling phases than a dense one (its estimated
    overdraw is lower), and the frame is the same bit for bit with either
    phases, or none, and with the work groups culled whole by their bounds or
    not."""
    sparse = scene(CASES["perspective"][0], blob(1500, radius=0.01))
    dense = _scene("perspective")
    r = paths["splat"]
    overdraw = {}
    for name, sc in (("sparse", sparse), ("dense", dense)):
        gpu = r.prepare(sc)
        try:
            (p,) = gpu.passes
            view = gpu.view(sc.camera, normals=False, mesh_writes_depth=False)
            overdraw[name] = p.splat.cells.overdraw(view.camera, view.screen_rect(*p.obj.bounds()))
        finally:
            gpu.release()
    default = SplatOptions()
    assert overdraw["sparse"] < default.cull_overdraw <= overdraw["dense"], overdraw
    frames = {}
    for name, (phases, threshold, groups) in {"full": (default.phases, 0.0, True),
                                              "thin": (default.phases, np.inf, True),
                                              "none": ((0.0, 1.0), 0.0, True),
                                              "no group cull": (default.phases, 0.0, False)}.items():
        frames[name] = splat(r, phases=phases, cull_overdraw=threshold, group_cull=groups).render(dense)
    for name in ("thin", "none", "no group cull"):
        np.testing.assert_array_equal(frames[name].depth, frames["full"].depth)
        np.testing.assert_array_equal(frames[name].color, frames["full"].color)


@pytest.mark.parametrize("case", ["perspective", "orthographic", "mesh through it",
                                  "close: wide spheres and the near plane", "windowed", "every pixel repaired",
                                  "sparse"])
def test_splat_resolve_over_the_tiles_holding_splats_gives_the_same_frame(paths, case):
    """The resolve drawn as one quad per 8 x 8 tile that holds a splat
    (``tile_resolve_overdraw``) instead of one full-screen triangle: the very
    frame, bit for bit, and every tile holding a pixel some sphere won is
    flagged."""
    sc = scene(CASES["perspective"][0], blob(1500, radius=0.01)) if case == "sparse" else \
        _scene(case if case in CASES else "perspective")
    extra = {"mark_every_pixel": True} if case == "every pixel repaired" else {}
    whole = splat(paths["splat"], tile_resolve_overdraw=0.0, **extra)
    tiled = splat(paths["splat"], tile_resolve_overdraw=np.inf, **extra)
    if case == "windowed":
        whole, tiled = whole.with_limits(storage_block=16 * 1400), tiled.with_limits(storage_block=16 * 1400)
    frame = whole.render(sc)
    gpu = tiled.prepare(sc)
    try:
        w, h = sc.camera.resolution
        target = tiled.target(w, h)
        tiled.draw(gpu, sc.camera, target)
        f = target.read(sc.camera)
        (p,) = [q for q in gpu.passes if getattr(q, "splat", None)]
        assert (case == "windowed") == (len(p.splat.windows()) > 1)
        words = p.splat.pixel_words((w, h)).reshape(h, w)
        flagged = np.frombuffer(p.splat._held[(w, h)].read(), dtype=np.uint32).reshape(-(-h // 8), -(-w // 8)) != 0
        held = np.zeros_like(flagged)
        ys, xs = np.nonzero(words)
        held[ys // 8, xs // 8] = True
        assert held.any() and not (held & ~flagged).any()       # every tile holding a splat is drawn
        if case == "sparse":
            assert flagged.sum() < 0.75 * flagged.size          # and tiles are left out
    finally:
        gpu.release()
    np.testing.assert_array_equal(f.object_id, frame.object_id)
    np.testing.assert_array_equal(f.depth, frame.depth)
    np.testing.assert_array_equal(f.color, frame.color)


@pytest.mark.parametrize("case", ["perspective", "orthographic", "mesh through it"])
@pytest.mark.parametrize("capacity", ["list", "full list"])
def test_splat_spheres_seen_a_frame_ago_drawn_first_give_the_same_frames(paths, case, capacity):
    """A dense set of spheres of a few pixels: each frame lists the spheres it
    shows, once each; the next frame of the same size casts them first, then
    the rest culled, the survivors of each cull compacted (or, beyond the
    survivors' list, cast where they are). Frame after frame, camera moved or
    not, each is bit for bit the frame of a fresh draw without either."""
    sc = _scene(case)
    r = paths["splat"]
    turned = orbit(sc.camera, np.radians(25.0), 0.0)
    cams = [sc.camera, sc.camera, turned, turned, sc.camera]
    plain = splat(r, two_phase=False, compact=False)
    fresh = [plain.render(sc, cam) for cam in cams[:3]]
    fresh = [fresh[0], fresh[0], fresh[2], fresh[2], fresh[0]]
    r = splat(r, two_phase=True, compact=True, **({"survivor_capacity": 7} if capacity == "full list" else {}))
    gpu = r.prepare(sc)
    try:
        (p,) = [p for p in gpu.passes if isinstance(p, SpherePass)]
        size = (sc.camera.width, sc.camera.height)
        target = r.target(*size)
        for k, (cam, want) in enumerate(zip(cams, fresh)):
            r.draw(gpu, cam, target)
            f = target.read(cam)
            np.testing.assert_array_equal(f.object_id, want.object_id, err_msg=f"frame {k}")
            np.testing.assert_array_equal(f.depth, want.depth, err_msg=f"frame {k}")
            np.testing.assert_array_equal(f.color, want.color, err_msg=f"frame {k}")
            # the list the next frame starts from: each sphere some pixel holds, once
            seen = p.splat.shown.sizes[size]
            index = p.splat.pixel_words(size) & 0x7FFFFFFF
            shown = np.unique(index[index > 0]) - 1
            header = np.frombuffer(seen["lists"][seen["last"]].read(16), dtype=np.uint32)
            listed = np.frombuffer(seen["lists"][seen["last"]].read(4 * int(header[3]), offset=16), dtype=np.uint32)
            assert header[3] == len(shown) > 100 and header[0] == -(-len(shown) // 64)
            np.testing.assert_array_equal(np.sort(listed), shown)
            bits = np.unpackbits(np.frombuffer(seen["bits"][seen["last"]].read(), dtype=np.uint8),
                                 bitorder="little")[:p.count]
            np.testing.assert_array_equal(np.flatnonzero(bits), shown)
    finally:
        gpu.release()


@pytest.mark.parametrize("seed", range(3))
def test_each_group_bound_holds_its_spheres(seed):
    """The group cull skips a work group whose bounding sphere the tiles hide:
    every sphere of the group must lie inside that bound, as the float32
    numbers the GPU reads, with room for the GPU's rounding."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 5000))
    centers = rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-3, 3) + rng.uniform(-1e3, 1e3, 3)
    spheres = SphereSet(centers, rng.uniform(0.0, 1.0, n) * 10.0 ** rng.uniform(-4, 1))
    packed = spheres.pack()[np.argsort(rng.integers(0, 7, n), kind="stable")]
    firsts = np.arange(0, n, 64)
    groups = np.stack([firsts, np.minimum(64, n - firsts)], axis=1).astype(np.uint32)
    bounds = group_bounds(packed, groups).astype(np.float64)
    np.testing.assert_array_equal(group_bounds(packed, groups, chunk=5), bounds)   # chunk by chunk
    of = np.repeat(np.arange(len(groups)), groups[:, 1])
    p = packed.astype(np.float64)
    reach = np.linalg.norm(p[:, :3] - bounds[of, :3], axis=1) + p[:, 3]
    slack = bounds[of, 3] - reach
    assert (slack > 0.0).all() and (slack >= 1e-6 * (bounds[of, 3] + np.abs(bounds[of, :3]).max(axis=1))).all()


def as_point(cam, c, r, max_size, slack):
    """``sphere_as_point`` (primitives/sphere_splat.glsl) in float64, per sphere: view-space
    centres ``c`` (N, 3) and radii ``r`` (N,)."""
    res = np.array([cam.width, cam.height], dtype=np.float64)
    scale = 0.5 * res / cam.half_extent
    depth = -c[:, 2]
    if cam.orthographic:
        lo = (c[:, :2] - r[:, None]) * scale + 0.5 * res
        hi = (c[:, :2] + r[:, None]) * scale + 0.5 * res
    else:
        d, rr = np.maximum(depth, r * 1.5)[:, None], r[:, None]     # (d <= r fails the near test below)
        t = np.sqrt(c[:, :2] ** 2 + (d - rr) * (d + rr))
        lo = (t * c[:, :2] - rr * d) / (t * d + rr * c[:, :2]) * scale + 0.5 * res - 1.0 / 64.0
        hi = (t * c[:, :2] + rr * d) / (t * d - rr * c[:, :2]) * scale + 0.5 * res + 1.0 / 64.0
    centre, size = 0.5 * (lo + hi), (hi - lo).max(axis=1) + 1.0
    return ((depth + r <= cam.far) & (depth - r >= cam.near * (1.0 + 1e-4 * slack)) & (size + slack <= max_size)
            & np.all(centre >= slack, axis=1) & np.all(centre < res - slack, axis=1))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), orthographic=st.booleans(), log_size=st.floats(-3.0, 3.0),
       max_size=st.sampled_from([64.0, 255.0, 2047.0]))
def test_points_path_quads_leave_out_only_groups_of_sure_points(seed, orthographic, log_size, max_size):
    """The points path's quads skip a work group whose bound says every sphere of it is a
    point (``point_groups``): each of its spheres, as the float32 numbers the GPU reads, must
    pass the points' own test in float64 with a pixel to spare. Random sets seen from inside,
    across the viewport's edges and through the near plane."""
    rng = np.random.default_rng(seed)
    size = 10.0 ** log_size
    n = int(rng.integers(64, 3000))
    offset = rng.uniform(-1e3, 1e3, 3) * size
    centers = rng.normal(size=(n, 3)) * size + offset
    spheres = SphereSet(centers, rng.uniform(0.05, 1.0, n) * size * 10.0 ** rng.uniform(-3, 0.0))
    cells = SetCells.of(spheres, int(rng.integers(1, 300)))       # groups of the cells' order, as drawn
    packed, groups = spheres.pack()[cells.order], cells.flat
    bounds = group_bounds(packed, groups)
    eye = offset + rng.normal(size=3) * size * 10.0 ** rng.uniform(-0.5, 1.5)
    cam = Camera(eye=eye, target=offset + rng.normal(size=3) * 0.3 * size, fov_y=float(rng.uniform(20, 90)),
                 near=size * 10.0 ** rng.uniform(-4, -1), far=size * 1e4, resolution=(int(rng.integers(16, 600)), 64),
                 projection="orthographic" if orthographic else "perspective", view_height=3.0 * size)
    view_from_object = cam.view_from_world() @ np.block([[np.eye(3), spheres.anchor[:, None]], [0, 0, 0, 1]])
    sure = point_groups(bounds, view_from_object, cam, max_size)
    of = np.repeat(np.arange(len(groups)), groups[:, 1] & 0xFF)
    p = packed.astype(np.float64)
    c = p[:, :3] @ view_from_object[:3, :3].T + view_from_object[:3, 3]
    points = as_point(cam, c, p[:, 3], max_size, slack=1.0)
    assert points[sure[of]].all()


@pytest.mark.parametrize("orthographic", [False, True])
def test_points_path_quads_leave_out_no_sphere_too_wide_for_a_point(orthographic):
    """Spheres one to a group, their boxes of pixels growing through the point size limit:
    a group is a sure point only where its sphere passes the points' test with a pixel to
    spare, and the widest sure point is within a few pixels of the limit."""
    n, max_size = 200, 64.0
    centers = np.stack([np.linspace(-2.0, 2.0, n), np.zeros(n), np.zeros(n)], axis=1)
    spheres = SphereSet(centers, np.linspace(0.3, 0.9, n))          # 34 to 100 pixels across
    cam = Camera(eye=[0.0, 0.0, 10.0], target=[0, 0, 0], fov_y=30, near=0.1, far=100, resolution=(600, 300),
                 projection="orthographic" if orthographic else "perspective", view_height=5.0)
    packed = spheres.pack()
    groups = np.stack([np.arange(n), np.ones(n)], axis=1).astype(np.uint32)
    view_from_object = cam.view_from_world() @ np.block([[np.eye(3), spheres.anchor[:, None]], [0, 0, 0, 1]])
    sure = point_groups(group_bounds(packed, groups), view_from_object, cam, max_size)
    p = packed.astype(np.float64)
    c = p[:, :3] @ view_from_object[:3, :3].T + view_from_object[:3, 3]
    assert as_point(cam, c, p[:, 3], max_size, slack=1.0)[sure].all()
    assert 0 < sure.sum() < n
    widest = as_point(cam, c, p[:, 3], max_size - 6.0, slack=0.0)
    assert sure[widest].all() and not sure.all()


@pytest.mark.parametrize("skip", ["groups skipped", "runs merged", "none skipped"])
def test_points_path_quads_skip_groups_of_points_only(paths, skip):
    """With the groups of sure points left out of its quads (their runs merged down to two,
    or not), or none left out, the points path gives the quads' frame bit for bit, for a set
    lying across the viewport's edge; the quads then cover a few runs of it, not all of it."""
    options = PointsOptions(skip_point_groups=skip != "none skipped", max_quad_runs=2 if skip == "runs merged" else 64)
    points = Renderer(paths["points"].ctx, sphere_path="points", points=options)
    cam = Camera(eye=[0.9, 0.3, 2.2], target=[0.6, 0, 0], fov_y=40, near=0.1, far=10, resolution=(80, 64))
    sc = scene(cam, blob(5000, radius=0.03))
    want = paths["quads"].render(sc)
    got = points.render(sc)
    np.testing.assert_array_equal(got.depth, want.depth)
    np.testing.assert_array_equal(got.color, want.color)
    gpu = points.prepare(sc)
    try:
        (p,) = gpu.passes
        runs = p.quad_runs(gpu.view(cam, normals=False, mesh_writes_depth=False), points.limits.max_point_size)
    finally:
        gpu.release()
    quads = sum(count for _, count in runs)
    assert 0 < quads and len(runs) <= options.max_quad_runs, (quads, len(runs))
    if skip == "groups skipped":
        assert quads < 0.8 * 5000, quads


@pytest.mark.parametrize("case", ["perspective", "orthographic", "close: wide spheres and the near plane"])
def test_points_path_draws_each_sphere_as_a_point_or_a_quad(paths, case):
    """The points path splits the set: points for the spheres GL draws whole
    as a point, quads for the others (centre beside the viewport, too wide,
    not beyond near). Each half alone covers part of the frame, most of it by
    points where the spheres lie in view; together they cover all of it."""
    sc = _scene(case)
    r = paths["points"]
    full = r.render(sc).coverage.astype(bool)
    halves = {}
    for half in ("points", "quads"):
        alone = Renderer(r.ctx, sphere_path="points", points=PointsOptions(half=half))
        halves[half] = alone.render(sc).coverage.astype(bool)
    assert not (halves["points"] & ~full).any() and not (halves["quads"] & ~full).any()
    np.testing.assert_array_equal(halves["points"] | halves["quads"], full)
    share = halves["points"].sum() / full.sum()
    assert share > (0.2 if case.startswith("close") else 0.9), share
    if case.startswith("close"):            # the wide and near spheres
        assert halves["quads"].sum() > 0.2 * full.sum()


def test_path_choice(renderer):
    tiny, small, large = blob(100), blob(300), blob(5000)
    auto = Renderer(renderer.ctx)
    want = "splat" if renderer.has_compute else "points"
    assert auto.sphere_path_for(tiny) == "quads" and auto.sphere_path_for(small) == "points"
    assert auto.sphere_path_for(large) == want
    assert Renderer(renderer.ctx, sphere_path="quads").sphere_path_for(large) == "quads"
    with pytest.raises(ValueError, match="sphere_path"):
        Renderer(renderer.ctx, sphere_path="sprites")


@pytest.mark.parametrize("count, radius, want", [
    (5000, 0.002, "points"),        # few spheres of about a pixel: points
    (5000, 0.2, "splat"),           # of about a hundred pixels: the splat path
    (5000, -0.2, "points"),         # seen 4 times larger, mostly wider than the splat path casts: points
    (20000, 0.002, "splat"),        # many of about a pixel: the splat path
])
def test_auto_draws_a_splat_set_frame_by_points_where_points_are_faster(paths, count, radius, want):
    """``auto``'s splat sets: each frame by the splat path or by points, as the frame's
    estimated pixels per sphere say (PassOptions.splat_small_spheres), and the frame that of
    the path it names (points: the quads' frame, bit for bit)."""
    cam = CASES["perspective"][0]
    if radius < 0:
        cam = cam.with_resolution(4 * cam.width, 4 * cam.height)
    spheres = SphereSet(generate_points("blob", count, 3), np.full(count, abs(radius)))
    sc = scene(cam, spheres)
    auto = Renderer(paths["splat"].ctx)
    gpu = auto.prepare(sc)
    try:
        target = auto.target(*sc.camera.resolution)
        auto.draw(gpu, sc.camera, target)
        (p,) = gpu.passes
        assert p.path == "splat" and p.frame_path == want
        f = target.read(sc.camera)
    finally:
        gpu.release()
    ref = paths[want].render(sc)
    np.testing.assert_array_equal(f.object_id, ref.object_id)
    np.testing.assert_array_equal(f.depth, ref.depth)
    np.testing.assert_array_equal(f.color, ref.color)


def test_splat_memory_is_16_bytes_per_sphere_plus_the_frame(paths):
    spheres = blob(20000)
    sc = scene(CASES["perspective"][0], spheres)
    r = paths["splat"]
    gpu = r.prepare(sc)
    try:
        r.draw(gpu, sc.camera, r.target(80, 64))
        # depth and index per pixel; per 8 x 8 tile its farthest depth, the repair's mark and list
        per_pixel = 8 * 80 * 64 + 12 * 10 * 8
        (p,) = gpu.passes
        groups = 8 * sum(len(g) for g in p.splat.cells.groups)      # (first, count) per work group of <= 64
        assert groups <= 8 * (20000 // 64 + len(p.splat.cells.groups))
        bits = 4 * (-(-20000 // 32))
        survivors = 16 + 4 * 20000                                  # the culls' survivors
        # the spheres a frame shows, two lists of at most one per pixel and their bits
        seen = 2 * (16 + 4 * 80 * 64) + 2 * bits
        assert list(p.splat.shown.sizes) == [(80, 64)]
        # per group its bounding sphere, and the list of groups a group cull leaves
        group_culls = 16 * groups // 8 + SplatPath.LIVE_OFFSET + groups
        tie_capacity = SplatOptions().tie_capacity
        # ... beside the repair's commands (32) and the ties' list
        assert gpu.memory_bytes() == 16 * 20000 + per_pixel + 16 + 4 * 20000 + bits + groups \
                + 32 + 16 + 16 * tie_capacity + survivors + seen + group_culls
    finally:
        gpu.release()


@pytest.mark.parametrize("case", ["dense", "sparse", "windowed"])
def test_splat_memory_estimate_bounds_what_the_path_allocates(paths, case):
    """``check_limits`` refuses a scene by ``SplatPath.splat_memory``: it must
    hold every buffer the splat path reserves, after frames that compact and
    list (dense), that do neither (sparse), and window by window."""
    spheres = blob(20000) if case != "sparse" else blob(20000, radius=0.005)
    sc = scene(CASES["perspective"][0], spheres)
    r = Renderer(paths["splat"].ctx, sphere_path="splat")
    if case == "windowed":
        r = r.with_limits(storage_block=16 * 7000)
    limit = r.limits.storage_block
    gpu = r.prepare(sc)
    try:
        target = r.target(80, 64)
        for _ in range(3):
            r.draw(gpu, sc.camera, target)
        (p,) = gpu.passes
        assert (case == "windowed") == (len(p.splat.windows()) > 1)
        used = gpu.memory_bytes() - 16 * len(spheres)
        bound = SplatPath.splat_memory(len(spheres), 80, 64, limit)
        assert used <= bound <= 2 * used + 8 * 80 * 64 + 16 * SplatOptions().tie_capacity, (used, bound)
    finally:
        gpu.release()
        r.release()


# -- loaders and scenes -----------------------------------------------------------------------
PDB = """\
HEADER    TEST
ATOM      1  N   MET A   1      11.104   6.134  -6.504  1.00  0.00           N
ATOM      2  CA  MET A   1      11.639   6.071  -5.147  1.00  0.00
HETATM    3 NA   NA  B   2       1.000   2.000   3.000  1.00  0.00
HETATM    4 CL   CL  B   3       4.000   5.000   6.000  1.00  0.00
ATOM      5  OW  SOL C   4       0.500   0.250   0.125  1.00  0.00
ATOM      6 1HB  ALA A   5       7.000   8.000   9.000  1.00  0.00
ENDMDL
ATOM      7  C   ALA A   6       0.000   0.000   0.000  1.00  0.00           C
"""


def test_pdb_reader_first_model_and_van_der_waals_radii(tmp_path):
    (tmp_path / "m.pdb").write_text(PDB)
    with gzip.open(tmp_path / "m.pdb.gz", "wt") as fh:
        fh.write(PDB)
    for name in ("m.pdb", "m.pdb.gz"):
        c, r = load_points(tmp_path / name)
        assert c.shape == (6, 3)
        np.testing.assert_array_equal(c[0], [11.104, 6.134, -6.504])
        np.testing.assert_array_equal(r, [1.55, 1.70, 2.27, 1.75, 1.52, 1.20])
    assert [pdb_element(line) for line in PDB.splitlines()[1:7]] == ["N", "C", "NA", "CL", "O", "H"]
    # an ion named by its charge (the shipped adk_oplsaa.pdb.gz's sodium) is the ion, not nitrogen
    assert pdb_element("ATOM  47678  NA  NA+  1299      81.260  64.982  10.926  1.00  0.00") == "NA"
    assert pdb_element("ATOM  47679  CL  CL-  1300       1.000   2.000   3.000  1.00  0.00") == "CL"
    # a TIP4P water's massless charge site (MW, no element column) is no atom: both readers skip it
    water = ("ATOM      1  OW  SOL   215      21.437  26.966   3.499  1.00  0.00\n"
             "ATOM      2  HW1 SOL   215      21.812  26.161   3.142  1.00  0.00\n"
             "ATOM      3  MW  SOL   215      21.500  26.900   3.400  1.00  0.00\n")
    (tmp_path / "w.pdb").write_text(water)
    c, r = load_points(tmp_path / "w.pdb")
    np.testing.assert_array_equal(r, [1.52, 1.20])
    assert list(read_pdb_atoms(tmp_path / "w.pdb")["elements"]) == ["O", "H"]
    (tmp_path / "bad.pdb").write_text("ATOM      1  N   MET A   1      11.1x4   6.134  -6.504\n")
    with pytest.raises(InputError, match="line 1: atom coordinates"):
        load_points(tmp_path / "bad.pdb")
    (tmp_path / "empty.pdb").write_text("HEADER    NOTHING\n")
    with pytest.raises(InputError, match="no ATOM"):
        load_points(tmp_path / "empty.pdb")


def test_generated_sets_and_their_errors():
    a = generate_points("blob", 5000, 3)
    np.testing.assert_array_equal(a, generate_points("blob", 5000, 3))
    assert a.shape == (5000, 3) and np.abs(a).max() <= 1.0 and not np.array_equal(a, generate_points("blob", 5000, 4))
    c = generate_points("cube", 1000, 0, 2.0)
    assert np.abs(c).max() <= 2.0
    base = CAMERA + '[[object]]\ntype = "spheres"\nradius = 0.01\n'
    sc = parse_scene_text(base + 'generate = "cube"\ncount = 2000\nextent = 3.0\n')
    assert len(sc.objects[0]) == 2000 and np.abs(sc.objects[0].centers).max() <= 3.0
    err = error_of(base + 'generate = "torus"\ncount = 10\n')
    assert err.key == "generate" and "'blob', 'cube'" in err.message
    err = error_of(base + 'generate = "cube"\ncount = 200000000\n')
    assert err.key == "count" and "100,000,000" in err.message
    err = error_of(base + 'generate = "cube"\n')
    assert err.key == "count"
    err = error_of(base + 'generate = "cube"\ncount = 5\ncenters = [[0, 0, 0]]\n')
    assert err.key in ("centers", "generate") and "not" in err.message


def parse_scene_text(text):
    from gpuobjects import parse_scene

    return parse_scene(text, "generated.toml")


def test_shipped_sets_load_with_their_sizes():
    bunny = load_scene(scene_dir() / "bunny_spheres.toml").objects[0]
    assert len(bunny) == 37706 and bunny.pack().nbytes == 16 * 37706
    molecule = load_scene(scene_dir() / "molecule.toml").objects[0]
    # H, O, N, C, S and the four sodium ions (residue NA+), coloured by element (the .pdb default);
    # the TIP4P water's 11,084 massless sites (MW) are no atoms
    assert len(molecule) == 36597 and set(np.unique(molecule.radii)) == {1.2, 1.52, 1.55, 1.7, 1.8, 2.27}
    assert molecule.colors is not None and molecule.pack_colors().nbytes == 4 * 36597
    assert len(load_scene(scene_dir() / "ribosome_size.toml").objects[0]) == 99130
