"""Mesh levels built when first asked for (:class:`~gpuobjects.primitives.base.MeshLevels`): each level
is what building it directly gives, bit for bit, in the order an eager sort gave, and a caller that
asks for the coarse levels builds none of the fine ones."""

from __future__ import annotations

import pickle
import re
from types import SimpleNamespace

import numpy as np
import pytest
import trimesh

from gpuobjects import load_scene
from gpuobjects.primitives import KINDS, Sphere, conic as conic_module, meshing
from gpuobjects.primitives.base import MeshLevel, MeshLevels
from gpuobjects.primitives.conic import conic_mesh
from gpuobjects.primitives.meshing import affine, disk, pick_levels
from gpuobjects.primitives.quadric_mesh import marching_quadric, refined_quadric
from gpuobjects.resources import scene_dir

MESHED = [kind for kind in KINDS if kind.MESH_LEVELS]
EXAMPLES = [(kind, variant, False) for kind in MESHED for variant in kind.EXAMPLES] + \
    [(kind, kind.EXAMPLES[0], True) for kind in MESHED if kind.DEGENERATE]


def direct(obj, name: str, base) -> trimesh.Trimesh:
    """The level called ``name`` built as the kinds built their levels before they were lazy, from its
    name alone (``base``: the flat kinds' level 0, whose subdivisions are taken here)."""
    n = [int(x) for x in re.findall(r"\d+", name)]
    kind = obj.TYPE
    if name.startswith("icosphere"):
        if kind == "superquadric":
            return obj._mesh(n[0])
        center, axes = obj.ellipsoid if kind == "quadric" else (obj.center, obj.radius * np.eye(3))
        return trimesh.creation.icosphere(n[0], 1.0).apply_transform(affine(axes, center))
    if name.startswith("subdiv"):
        v, f = base.vertices, base.faces
        for _ in range(n[0]):
            v, f = trimesh.remesh.subdivide(v, f)
        return trimesh.Trimesh(v, f, process=False) if n[0] else base
    if kind == "conic":                         # "grid N", "grid 512 x K on the curve"
        return conic_mesh(obj, *n)
    if kind == "quadric":
        return refined_quadric(obj, 256, 1) if name.endswith("subdivided") else marching_quadric(obj, n[0])
    if kind == "implicit":
        return obj.marching(n[0])
    if kind == "torus":
        return obj._mesh(*n)
    if kind == "circle":
        return disk(obj.center, obj.radius, obj.normal, n[0])
    return obj.tessellate(n[0])                 # the axial kinds' and the capsule's sections, CSG's segments


def same(a, b) -> bool:
    """The same vertices and faces, bit for bit."""
    pairs = ((np.asarray(a.vertices), np.asarray(b.vertices)), (np.asarray(a.faces), np.asarray(b.faces)))
    return all(x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes() for x, y in pairs)


@pytest.mark.parametrize("kind, variant, degenerate", EXAMPLES,
                         ids=[f"{k.TYPE}-{v or 'default'}{'-degenerate' if d else ''}" for k, v, d in EXAMPLES])
def test_each_level_is_the_one_built_directly(kind, variant, degenerate):
    obj = kind.example(variant, degenerate=degenerate)
    levels = obj.mesh_levels()
    assert isinstance(levels, MeshLevels) and len(levels) >= 6
    pickle.loads(pickle.dumps(levels))          # builders a worker can be sent (no lambdas)
    got = {i: levels[i] for i in (3, 0, 2, 1)}  # out of order: level 3 first
    assert all(a is b for (_, a), (_, b) in zip(levels[:4], (got[i] for i in range(4))))    # kept, not rebuilt
    tris = [len(got[i][1].faces) for i in range(4)]
    assert tris == sorted(tris), tris
    for name, mesh in levels[:4]:
        assert same(mesh, direct(obj, name, got[0][1])), name


@pytest.mark.slow
@pytest.mark.parametrize("scene", ["zoom_ellipse.toml"])
def test_a_conic_s_levels_are_its_eagerly_sorted_levels(scene):
    c = load_scene(scene_dir() / scene).objects[0]
    eager = sorted([(f"grid {n}", conic_mesh(c, n)) for n in (8, 32, 128, 512, 2048, 8192)]
                   + [(f"grid 512 x {k} on the curve", conic_mesh(c, 512, k)) for k in (16, 64, 256)],
                   key=lambda level: len(level[1].faces))
    lazy = list(c.mesh_levels())
    assert [name for name, _ in lazy] == [name for name, _ in eager]
    assert all(same(a, b) for (_, a), (_, b) in zip(lazy, eager))


def fake(faces: int):
    return SimpleNamespace(faces=np.zeros((faces, 3), dtype=np.int64))


def test_merged_families_fall_as_a_stable_sort_of_their_concatenation():
    rng = np.random.default_rng(5)
    for _ in range(200):
        families = [np.sort(rng.integers(1, 40, rng.integers(0, 6))) for _ in range(rng.integers(1, 4))]
        built = []

        def level(f, j, count, declared):
            def build():
                built.append((f, j))
                return fake(int(count))
            return MeshLevel(f"{f}.{j}", build, (lambda: int(count)) if declared else None)

        levels = MeshLevels.merged(*[[level(f, j, c, rng.random() < 0.5) for j, c in enumerate(fam)]
                                     for f, fam in enumerate(families)])
        eager = sorted([(f"{f}.{j}", c) for f, fam in enumerate(families) for j, c in enumerate(fam)],
                       key=lambda lv: lv[1])
        assert len(levels) == len(eager)
        order = rng.permutation(len(eager))
        for i in order:                         # in any order of asking
            name, mesh = levels[int(i)]
            assert (name, len(mesh.faces)) == eager[i]
        assert len(built) == len(set(built)) == len(eager)      # each built once
        if eager:
            assert levels[-1][0] == eager[-1][0]


def test_picking_by_budget_is_the_eager_nearest_and_builds_no_further():
    """pick_levels against the rule on the whole list, on counts with ties: the same levels, and
    none built past the first of at least the largest budget's triangles."""
    rng = np.random.default_rng(7)
    for _ in range(300):
        counts = np.sort(rng.integers(1, 3000, rng.integers(1, 9)))
        budgets = tuple(int(b) for b in rng.integers(1, 4000, rng.integers(1, 4)))
        built = []

        def build(i):
            built.append(i)
            return fake(int(counts[i]))

        obj = SimpleNamespace(mesh_levels=lambda: MeshLevels((f"level {i}", lambda i=i: build(i))
                                                             for i in range(len(counts))))
        whole = [(f"level {i}", fake(int(c))) for i, c in enumerate(counts)]
        eager = {}
        for b in budgets:
            name, mesh = min(whole, key=lambda lv: abs(np.log(len(lv[1].faces) / b)))
            eager.setdefault(name, len(mesh.faces))
        picked = pick_levels(obj, budgets)
        assert [(name, len(mesh.faces)) for name, mesh in picked] == list(eager.items())
        enough = [i for i, c in enumerate(counts) if c >= max(budgets)]
        assert max(built) == (enough[0] if enough else len(counts) - 1)


def test_a_small_budget_leaves_the_zoom_ellipse_s_fine_levels_unbuilt(monkeypatch):
    calls = []

    def counting(c, n, refine=1):
        calls.append((n, refine))
        return conic_mesh(c, n, refine)

    monkeypatch.setattr(conic_module, "conic_mesh", counting)
    ellipse = load_scene(scene_dir() / "zoom_ellipse.toml").objects[0]
    assert [name for name, _ in pick_levels(ellipse, (100,))] == ["grid 32"]
    # grid 32 has 120 triangles; the 512 grid is built for the refined levels' counts (k times its
    # own), which place them after it; nothing else is built
    assert sorted(calls) == [(8, 1), (32, 1), (512, 1)], calls


def test_a_triangle_cap_leaves_the_sphere_s_big_levels_unbuilt(monkeypatch):
    made = []
    for name in ("_icosphere", "_uv_sphere"):
        real = getattr(meshing, name)
        monkeypatch.setattr(meshing, name, lambda n, m, real=real, name=name: made.append((name, n)) or real(n, m))
    ball = Sphere.make([0.0, 0.0, 0.0], 1.0)
    levels, uv = ball.mesh_levels(), ball.mesh_families()["uv sphere"]
    assert [name for name, _ in levels.up_to(6000)] == [f"icosphere {s}" for s in range(5)]
    assert [name for name, _ in uv.up_to(6000)] == ["uv 4x8", "uv 8x16", "uv 16x32"]
    # each family up to its first level over the cap (to know it is over: icosphere 5, uv 32 x 64), none beyond
    assert made == [("_icosphere", s) for s in range(6)] + [("_uv_sphere", n) for n in (4, 8, 16, 32)], made
    levels.up_to(6000), levels[3]
    assert len(made) == 10                      # kept by the sequence: asked again, nothing is rebuilt


def test_compare_s_triangle_cap_leaves_the_big_levels_unbuilt(monkeypatch):
    """compare's levels (``levels_of``) under ``--max-triangles``: the same levels as every level
    filtered by the cap, and none built past each family's first over it. It used to build every
    level and filter after: the gallery's hyperbola built its 1,024,000-triangle level under a cap
    of 20,000."""
    from gpuobjects.compare.levels import levels_of

    made = []
    for name in ("_icosphere", "_uv_sphere"):
        real = getattr(meshing, name)
        monkeypatch.setattr(meshing, name, lambda n, m, real=real, name=name: made.append((name, n)) or real(n, m))
    ball = Sphere.make([0.0, 0.0, 0.0], 1.0)
    capped = levels_of(ball, decimation=False, max_triangles=6000)
    assert [(family, name) for family, name, _ in capped] == \
        [("subdivision", f"icosphere {s}") for s in range(5)] + [("uv sphere", n) for n in ("uv 4x8", "uv 8x16", "uv 16x32")]
    assert all(len(mesh.faces) <= 6000 for _, _, mesh in capped)
    assert made == [("_icosphere", s) for s in range(6)] + [("_uv_sphere", n) for n in (4, 8, 16, 32)], made
    every = [(f, n) for f, n, mesh in levels_of(ball, decimation=False) if len(mesh.faces) <= 6000]
    assert every == [(f, n) for f, n, _ in capped]


def _gallery(name):
    return next(o for o in load_scene(scene_dir() / "compare_gallery.toml").objects if o.name == name)


def test_decimation_gives_each_mesh_it_reaches_once():
    """fast-simplification stops short of small targets: the gallery's superquadric's 327,680
    triangles reach 1,462 for 20, 80, 320 and 1,280 alike. That mesh is one decimated level, not
    four rows of compare, and each level is the densest one decimated (fewer triangles)."""
    from gpuobjects.compare.levels import levels_of

    obj = _gallery("superquadric")
    levels = levels_of(obj, max_triangles=400_000)
    decimated = [(n, m) for family, n, m in levels if family == "decimation"]
    counts = [len(m.faces) for _, m in decimated]
    densest = max(len(m.faces) for family, _, m in levels if family == "subdivision")
    assert densest == 327_680 and len(counts) == len(set(counts)) and counts == sorted(counts)
    assert all(n == f"decimated to {c}" and c < densest for (n, _), c in zip(decimated, counts))
    assert counts[0] > 1_280                    # the floor the targets below it all met


@pytest.mark.parametrize("mirror", [False, True])
def test_marching_cubes_levels_face_outwards_along_the_gradient(mirror):
    """Every face of the implicit kind's marching-cubes levels is wound with its normal up the
    field's gradient (outwards), at every grid of the gallery's metaballs, and under a mirroring
    transform; and each level is one closed body. At 256^3 marching cubes gave four pairs of
    faces whose corners merged (zero area, each pair a body of its own, the mesh not
    watertight): they turned trimesh's fix_normals inside out, and are dropped now."""
    from gpuobjects.primitives import implicit_expr as ix

    obj = _gallery("metaballs")
    grids = (16, 256) if not mirror else (16, 64)
    if mirror:
        m = obj.transform.copy()
        m[:3, 0] *= -1.0
        obj = type(obj).make(obj.f, obj.bounds_box, m, obj.material, obj.name)
    for n in grids:
        mesh = obj.marching(n)
        assert mesh.is_watertight and len(mesh.split(only_watertight=False)) == 1, n
        assert (mesh.area_faces > 0.0).all() and mesh.volume > 0.0, n
        _, g = ix.dual(obj.tree, obj.local(mesh.triangles_center))
        outward = np.einsum("ij,ij->i", mesh.face_normals, obj.world_normals(g))
        flat = ~mesh.face_normals.any(axis=1)   # slivers trimesh gives no normal (8 at 256^3, 1e-9 of
        assert flat.sum() < 1e-4 * len(outward)  # the median area): part of the closed surface
        assert (outward[~flat] > 0.0).all(), (n, int((outward[~flat] <= 0.0).sum()), len(outward))


NORMAL_EXAMPLES = [(kind, variant) for kind, variant, degenerate in EXAMPLES if not degenerate]


@pytest.mark.parametrize("kind, variant", NORMAL_EXAMPLES,
                         ids=[f"{k.TYPE}-{v or 'default'}" for k, v in NORMAL_EXAMPLES])
def test_levels_are_one_shape_from_1e_9_to_1e9(kind, variant):
    """trimesh's creators and its vertex merge work in absolute tolerances (``tol.merge``, 1e-8):
    built at their own size, a cylinder, cone, capsule or torus of 1e-4 came out with no faces, a
    conic, quadric, tetrahedron or implicit surface of 1e-9 flat or empty, and a CSG object of
    1e-9 was refused; and a capped quadric's box-face vertices, which skimage places in float32,
    were told from its lateral ones at 1e-9 of the extent, so that half of them were pulled onto
    the quadric at one size and not at another. Each kind's first three levels at 1e-9 to 1e9 times the catalogue's size
    must be its levels at unit size scaled: the same names and triangles (a CSG boolean's count
    moves with manifold3d's rounding, so for CSG the measures alone), area and volume in
    proportion, the same closedness, no face of zero area."""
    ref = kind.example(variant).mesh_levels()[:3]
    for scale in (1e-9, 1e-4, 1e4, 1e9):
        got = kind.example(variant, scale=scale).mesh_levels()[:3]
        for (name, unit), (got_name, mesh) in zip(ref, got):
            where = (scale, name)
            assert got_name == name, where
            if kind.TYPE != "csg":
                assert len(mesh.faces) == len(unit.faces), where
            assert len(mesh.faces) > 0 and (mesh.area_faces > 0.0).all() == (unit.area_faces > 0.0).all(), where
            assert mesh.area / scale ** 2 == pytest.approx(unit.area, rel=1e-6), where
            assert mesh.is_watertight == unit.is_watertight, where
            if unit.is_watertight:
                assert mesh.volume / scale ** 3 == pytest.approx(unit.volume, rel=1e-6), where



def test_a_level_is_drawn_with_the_same_normals_from_1e_9_to_1e9():
    """The mesh path's normals of a level (``Mesh.from_level``: trimesh's smooth shading, split at
    30 degrees) were computed at the level's own size, where trimesh tells a face's normal, and so
    the angles between faces, in absolute tolerances: a level of 1e-9 had no normals at all. Every
    kind's first three levels, their vertices scaled by 1e-9 and 1e9, must be drawn with the
    normals of the level at its size."""
    from gpuobjects.primitives.mesh import Mesh

    for kind in MESHED:
        for variant in kind.EXAMPLES:
            for name, unit in kind.example(variant).mesh_levels()[:3]:
                ref = Mesh.from_level(unit)
                for scale in (1e-9, 1e9):
                    got = Mesh.from_level(trimesh.Trimesh(unit.vertices * scale, unit.faces, process=False))
                    where = (kind.TYPE, variant, name, scale)
                    assert got.normals.shape == ref.normals.shape, where
                    np.testing.assert_allclose(got.normals, ref.normals, atol=1e-9, err_msg=str(where))
                    np.testing.assert_allclose(got.vertices / scale, ref.vertices, rtol=1e-12, atol=1e-12)


def _corner_angles(drawn) -> np.ndarray:
    """(F, 3) degrees between each corner's drawn normal and its face's normal."""
    tri = drawn.vertices[drawn.faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    at = drawn.normals[drawn.faces]
    at = at / np.linalg.norm(at, axis=2, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.einsum("fk,fck->fc", n, at), -1.0, 1.0)))


def test_a_polytope_s_first_level_is_drawn_flat_at_every_corner():
    """trimesh's smooth shading keeps a mesh whole, its normals averaged over every crease, where
    no two faces meet at less than its angle (a tetrahedron's faces meet at 70.5 degrees): the
    tetrahedron's first level was drawn as if rounded, 65 degrees off at its silhouette. A
    corner no normal belongs to gets each face's (``smooth_shaded``, gpuobjects/primitives/mesh.py);
    the 20-face icosphere trimesh keeps whole too stays smooth, its normals the sphere's."""
    from gpuobjects.primitives import Tetrahedron
    from gpuobjects.primitives.mesh import Mesh

    name, level = Tetrahedron.example().mesh_levels()[0]
    drawn = Mesh.from_level(level)
    assert name == "subdiv 0" and len(drawn.faces) == 4 and len(drawn.vertices) == 12
    assert _corner_angles(drawn).max() < 1e-6
    ball = Mesh.from_level(trimesh.creation.icosphere(0))
    assert len(ball.vertices) == 12
    np.testing.assert_allclose(ball.normals, ball.vertices / np.linalg.norm(ball.vertices, axis=1, keepdims=True),
                               atol=1e-12)


def test_a_cone_s_apex_gets_each_face_s_normal_and_trimesh_s_right_shading_is_kept():
    """At a cone's apex every side face meets the next smoothly, so trimesh averages their normals
    into the axis, 71 degrees off each face's at the gallery's cone: it tilted the shading of
    every side face at any number of sections. Each face keeps its own normal at the apex; a
    mesh trimesh shades right (a sphere's icosphere, a capped cylinder) is drawn as before."""
    from gpuobjects.primitives import Cone, Cylinder
    from gpuobjects.primitives.mesh import Mesh

    cone = Cone.example("apex")
    for sections in (64, 1024):
        level = cone.tessellate(sections)
        drawn = Mesh.from_level(level)
        apex = np.linalg.norm(drawn.vertices - cone.end, axis=1) < 1e-12
        assert apex.sum() == sections, sections                 # one apex a side face
        assert np.all(np.isin(drawn.faces, np.nonzero(apex)[0]).sum(axis=1) <= 1)
        assert _corner_angles(drawn).max() < 45.0
        # away from the apex the side is smooth: at the rim the drawn normal is the surface's
        rim = np.isclose(np.linalg.norm(np.cross(drawn.vertices - cone.start, cone.end - cone.start), axis=1)
                         / np.linalg.norm(cone.end - cone.start), cone.start_radius, rtol=1e-9)
        axis = (cone.end - cone.start) / np.linalg.norm(cone.end - cone.start)
        side = rim & (np.abs(drawn.normals @ axis) < 0.99)             # not the base's own rim
        true = cone_normals(cone, drawn.vertices[side])
        assert np.degrees(np.arccos(np.clip(np.einsum("vk,vk->v", drawn.normals[side], true), -1, 1))).max() \
            < 360.0 / sections
    for level in (trimesh.creation.icosphere(3), Cylinder.example().tessellate(64)):
        unit = trimesh.Trimesh(level.vertices, level.faces, process=False)
        shaded = unit.smooth_shaded
        drawn = Mesh.from_level(unit)
        assert np.array_equal(drawn.vertices, shaded.vertices) and np.array_equal(drawn.faces, shaded.faces)
        assert np.array_equal(drawn.normals, shaded.vertex_normals)


def cone_normals(cone, points) -> np.ndarray:
    """The side's outward unit normals at ``points`` on it (the twin's surface)."""
    axis = (cone.end - cone.start) / np.linalg.norm(cone.end - cone.start)
    length = np.linalg.norm(cone.end - cone.start)
    q = points - cone.start
    radial = q - np.outer(q @ axis, axis)
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    slope = (cone.start_radius - cone.end_radius) / length     # the radius falls this much a unit along
    n = radial + slope * axis
    return n / np.linalg.norm(n, axis=1, keepdims=True)


@pytest.mark.gl
def test_the_cone_s_and_the_tetrahedron_s_levels_are_shaded_as_the_twin_shades_them(renderer):
    """Drawn by the mesh pass against the float64 twin, the compare sweep's normal error (a pixel
    away from silhouettes and creases): before, the gallery's cone read 56 degrees at every level
    from 64 to 65,536 sections and the tetrahedron's first level 65 degrees."""
    from gpuobjects.compare.sweep import ObjectSweep, Settings

    scene = load_scene(scene_dir() / "compare_gallery.toml")
    settings = Settings(resolution=(256, 144), zooms=(1.0,), frames=1, warmup=0, decimation=False,
                        max_triangles=3000, pyrender=False)
    errors = {}
    for name in ("cone", "tetrahedron"):
        obj = next(o for o in scene.objects if o.name == name)
        sweep = ObjectSweep(scene, obj, settings, renderer=renderer)
        for i, (_, level, _) in enumerate(sweep.levels()):
            errors[name, level] = sweep.row(renderer, 1.0, i)["normal_err_deg_max"]
    cone = [errors["cone", f"{n} sections"] for n in (64, 256, 1024)]
    assert cone[-1] < 1.0 and cone[0] > cone[1] > cone[2], cone
    assert errors["tetrahedron", "subdiv 0"] < 0.05, errors
