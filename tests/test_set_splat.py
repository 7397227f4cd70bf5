"""The instanced sets' compute splat path (gpuobjects/gl/set_splat.py, docs/sphere-sets.md's
"Cylinder and ellipsoid sets"): cylinder and ellipsoid sets against the float64 twin and the
quads path per pixel, perspective and orthographic, a mesh through them, per-half colours,
the wide members' hand-over to the quads, the double-precision hand-over, multisampled
frames, and ``set_path = "auto"``'s choice from the frame's estimate."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import test_cylinders
import test_precision
from support.frames import EdgeBand, check_against_twin, drawn_with_pass, interior
from support.programs import storage_blocks
from support.scenes import Camera, plane_mesh, scene
from gpuobjects import CylinderSet, EllipsoidSet, render_reference
from gpuobjects.compare.stress_checks import surface_ids
from gpuobjects.lighting import Material

MATTE = Material("matte", (0.8, 0.8, 0.8), 0.0, 1.0)
SHINY = Material("shiny", (0.8, 0.8, 0.8), 0.5, 32.0)


@pytest.fixture(scope="module")
def splat(renderer):
    from gpuobjects import Renderer

    if not renderer.has_compute:
        pytest.skip("the splat path needs GL 4.3")
    return Renderer(renderer.ctx, set_path="splat")


@pytest.fixture(scope="module")
def quads(renderer):
    from gpuobjects import Renderer

    return Renderer(renderer.ctx, set_path="quads")


def sticks(n=150, seed=4, capped=True):
    rng = np.random.default_rng(seed)
    starts = rng.uniform(-0.8, 0.8, (n, 3))
    d = rng.normal(size=(n, 3))
    ends = starts + 0.45 * d / np.linalg.norm(d, axis=1, keepdims=True)
    return CylinderSet(starts, ends, rng.uniform(0.03, 0.08, n), capped, SHINY, "sticks",
                       rng.uniform(0.05, 1.0, (n, 2, 3)))


def glyphs(n=120, seed=6):
    rng = np.random.default_rng(seed)
    return EllipsoidSet(rng.uniform(-0.8, 0.8, (n, 3)), rng.uniform(0.04, 0.25, (n, 3)), rng.normal(size=(n, 4)),
                        SHINY, "glyphs", rng.uniform(0.05, 1.0, (n, 3)))


SETS = {"cylinders": sticks, "open cylinders": lambda: sticks(capped=False), "ellipsoids": glyphs}


def camera(projection, resolution=(80, 64), **extra):
    return Camera(eye=[0.4, 0.3, 3.2], target=[0, 0, 0], projection=projection, view_height=2.2, fov_y=40,
                  near=0.1, far=10, resolution=resolution, **extra)


def drawn(r, sc):
    """The frame, and what the set's pass did (its path, its wide members, auto's estimate)."""
    return drawn_with_pass(r, sc, lambda p: dict(
        path=p.frame_path, wide=p.splat.wide_members() if p.splat is not None else None,
        overdraw=p.last_overdraw, members_per_pixel=p.last_members_per_pixel))


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("kind", list(SETS))
def test_the_splat_path_matches_the_twin_and_the_quads_with_a_mesh_through_the_set(splat, quads, kind, projection):
    sc = scene(camera(projection), SETS[kind](), plane_mesh(1.2, 0.02))
    frame, info = drawn(splat, sc)
    assert info["path"] == "splat" and info["wide"] == 0
    ref = render_reference(sc)
    band = EdgeBand(sc, raster_eps_px=1.0 / 256)
    assert band.off(frame.object_id != ref.object_id).sum() == 0
    assert (ref.object_id == 2).sum() > 100         # the plane shows, in front of some members
    keep = interior(surface_ids(sc, ref), 1) & (ref.object_id == 1)
    assert keep.sum() > 200
    rel = np.abs(frame.depth[keep] - ref.depth[keep]) / ref.depth[keep]
    assert rel.max() <= 1e-5, rel.max()
    # against the quads path: the same pixels, colour within 1/255 and depth within the twin's tolerance
    other = quads.render(sc, normals=True)
    assert band.off(frame.object_id != other.object_id).sum() == 0
    same = (frame.object_id == 1) & (other.object_id == 1)
    assert np.abs(frame.color[same, :3] - other.color[same, :3]).max() <= 1.0 / 255
    assert (np.abs(frame.depth[same] - other.depth[same]) / other.depth[same]).max() <= 1e-5


@pytest.mark.parametrize("projection", ["orthographic", "perspective"])
def test_per_half_colours_switch_at_the_bonds_middle_on_the_splat_path(splat, projection):
    test_cylinders.test_per_half_colours_switch_at_the_bonds_middle(splat, projection)


@pytest.mark.parametrize("kind", ["cylinders", "ellipsoids"])
def test_wide_members_and_those_across_near_go_to_the_quads(splat, kind):
    """With the splat path's widest box at 6 pixels most members are drawn by the indirect
    quads (their rows pulled from the set's buffer), the rest by the splat: the frame still
    matches the twin; and the eye inside the set (members across near) as well."""
    from gpuobjects import Renderer

    narrow = Renderer(splat.ctx, set_path="splat")
    narrow.device.options = replace(narrow.device.options, set_max_side=6.0)
    sc = scene(camera("perspective"), SETS[kind](), plane_mesh(1.2, 0.02))
    _, info = drawn(narrow, sc)
    assert info["path"] == "splat" and 0 < info["wide"] < len(sc.objects[0])
    check_against_twin(narrow, sc)
    # the near plane through the members nearest the eye
    close = Camera(eye=[0.1, 0.05, 1.3], target=[0, 0, 0], fov_y=70, near=0.35, far=10, resolution=(80, 64))
    sc = scene(close, SETS[kind]())
    lo, hi = sc.objects[0].bounds()
    assert lo[2] < 1.3 - 0.35 < hi[2] < 1.3
    _, info = drawn(splat, sc)
    assert info["path"] == "splat" and info["wide"] > 0
    check_against_twin(splat, sc)


def test_a_view_that_needs_double_is_drawn_by_the_quads_in_double(splat):
    """A set zoomed 1e6 times into a silhouette (test_precision's zoom) needs double: the
    splat path hands the frame to the quads in double, which hold the twin's budgets; the
    same set unzoomed is the splat path's, in float32."""
    from gpuobjects.compare.sweep import zoomed
    from gpuobjects.precision import BUDGET_DEPTH, BUDGET_PX, DOUBLE, FLOAT32

    for make in (sticks, glyphs):
        obj = make()
        cam, point = test_precision.framed(obj, "perspective")
        _, info = drawn_with_pass(splat, scene(cam, obj), lambda p: (p.frame_path, p.precision))
        assert info == ("splat", FLOAT32)
        sc = scene(zoomed(cam, point, 1e6), obj)
        _, info = drawn_with_pass(splat, sc, lambda p: (p.frame_path, p.precision))
        assert info == ("quads", DOUBLE)
        sil, depth, chosen, compared = test_precision.errors(splat, sc)
        assert chosen == DOUBLE and compared > 500 and sil <= BUDGET_PX and depth <= BUDGET_DEPTH, \
            (obj.TYPE, sil, depth, compared)


def test_multisampled_frames_agree_with_the_quads(splat, quads):
    """Each sample cast by the splat path under the sample mask: the resolved frame (its
    alpha the samples' coverage) equals the quads path's within 1/255, and a frame after it
    the same (the resolve leaves the pixels' words cleared)."""
    for make in (sticks, glyphs):
        sc = scene(camera("perspective", samples=4), make(), plane_mesh(1.2, 0.02))
        a, b = splat.render(sc), quads.render(sc)
        edge = (a.color[..., 3] > 0.0) & (a.color[..., 3] < 1.0)
        assert edge.sum() > 50 and (a.color[..., 3] == 1.0).sum() > 500
        assert np.abs(a.color - b.color).max() <= 1.0 / 255
        assert np.array_equal(splat.render(sc).color, a.color)


def spread(n, size, seed=2):
    """``n`` cylinders of length ``size`` at random in [-1, 1]^3."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(-1.0, 1.0, (n, 3))
    d = rng.normal(size=(n, 3))
    d *= 0.5 * size / np.linalg.norm(d, axis=1, keepdims=True)
    return CylinderSet(c - d, c + d, 0.15 * size, True, MATTE)


def test_auto_takes_the_splat_path_for_a_dense_frame_and_the_quads_for_a_sparse_one(renderer):
    """``auto`` decides from the frame's estimate: a frame is dense where the members per pixel of
    the set's rectangle reach m + k times its estimated overdraw (the kind's SPLAT_DENSITY).
    20,000 thin members filling a 96 x 96 frame are dense; the same members seen at 1,024 x 1,024
    are sparse; members ten times longer at 384 x 384 have members enough for m alone, but their
    overdraw (a thick cylinder's box costs the splat path more than its quad's fragments) asks
    for more: the quads. A set of fewer members than its kind's SPLAT_MIN stays on the quads."""
    from gpuobjects import Renderer

    if not renderer.has_compute:
        pytest.skip("the splat path needs GL 4.3")
    auto = Renderer(renderer.ctx, set_path="auto")
    m, k = CylinderSet.SPLAT_DENSITY
    obj = spread(20_000, 0.003)
    cam = Camera(eye=[0.4, 0.3, 3.2], target=[0, 0, 0], fov_y=40, near=0.1, far=10, resolution=(96, 96))
    _, dense = drawn(auto, scene(cam, obj))
    assert dense["path"] == "splat" and dense["members_per_pixel"] >= m + k * dense["overdraw"]
    _, sparse = drawn(auto, scene(replace(cam, resolution=(1024, 1024)), obj))
    assert sparse["path"] == "quads" and sparse["members_per_pixel"] < m
    _, thick = drawn(auto, scene(replace(cam, resolution=(384, 384)), spread(20_000, 0.1)))
    assert thick["path"] == "quads" and m <= thick["members_per_pixel"] < m + k * thick["overdraw"]
    _, few = drawn(auto, scene(cam, spread(CylinderSet.SPLAT_MIN - 1, 0.05)))
    assert few["path"] == "quads" and few["overdraw"] is None


def test_auto_keeps_each_kind_below_its_own_minimum_on_the_quads(renderer):
    """Each kind's ``SPLAT_MIN`` (ellipsoids 4,096, cylinders 16,384: their quads cost 18 and 6
    bound vertices a member) unless ``set_splat_min`` names one for every kind: 8,000 members
    filling a 96 x 96 frame are dense either way, and take the splat path as ellipsoids, the
    quads as cylinders, and the quads as ellipsoids under a minimum of 10,000."""
    from gpuobjects import Renderer

    if not renderer.has_compute:
        pytest.skip("the splat path needs GL 4.3")
    assert EllipsoidSet.SPLAT_MIN < 8_000 < CylinderSet.SPLAT_MIN
    cam = Camera(eye=[0.4, 0.3, 3.2], target=[0, 0, 0], fov_y=40, near=0.1, far=10, resolution=(96, 96))
    cylinders = spread(8_000, 0.05)
    rng = np.random.default_rng(4)
    ellipsoids = EllipsoidSet(rng.uniform(-1.0, 1.0, (8_000, 3)), rng.uniform(0.01, 0.03, (8_000, 3)),
                              rng.normal(size=(8_000, 4)), MATTE)
    auto = Renderer(renderer.ctx, set_path="auto")
    _, e = drawn(auto, scene(cam, ellipsoids))
    m, k = EllipsoidSet.SPLAT_DENSITY
    assert e["path"] == "splat" and e["members_per_pixel"] >= m + k * e["overdraw"]
    _, c = drawn(auto, scene(cam, cylinders))
    assert c["path"] == "quads" and c["overdraw"] is None
    fixed = Renderer(renderer.ctx, set_path="auto")
    fixed.device.options = replace(fixed.device.options, set_splat_min=10_000)
    _, f = drawn(fixed, scene(cam, ellipsoids))
    assert f["path"] == "quads" and f["overdraw"] is None


def test_the_splat_paths_bind_no_more_storage_than_they_ask_the_context_for(splat):
    """Every program the splat paths built (spheres, per-sphere colours, cylinders, ellipsoids,
    a multisampled frame) binds storage blocks within SPLAT_STORAGE, the limits a context is
    asked for before the paths are taken (gpuobjects/gl/device.py): binding points, and blocks
    per vertex, fragment and compute stage."""
    from gpuobjects import Renderer
    from gpuobjects.gl.device import SPLAT_STORAGE
    from gpuobjects.primitives import SphereSet

    r = Renderer(splat.ctx, set_path="splat", sphere_path="splat")
    rng = np.random.default_rng(3)
    balls = SphereSet(rng.uniform(-0.8, 0.8, (300, 3)), rng.uniform(0.02, 0.1, 300), SHINY, "balls",
                      rng.uniform(0.1, 1.0, (300, 3)))
    for obj in (sticks(), glyphs(), balls):
        for samples in (1, 4):
            r.render(scene(camera("perspective").with_samples(samples), obj))
    bindings, stages = set(), {"vertex": 0, "fragment": 0, "compute": 0}
    for program in r.programs:
        parts = program.source.split("#version")[1:]
        kinds = ["compute"] if len(parts) == 1 else ["vertex", "fragment"]
        for kind, part in zip(kinds, parts):
            blocks = storage_blocks(part)
            bindings |= blocks
            stages[kind] = max(stages[kind], len(blocks))
    assert stages["compute"] > 0 and stages["fragment"] > 0          # the splat paths ran
    assert max(bindings) < SPLAT_STORAGE[0], sorted(bindings)
    assert all(have <= need for have, need in zip((stages["vertex"], stages["fragment"], stages["compute"]),
                                                  SPLAT_STORAGE[1:])), stages


def test_a_context_with_fewer_storage_buffers_takes_the_other_paths(splat):
    """GL 4.3 promises 8 binding points and no storage block outside compute: there the splat
    paths are not taken by auto (large sphere sets by points, dense cylinder sets by quads), and
    asked for by name they are refused with the limit named."""
    from gpuobjects import Renderer
    from gpuobjects.gl.instance_pass import InstancePass
    from gpuobjects.primitives import SphereSet

    small = Renderer(splat.ctx).with_limits(storage=(8, 0, 0, 8))
    auto = Renderer(splat.ctx, limits=small.limits)
    rng = np.random.default_rng(5)
    many = SphereSet(rng.uniform(-1, 1, (20000, 3)), np.full(20000, 0.01), SHINY, "many")
    assert Renderer(splat.ctx).sphere_path_for(many) == "splat"
    assert auto.sphere_path_for(many) == "points"
    dense = sticks(n=20000)
    assert InstancePass.path_for(Renderer(splat.ctx).device, dense) == "auto"
    assert InstancePass.path_for(auto.device, dense) == "quads"
    for path in ({"sphere_path": "splat"}, {"set_path": "splat"}):
        with pytest.raises(RuntimeError, match="GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS >= 18; this context's is 8"):
            Renderer(splat.ctx, limits=small.limits, **path)
