"""Layer 2: CSG objects on GL against the float64 twin: every operation,
nesting, coplanar and tangent leaves, meshes cutting them, the paper's flat
form, 32 leaves, many objects per scene, reflection and refraction."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from support.scenes import Camera, plane_mesh, scene
from support.frames import erode, normal_error_deg
from gpuobjects import Material, load_scene, render_reference
from gpuobjects.environment import Environment, studio
from gpuobjects.primitives import Box, Capsule, Cone, Csg, Cylinder, Parallelepiped, Quadric, Sphere, Tetrahedron
from gpuobjects.primitives.csg_tree import parse_tree
from gpuobjects.reference import trace
from gpuobjects.resources import scene_dir

pytestmark = pytest.mark.gl

RED = Material("red", (0.85, 0.2, 0.15), 0.5, 40.0)
BLUE = Material("blue", (0.2, 0.3, 0.9), 0.5, 60.0)
GREEN = Material("green", (0.2, 0.8, 0.3), 0.3, 20.0)
CAM = Camera(eye=[2.3, 1.8, 3.6], target=[0.0, 0.0, 0.0], fov_y=40.0, near=0.1, far=50.0, resolution=(96, 80))


def surfaces(sc, camera, offset=(0.0, 0.0)) -> np.ndarray:
    """Visible object and, for CSG objects, visible leaf per pixel (the twin)."""
    t, k, _, _, o, d, cos = trace(sc, camera, offset)
    sid = (k + 1) * 64
    for index, obj in enumerate(sc.objects):
        rows = np.flatnonzero(k == index)
        if obj.TYPE == "csg" and len(rows):
            _, _, leaf = obj.first_hit_leaf(o[rows], d[rows], camera.near / cos[rows], camera.far / cos[rows])
            sid[rows] += leaf + 1
    return sid.reshape(camera.height, camera.width)


def depth_jumps(depth) -> np.ndarray:
    d = np.where(np.isfinite(depth), depth, 1e30)
    out = np.zeros(d.shape, dtype=bool)
    jump_y = np.abs(np.diff(d, axis=0)) > 0.02 * np.minimum(d[1:], d[:-1])
    jump_x = np.abs(np.diff(d, axis=1)) > 0.02 * np.minimum(d[:, 1:], d[:, :-1])
    out[1:] |= jump_y
    out[:-1] |= jump_y
    out[:, 1:] |= jump_x
    out[:, :-1] |= jump_x
    return out


def check_csg(renderer, sc, *, min_pixels=300, depth_rtol=1e-5, normal_deg=0.05, color_tol=2.0 / 255.0,
              margin_px=1):
    """Coverage equal off the 1e-3 px band around the twin's surface edges
    (silhouettes and the curves where the visible leaf changes); depth,
    normals and colour equal at pixels ``margin_px`` away from those edges."""
    cam = sc.camera
    frame = renderer.render(sc, normals=True)
    ref = render_reference(sc)
    base = surfaces(sc, cam)
    unstable = np.zeros(base.shape, dtype=bool)
    radius = 1e-3 / np.cos(np.pi / 8)
    for a in np.arange(8) * (np.pi / 4):
        unstable |= surfaces(sc, cam, (radius * np.cos(a), radius * np.sin(a))) != base
    mismatch = (frame.object_id != ref.object_id) & ~unstable
    assert not mismatch.any(), f"{mismatch.sum()} pixels off the twin, e.g. {np.argwhere(mismatch)[:4].tolist()}"
    inner = np.zeros(base.shape, dtype=bool)
    for s in np.unique(base):
        if s >= 64:
            inner |= erode(base == s, margin_px)
    inner &= ~unstable & ~depth_jumps(ref.depth)
    assert inner.sum() >= min_pixels, f"only {inner.sum()} pixels compared"
    rel = np.abs(frame.depth[inner] - ref.depth[inner]) / ref.depth[inner]
    assert rel.max() <= depth_rtol, f"depth off by {rel.max():.3g}"
    assert normal_error_deg(frame, ref, inner).max() <= normal_deg
    err = np.abs(frame.color[inner, :3] - ref.color[inner, :3]).max()
    assert err <= color_tol, f"colour off by {err * 255:.2f}/255"
    return frame, ref, inner, base


def classic(center=(0.0, 0.0, 0.0), size=1.0):
    c = np.asarray(center, dtype=np.float64)
    leaves = (Box(c, np.full(3, size), np.eye(3), RED), Sphere.make(c, 1.36 * size, BLUE),
              *(Cylinder.make(c - 1.5 * size * e, c + 1.5 * size * e, 0.56 * size, material=GREEN)
                for e in np.eye(3)))
    return Csg(leaves, ("cube", "ball", "x", "y", "z"),
               parse_tree("difference(intersection(cube, ball), union(x, y, z))"), name="classic")


@pytest.mark.parametrize("op", ["union", "intersection", "difference"])
def test_each_operation_matches_twin(renderer, op):
    ball = Sphere.make([-0.5, 0.1, 0.0], 0.8, BLUE)
    cube = Box([0.4, 0.0, 0.1], [0.6, 0.55, 0.6], [0.3, 1.0, 0.2, 25.0], RED)
    if op == "intersection":            # the classic's rounded cube: both leaves face the eye
        ball = Sphere.make([0.05, 0.0, 0.1], 0.85, BLUE)
        cube = Box([0.0, 0.0, 0.0], [0.65, 0.65, 0.65], [0.3, 1.0, 0.2, 25.0], RED)
    cam = Camera(eye=[1.8, 1.4, 2.8], target=[0.0, 0.0, 0.0], fov_y=40.0, resolution=(96, 80))
    frame, ref, inner, base = check_csg(renderer, scene(cam, Csg((ball, cube), ("ball", "cube"),
                                                                 parse_tree(f"{op}(ball, cube)"))))
    assert len(np.unique(base[inner])) == 2                 # both leaves show


def test_three_level_nesting_matches_twin(renderer):
    sc = scene(CAM, classic())
    frame, ref, inner, base = check_csg(renderer, sc)
    assert len(np.unique(base[inner])) == 5                 # cube, ball and the three bores seen


def test_tree_beyond_the_mask_program_runs_the_postfix_codes(renderer):
    """33 operations over three leaves named again and again: the shader's
    postfix evaluation (the mask program holds 32), against the twin."""
    from gpuobjects.primitives.csg import MAX_MASK_NODES
    from gpuobjects.primitives.csg_tree import Node

    node = Node("union", (Node("cube"), Node("ball")))
    for i in range(MAX_MASK_NODES):
        node = Node(["difference", "union", "intersection"][i % 3], (node, Node(["rod", "ball", "cube"][i % 3])))
    csg = Csg((Box([0.0, 0.0, 0.0], [0.8, 0.8, 0.8], np.eye(3), RED), Sphere.make([0.3, 0.2, 0.0], 0.9, BLUE),
               Cylinder.make([-2.0, 0.0, 0.0], [2.0, 0.0, 0.0], 0.3, material=GREEN)), ("cube", "ball", "rod"), node)
    assert csg.masks is None
    frame, ref, inner, base = check_csg(renderer, scene(CAM, csg))
    assert len(np.unique(base[inner])) >= 2


def test_nesting_over_every_closed_primitive_type(renderer):
    """union(difference(ellipsoid, cone), intersection(parallelepiped, tetrahedron), clipped hyperboloid)."""
    ell = Quadric(np.diag([1 / 0.8 ** 2, 1 / 0.6 ** 2, 1 / 0.7 ** 2, -1.0]), None, True, BLUE)
    cone = Cone([0.0, -1.0, 0.0], [0.0, 1.0, 0.2], 0.45, 0.1, True, GREEN)
    ppd = Parallelepiped([0.3, -0.7, -0.5], [1.2, 0.0, 0.1], [0.2, 1.1, 0.0], [0.0, 0.1, 1.0], RED)
    tet = Tetrahedron([[0.9, 0.9, 0.0], [0.1, -0.8, 0.6], [1.6, -0.6, 0.5], [0.8, -0.6, -0.9]], GREEN)
    # (x + 1)^2 - y^2 + z^2 <= 0.04: a hyperboloid of one sheet, clipped and capped
    hyp = Quadric(np.array([[1.0, 0, 0, 1.0], [0, -1.0, 0, 0], [0, 0, 1.0, 0], [1.0, 0, 0, 0.96]]),
                  np.array([[-1.5, -0.8, -0.5], [-0.5, 0.8, 0.5]]), True, RED)
    csg = Csg((ell, cone, ppd, tet, hyp), ("ell", "cone", "ppd", "tet", "hyp"),
              parse_tree("union(difference(ell, cone), intersection(ppd, tet), hyp)"))
    frame, ref, inner, base = check_csg(renderer, scene(Camera(eye=[1.0, 1.6, 4.2], target=[0.0, 0.0, 0.0],
                                                               fov_y=45.0, resolution=(96, 80)), csg))
    assert len(np.unique(base[inner])) >= 4


def test_capsule_leaf_cut_and_joined(renderer):
    """union(difference(capsule, ball), capsule): the capsule as a CSG leaf, cut where its
    lateral surface meets a cap's sphere, and beside another capsule it crosses."""
    cap = Capsule.make([-0.9, -0.3, 0.0], [0.8, 0.4, 0.1], 0.45, material=BLUE)
    ball = Sphere.make([0.75, 0.55, 0.35], 0.4, material=RED)
    other = Capsule.make([0.0, -0.9, -0.3], [0.1, 0.9, 0.2], 0.25, material=GREEN)
    csg = Csg((cap, ball, other), ("cap", "ball", "other"), parse_tree("union(difference(cap, ball), other)"))
    frame, ref, inner, base = check_csg(renderer, scene(Camera(eye=[0.8, 1.4, 4.0], target=[0.0, 0.0, 0.0],
                                                               fov_y=45.0, resolution=(96, 80)), csg))
    assert len(np.unique(base[inner])) >= 3


def test_box_minus_a_box_sharing_faces_has_no_speckle(renderer):
    """Coplanar faces: the shared top, bottom, back and front and the right side."""
    a = Box([0.0, 0.0, 0.0], [1.0, 0.8, 0.7], np.eye(3), RED)
    b = Box([0.5, 0.0, 0.0], [0.5, 0.8, 0.7], np.eye(3), BLUE)
    c = Box([0.0, 0.4, 0.0], [1.0, 0.4, 0.7], np.eye(3), GREEN)
    cases = [("difference(a, b)", (a, b), ("a", "b")), ("difference(a, c)", (a, c), ("a", "c")),
             ("union(b, c)", (b, c), ("b", "c"))]
    for tree, leaves, names in cases:
        check_csg(renderer, scene(CAM, Csg(leaves, names, parse_tree(tree))))


def test_sphere_touching_a_cylinder_has_no_speckle(renderer):
    rod = Cylinder.make([-1.5, 0.0, 0.0], [1.5, 0.0, 0.0], 0.5, material=RED)
    ball = Sphere.make([0.2, 1.0, 0.0], 0.5, BLUE)            # tangent at (0.2, 0.5, 0)
    for tree in ("union(rod, ball)", "difference(rod, ball)", "difference(ball, rod)"):
        check_csg(renderer, scene(CAM, Csg((rod, ball), ("rod", "ball"), parse_tree(tree))))


def test_csg_cut_by_a_mesh_plane_shows_the_visible_surface(renderer):
    sc = scene(CAM, classic(), plane_mesh(size=2.5, height=0.25))
    frame, ref, inner, base = check_csg(renderer, sc)
    assert (base[inner] == 2 * 64).sum() > 200 and (base[inner] > 64).sum() > 200   # plane and object both seen


def test_flat_form_counts_as_algorithm_4(renderer):
    ball = Sphere.make([0.0, 0.0, 0.0], 1.0, BLUE)
    cube = Box([0.6, 0.5, 0.4], [0.6, 0.6, 0.6], np.eye(3), RED)
    rod = Cylinder.make([-2.0, 0.0, 0.3], [2.0, 0.1, 0.3], 0.35, material=GREEN)
    flat = Csg((ball, cube, rod), ("ball", "cube", "rod"), parse_tree("difference(union(ball, cube), rod)"), flat=True)
    tree = Csg(flat.leaves, flat.names, flat.tree)
    frame, ref, inner, base = check_csg(renderer, scene(CAM, flat))
    again = renderer.render(scene(CAM, tree))
    assert np.array_equal(again.object_id, frame.object_id)
    assert np.abs(again.depth[inner] - frame.depth[inner]).max() == 0.0


def test_thirty_two_leaves_and_many_objects(renderer):
    rng = np.random.default_rng(5)
    balls = tuple(Sphere.make(rng.uniform(-1.0, 1.0, 3), rng.uniform(0.2, 0.45), [RED, BLUE, GREEN][i % 3])
                  for i in range(31))
    box = Box([0.0, 0.0, 0.0], [0.9, 0.9, 0.9], np.eye(3), RED)
    names = tuple(f"b{i}" for i in range(31))
    big = Csg((*balls, box), (*names, "box"),
              parse_tree(f"intersection(union({', '.join(names)}), box)"))
    small = [classic((x, -1.6, -1.0), 0.35) for x in (-1.6, -0.6, 0.4, 1.4)]
    cam = Camera(eye=[0.0, 1.2, 5.5], target=[0.0, -0.4, 0.0], fov_y=45.0, resolution=(112, 96))
    frame, ref, inner, base = check_csg(renderer, scene(cam, big, *small))
    assert set(np.unique(frame.object_id)) == {0, 1, 2, 3, 4, 5}


def test_reflection_and_refraction_through_csg(renderer):
    from support.frames import compare_colour

    mirror = Material("m", (0.3, 0.3, 0.3), 0.5, 60.0, 0.6)
    glass = Material("g", (0.9, 0.95, 1.0), 0.5, 60.0, 0.0, 0.9, 1.5)
    lens = Csg((Sphere.make([0.0, 0.0, -0.7], 1.2, glass), Sphere.make([0.0, 0.0, 0.7], 1.2, glass),
                Cylinder.make([0.0, -1.5, 0.0], [0.0, 1.5, 0.0], 0.25, material=mirror)),
               ("back", "front", "pin"), parse_tree("difference(intersection(back, front), pin)"))
    sc = replace(scene(CAM, lens), environment=Environment(studio(256, 128)))
    compare_colour(renderer, sc, min_fraction=0.8)


@pytest.mark.parametrize("name", ["csg_classic", "paper_fig6a", "paper_fig6b"])
def test_example_csg_scenes_match_twin(renderer, name):
    sc = load_scene(scene_dir() / f"{name}.toml")
    small = sc.with_camera(sc.camera.with_resolution(96, round(96 / sc.camera.aspect)))
    check_csg(renderer, small, color_tol=3.0 / 255.0)
