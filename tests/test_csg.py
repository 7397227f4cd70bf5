"""Layer 1: CSG without GL: the tree syntax and its errors, and the float64
twin's evaluation against point membership (hypothesis)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpuobjects import InputError, parse_scene
from gpuobjects.primitives import Box, Csg, Cylinder, Sphere
from gpuobjects.primitives.csg import MAX_LEAVES, MAX_MASK_NODES
from gpuobjects.primitives.csg_tree import Node, compile_tree, evaluate, evaluate_masks, mask_program, parse_tree

CAMERA = """
[camera]
eye = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]
resolution = [32, 24]
"""


def csg_text(tree, shapes, extra=""):
    out = CAMERA + f'[[object]]\ntype = "csg"\n{tree}\n{extra}'
    for name, body in shapes.items():
        out += f"\n[object.shapes.{name}]\n{body}\n"
    return out


BALL = 'type = "sphere"\ncenter = [0, 0, 0]\nradius = 1.0'
CUBE = 'type = "box"\ncenter = [0, 0, 0]\nhalf_extents = [0.8, 0.8, 0.8]'
ROD = 'type = "cylinder"\nstart = [-2, 0, 0]\nend = [2, 0, 0]\nradius = 0.3'


def test_tree_syntax_nests_and_folds_left():
    tree = parse_tree(" difference( intersection(a, b), union(c, d, e) ) ")
    assert str(tree) == "difference(intersection(a, b), union(c, d, e))"
    codes = compile_tree(tree, {n: i for i, n in enumerate("abcde")})
    assert codes == (0, 1, 33, 2, 3, 32, 4, 32, 34)
    state = np.array([0b00011, 0b00111, 0b00001], dtype=np.uint64)
    assert evaluate(codes, state).tolist() == [True, False, False]


def test_mask_program_of_the_classic_and_of_a_flat_union():
    tree = parse_tree("difference(intersection(a, b), union(c, d, e))")
    program = mask_program(tree, {n: i for i, n in enumerate("abcde")})
    assert [(m.every, m.leaves_pos, m.nodes_pos, m.leaves_neg, m.nodes_neg) for m in program] == [
        (True, 0b00011, 0, 0, 0), (False, 0b11100, 0, 0, 0), (False, 0, 0b01, 0, 0b10)]
    frame = parse_tree(f"difference(union({', '.join(f'e{i}' for i in range(20))}), hollow)")
    names = [f"e{i}" for i in range(20)] + ["hollow"]
    assert len(mask_program(frame, {n: i for i, n in enumerate(names)})) == 2      # 41 postfix codes
    lone = mask_program(Node("b"), {"a": 0, "b": 1})
    assert evaluate_masks(lone, np.array([0, 1, 2, 3], dtype=np.uint64)).tolist() == [False, False, True, True]


_LEAF_NAMES = "abcdefgh"
_trees = st.recursive(
    st.sampled_from(_LEAF_NAMES).map(Node),
    lambda kids: st.tuples(st.sampled_from(["union", "intersection", "difference"]),
                           st.lists(kids, min_size=2, max_size=4)).map(lambda t: Node(t[0], tuple(t[1]))),
    max_leaves=24)


@settings(max_examples=300, deadline=None)
@given(_trees, st.lists(st.integers(0, 2 ** len(_LEAF_NAMES) - 1), min_size=1, max_size=16))
def test_mask_program_equals_the_postfix_program(tree, states):
    """Any tree (leaves named more than once included): the shader's two
    evaluations agree on every leaf state."""
    index = {n: i for i, n in enumerate(_LEAF_NAMES)}
    program = mask_program(tree, index)
    state = np.array(states, dtype=np.uint64)
    expected = evaluate(compile_tree(tree, index), state)
    assert np.array_equal(evaluate_masks(program, state), expected)


def test_trees_beyond_the_mask_limit_use_the_postfix_program():
    names = ["a", "b"]
    node = Node("a")
    for i in range(MAX_MASK_NODES + 1):
        node = Node("difference" if i % 2 else "union", (node, Node(names[i % 2])))
    csg = Csg((Sphere((0, 0, 0), 1.0), Sphere((0.5, 0, 0), 1.0)), ("a", "b"), node)
    assert csg.masks is None and "CSG_MASKS" not in csg.shader_defines()
    small = Csg((Sphere((0, 0, 0), 1.0), Sphere((0.5, 0, 0), 1.0)), ("a", "b"), Node("union", (Node("a"), Node("b"))))
    assert small.shader_defines()["CSG_MASKS"] == 1


@pytest.mark.parametrize("text, words", [
    ("union(a)", "at least two operands"),
    ("union(a, b", "expected ',' or ')'"),
    ("unite(a, b)", "unknown operation 'unite'"),
    ("union", "needs arguments"),
    ("a b", "unexpected 'b'"),
    ("union(a, , b)", "expected a shape name"),
    ("union(a; b)", "unexpected ';"),
    ("", "expected a shape name"),
])
def test_malformed_trees_say_where(text, words):
    with pytest.raises(InputError) as info:
        parse_tree(text)
    assert info.value.key == "tree" and words in info.value.message, info.value.message


@pytest.mark.parametrize("tree, shapes, key, words", [
    ('tree = "union(ball, cube)"', {"ball": BALL}, "tree", "not defined: cube"),
    ('tree = "union(ball, cube)"', {"ball": BALL, "cube": CUBE, "rod": ROD}, "shapes", "not used in the tree: rod"),
    ('tree = "union(ball, rod)"', {"ball": BALL, "rod": ROD + "\ncapped = false"}, "shapes", "open cylinder"),
    ('tree = "union(ball, disk)"', {"ball": BALL, "disk": 'type = "circle"\ncenter = [0, 0, 0]\nradius = 1.0\n'
                                                           'normal = [0, 0, 1]'}, "type", "must be one of"),
    ('tree = "union(ball, cube)"', {"ball": BALL, "cube": CUBE + "\nhalf_extents = [1, 1, 1]"}, None, "Cannot"),
    ('tree = "union(ball, cube)"\npositive = ["ball"]', {"ball": BALL, "cube": CUBE}, "tree", "not both"),
    ("", {"ball": BALL}, "tree", "required"),
])
def test_bad_csg_objects_name_object_and_key(tree, shapes, key, words):
    with pytest.raises(Exception) as info:
        parse_scene(csg_text(tree, shapes), "bad.toml")
    if key is None:                         # a TOML error (a key given twice)
        assert words in str(info.value)
        return
    err = info.value
    assert isinstance(err, InputError) and err.file == "bad.toml", err
    assert err.where.startswith("object[0] (csg)") and err.key == key and words in err.message, str(err)


def test_leaf_errors_name_the_shape():
    with pytest.raises(InputError) as info:
        parse_scene(csg_text('tree = "union(ball, cube)"', {"ball": BALL.replace("1.0", "-1.0"), "cube": CUBE}),
                    "bad.toml")
    assert info.value.where == "object[0] (csg) shape 'ball' (sphere)" and info.value.key == "radius"


def test_a_leaf_whose_mesh_collapses_is_refused_by_the_mesh_path_naming_it(tmp_path):
    """A ball 9.2e18 from the origin is drawn (ray cast), but its mesh collapses there (float64's
    spacing is 2048): manifold3d's booleans refused it with a traceback (found by the fuzzer)."""
    far = BALL.replace("center = [0, 0, 0]", "center = [0, 0, 9.2e18]").replace("1.0", "0.3")
    sc = parse_scene(csg_text('tree = "union(ball, cube)"', {"ball": far, "cube": CUBE}), "bad.toml")
    with pytest.raises(InputError) as info:
        sc.objects[0].tessellate(16)
    assert info.value.key == "shapes" and "shape 'ball' (sphere)" in info.value.message
    assert "9.2e+18 from the origin" in info.value.message and "not a closed volume" in info.value.message
    sc = parse_scene(csg_text('tree = "union(ball, cube)"', {"ball": BALL, "cube": CUBE}))
    assert sc.objects[0].tessellate(16).is_volume

    from gpuobjects.usd.write import export_scene

    sc = parse_scene(csg_text('tree = "union(ball, cube)"', {"ball": far, "cube": CUBE}), tmp_path / "bad.toml")
    with pytest.raises(InputError) as info:
        export_scene(sc, tmp_path / "bad.usda")
    assert info.value.where == "object[0] (csg)" and str(tmp_path / "bad.toml") == info.value.file
    assert not (tmp_path / "bad.usda").exists()


def test_shapes_that_no_longer_meet_give_an_empty_mesh_and_export_leaves_it_out(tmp_path):
    """An intersection of a ball and a cube moved apart is an empty solid: ray casting draws
    nothing, and the mesh path handed manifold3d an empty part ('Not all meshes are volumes', a
    traceback from export; found by the fuzzer). Its levels are empty meshes, exact (error 0),
    and export writes nothing for it, saying so."""
    from gpuobjects.primitives.meshing import geometric_error
    from gpuobjects.usd.write import export_scene

    apart = CUBE.replace("center = [0, 0, 0]", "center = [7, 0, 0]")
    text = csg_text('tree = "difference(intersection(cube, ball), rod)"', {"cube": apart, "ball": BALL, "rod": ROD})
    sc = parse_scene(text, tmp_path / "s.toml")
    mesh = sc.objects[0].tessellate(16)
    assert len(mesh.faces) == 0 and geometric_error(sc.objects[0], mesh) == (0.0, 0.0)
    notes = export_scene(sc, tmp_path / "s.usda")
    assert len(notes) == 1 and "its solid is empty" in notes[0], notes
    from pxr import Usd
    stage = Usd.Stage.Open(str(tmp_path / "s.usda"))
    assert not [p for p in stage.Traverse() if p.GetTypeName() == "Mesh"]
    met = csg_text('tree = "difference(union(cube, ball), rod)"', {"cube": apart, "ball": BALL, "rod": ROD})
    kept = parse_scene(met).objects[0].tessellate(16)       # a union keeps both, apart or not
    assert kept.is_volume and kept.bounds[1][0] == pytest.approx(7.8)


def test_leaf_limit_is_checked_before_work():
    shapes = {f"s{i}": f'type = "sphere"\ncenter = [{i}, 0, 0]\nradius = 0.6' for i in range(MAX_LEAVES + 1)}
    tree = f'tree = "union({", ".join(shapes)})"'
    with pytest.raises(InputError) as info:
        parse_scene(csg_text(tree, shapes), "bad.toml")
    assert info.value.key == "shapes" and f"at most {MAX_LEAVES}" in info.value.message
    assert f"has {MAX_LEAVES + 1}" in info.value.message
    del shapes[f"s{MAX_LEAVES}"]
    sc = parse_scene(csg_text(f'tree = "union({", ".join(shapes)})"', shapes))
    assert len(sc.objects[0].leaves) == MAX_LEAVES


def test_flat_form_is_the_difference_of_unions():
    sc = parse_scene(csg_text('positive = ["ball", "cube"]\nnegative = ["rod"]',
                              {"ball": BALL, "cube": CUBE, "rod": ROD}))
    csg = sc.objects[0]
    assert csg.flat and str(csg.tree) == "difference(union(ball, cube), rod)"
    assert csg.shader_defines()["CSG_FLAT"] is None


def test_leaves_take_the_objects_material_unless_they_name_one():
    text = csg_text('tree = "union(ball, cube)"\nmaterial = "red"', {"ball": BALL, "cube": CUBE + '\nmaterial = "blue"'})
    text = text.replace("[[object]]", '[[material]]\nname = "red"\ncolor = [1, 0, 0]\n[[material]]\nname = "blue"\n'
                                      'color = [0, 0, 1]\n\n[[object]]', 1)
    csg = parse_scene(text).objects[0]
    by_name = dict(zip(csg.names, csg.leaves))
    assert by_name["ball"].material.name == "red" and by_name["cube"].material.name == "blue"


def test_bounding_box_follows_the_tree():
    ball = Sphere.make([0.0, 0.0, 0.0], 1.0)
    rod = Cylinder.make([-3.0, 0.0, 0.0], [3.0, 0.0, 0.0], 0.5)
    box = Box([2.0, 0.0, 0.0], [0.5, 0.5, 0.5])
    both = Csg((ball, rod), ("ball", "rod"), parse_tree("intersection(ball, rod)"))
    assert np.allclose(both.box[0], [-1.0, -0.5, -0.5]) and np.allclose(both.box[1], [1.0, 0.5, 0.5])
    cut = Csg((rod, ball), ("rod", "ball"), parse_tree("difference(rod, ball)"))
    assert np.allclose(cut.box[0], [-3.0, -0.5, -0.5])
    apart = Csg((ball, box), ("ball", "box"), parse_tree("intersection(ball, box)"))
    assert apart.empty


# -- the twin against membership ------------------------------------------------
LEAF_MAKERS = [
    lambda r: Sphere.make(r.uniform(-0.6, 0.6, 3), r.uniform(0.4, 1.0)),
    lambda r: Box(r.uniform(-0.6, 0.6, 3), r.uniform(0.3, 0.9, 3), [*r.normal(size=3), r.uniform(0, 180)]),
    lambda r: Cylinder.make(r.uniform(-1.2, 1.2, 3), r.uniform(-1.2, 1.2, 3) + [0, 0.01, 0], r.uniform(0.2, 0.6)),
]


def random_tree(rng, names, depth=0):
    if depth > 2 or len(names) == 1:
        return Node(names[0]) if len(names) == 1 else Node("union", tuple(Node(n) for n in names))
    split = int(rng.integers(1, len(names)))
    op = ("union", "intersection", "difference")[int(rng.integers(3))]
    return Node(op, (random_tree(rng, names[:split], depth + 1), random_tree(rng, names[split:], depth + 1)))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2 ** 32 - 1), st.integers(2, 6))
def test_walk_alternates_membership_and_normals_face_the_right_way(seed, n_leaves):
    """Between consecutive boundary crossings the solid's membership is
    constant and flips at each; it is outside before the first and after the
    last; the outward normal faces against the ray where it enters."""
    rng = np.random.default_rng(seed)
    leaves = tuple(LEAF_MAKERS[int(rng.integers(3))](rng) for _ in range(n_leaves))
    names = tuple(f"l{i}" for i in range(n_leaves))
    csg = Csg(leaves, names, random_tree(rng, list(names)))
    d = rng.normal(size=(300, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = -4.0 * d + rng.uniform(-0.8, 0.8, (300, 3))
    t, n = csg.hits(o, d)
    for i in range(len(o)):
        ti = t[i][np.isfinite(t[i])]
        if len(ti) == 0:
            continue
        gaps = np.diff(ti)
        keep = np.concatenate([[True], gaps > 1e-6])          # skip pinched, near-touching pairs
        ti = ti[keep]
        ni = n[i][np.isfinite(t[i])][keep]
        probes = np.concatenate([[ti[0] - 1e-3], 0.5 * (ti[1:] + ti[:-1]), [ti[-1] + 1e-3]])
        inside = csg.contains(o[i] + probes[:, None] * d[i])
        assert not inside[0] and not inside[-1]
        assert np.all(inside[1:] != inside[:-1]), (seed, i, ti, inside)
        entering = inside[1:]
        facing = ni @ d[i] < 0.0
        assert np.all(facing == entering)
        assert np.allclose(np.linalg.norm(ni, axis=1), 1.0)


def test_coplanar_faces_change_the_state_once():
    """A box minus a box sharing its top face: a ray down through the shared
    face meets both at the same t and sees no surface there."""
    a = Box([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])
    b = Box([0.5, 0.0, 0.0], [0.5, 1.0, 1.0])
    csg = Csg((a, b), ("a", "b"), parse_tree("difference(a, b)"))
    o = np.array([[0.5, 3.0, 0.2], [-0.5, 3.0, 0.2]])
    d = np.array([[0.0, -1.0, 0.0], [0.0, -1.0, 0.0]])
    t, leaf_n, leaf = csg.first_hit_leaf(o, d, np.zeros(2), np.full(2, 10.0))
    assert not np.isfinite(t[0])
    assert t[1] == pytest.approx(2.0) and np.allclose(leaf_n[1], [0.0, 1.0, 0.0])
