"""Cylinder sets (gpuobjects/primitives/cylinders.py, gpuobjects/gl/cylinder_pass.py): each
instance against the float64 twin per pixel, per-half colours switching at the middle, the
scene keys and their errors. (The catalogue's layers also run the set: test_render_primitives,
test_stress, test_precision.)"""

from __future__ import annotations

import numpy as np
import pytest

from support.frames import EdgeBand, check_against_twin, interior
from support.scenes import CAMERA, Camera, error_of, plane_mesh, scene
from gpuobjects import CylinderSet, load_scene, render_reference
from gpuobjects.compare.stress_checks import surface_ids
from gpuobjects.lighting import Light, Material

MATTE = Material("matte", (0.8, 0.8, 0.8), 0.0, 1.0)


def sticks(n=150, seed=4, capped=True, colors=None):
    """Random sticks in a ball, some crossing: bonds of a tangle."""
    rng = np.random.default_rng(seed)
    starts = rng.uniform(-0.8, 0.8, (n, 3))
    d = rng.normal(size=(n, 3))
    ends = starts + 0.45 * d / np.linalg.norm(d, axis=1, keepdims=True)
    return CylinderSet(starts, ends, rng.uniform(0.03, 0.08, n), capped, MATTE, "sticks", colors)


CASES = {
    "perspective": Camera(eye=[0.4, 0.3, 3.2], target=[0, 0, 0], fov_y=40, near=0.1, far=10, resolution=(80, 64)),
    "orthographic": Camera(eye=[0.4, 0.3, 3.2], target=[0, 0, 0], projection="orthographic", view_height=2.2,
                           near=0.1, far=10, resolution=(80, 64)),
}


@pytest.mark.parametrize("capped", [True, False], ids=["capped", "open"])
@pytest.mark.parametrize("case", list(CASES))
def test_cylinder_sets_match_the_twin_with_a_mesh_through_them(renderer, case, capped):
    rng = np.random.default_rng(7)
    colors = rng.uniform(0.05, 1.0, (150, 2, 3))
    sc = scene(CASES[case], sticks(capped=capped, colors=colors), plane_mesh(1.2, 0.02))
    frame = renderer.render(sc, normals=True)
    ref = render_reference(sc)
    band = EdgeBand(sc, raster_eps_px=1.0 / 256)
    assert band.off(frame.object_id != ref.object_id).sum() == 0
    # depth and colour off every edge between cylinders, and off the per-half colour switch
    keep = interior(surface_ids(sc, ref), 1) & (ref.object_id == 1)
    obj = sc.objects[0]
    cos = sc.camera.world_rays()[1].reshape(-1, 3) @ sc.camera.forward
    origins, dirs = (a.reshape(-1, 3) for a in sc.camera.world_rays())
    t, _, index = obj.first_hit_index(origins, dirs, sc.camera.near / cos, sc.camera.far / cos)
    hit = index >= 0
    p = origins[hit] + t[hit, None] * dirs[hit]
    along = np.full(len(t), np.inf)
    along[hit] = np.abs(np.einsum("rk,rk->r", p - obj.mids[index[hit]], obj.ends[index[hit]] - obj.starts[index[hit]]))
    keep &= (along > 1e-3).reshape(keep.shape)
    assert keep.sum() > 200
    rel = np.abs(frame.depth[keep] - ref.depth[keep]) / ref.depth[keep]
    assert rel.max() <= 1e-5, rel.max()
    assert np.abs(frame.color[keep, :3] - ref.color[keep, :3]).max() <= 2.0 / 255


def test_a_single_set_of_one_matches_the_single_cylinder(renderer):
    """One instance of the set and the single-cylinder primitive draw the same pixels."""
    from gpuobjects.primitives import Cylinder

    cam = CASES["perspective"]
    one = Cylinder.make([-0.6, -0.3, 0.1], [0.5, 0.4, -0.2], 0.25, True, MATTE)
    a = check_against_twin(renderer, scene(cam, CylinderSet([one.start], [one.end], 0.25, True, MATTE)))[0]
    b = renderer.render(scene(cam, one))
    assert np.sum(a.object_id != b.object_id) <= 4
    same = interior(b.object_id, 1) & (b.object_id > 0)
    assert np.abs(a.depth[same] - b.depth[same]).max() <= 1e-5 * a.depth[same].max()


@pytest.mark.parametrize("projection", ["orthographic", "perspective"])
def test_per_half_colours_switch_at_the_bonds_middle(renderer, projection):
    """A bond along x seen from +z under ambient light only: every pixel whose ray meets it left
    of its middle (x < 0, the start's half) has the start's colour, right of it the end's."""
    red, blue = np.array([1.0, 0.05, 0.05]), np.array([0.05, 0.1, 1.0])
    bond = CylinderSet([[-1.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]], 0.3, True, MATTE, "bond", [[red, blue]])
    cam = Camera(eye=[0.0, 0.0, 5.0], target=[0.0, 0.0, 0.0], projection=projection, view_height=1.0, fov_y=12.0,
                 near=0.1, far=20.0, resolution=(61, 12))           # odd width: no pixel centre on x = 0
    f = renderer.render(scene(cam, bond, lights=(Light("ambient", intensity=1.0),)))
    want = bond.albedo[0]
    origins, dirs = cam.world_rays()
    row = 6
    for j in range(61):
        if f.object_id[row, j] == 0:
            continue
        t = -origins[row, j, 2] / dirs[row, j, 2]               # the front of the bond lies near z = 0.3
        x = origins[row, j, 0] + t * dirs[row, j, 0]
        if abs(x) < 0.02:
            continue
        np.testing.assert_allclose(f.color[row, j, :3], want[0] if x < 0 else want[1], atol=1.5 / 255,
                                   err_msg=f"column {j}, x = {x:.3f}")
    cols = np.flatnonzero(f.object_id[row] > 0)
    assert len(cols) > 20 and np.allclose(f.color[row, cols[0], :3], want[0], atol=1.5 / 255) \
        and np.allclose(f.color[row, cols[-1], :3], want[1], atol=1.5 / 255)


def _cylinders(extra):
    return CAMERA + f"""
[[object]]
type = "cylinders"
{extra}
"""


def test_scene_keys_and_files(tmp_path):
    from gpuobjects.scene import parse_scene

    sc = parse_scene(_cylinders('starts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]\nends = [[0.0, 1.0, 0.0], [1.0, 1.0, 0.0]]\n'
                                'radius = [0.1, 0.2]\ncapped = false\n'
                                'colors = [[[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], [[0.0, 1.0, 0.0], [0.0, 1.0, 0.0]]]'))
    obj = sc.objects[0]
    assert isinstance(obj, CylinderSet) and not obj.capped and obj.per_half and obj.radii.tolist() == [0.1, 0.2]
    data = np.array([[0, 0, 0, 1, 0, 0, 0.1], [0, 1, 0, 1, 1, 0, 0.2], [0, 2, 0, 1, 2, 0, 0.3]], dtype=np.float64)
    np.save(tmp_path / "c.npy", data)
    path = tmp_path / "s.toml"
    path.write_text(_cylinders('file = "c.npy"\ncolors = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]'))
    obj = load_scene(path).objects[0]
    assert len(obj) == 3 and obj.radii.tolist() == [0.1, 0.2, 0.3] and not obj.per_half


@pytest.mark.parametrize("extra, key, words", [
    ('starts = [[0.0, 0.0, 0.0]]\nends = [[0.0, 1.0, 0.0], [1.0, 1.0, 0.0]]\nradius = 0.1', "ends", "as many"),
    ('starts = [[0.0, 0.0, 0.0]]\nends = [[0.0, 0.0, 0.0]]\nradius = 0.1', "ends", "zero length"),
    ('starts = [[0.0, 0.0, 0.0]]\nends = [[0.0, 1.0, 0.0]]', "radius", "required"),
    ('starts = [[0.0, 0.0, 0.0]]\nends = [[0.0, 1.0, 0.0]]\nradius = 0.1\ncolors = [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]',
     "colors", "1 colours"),
    ('starts = [[0.0, 0.0, 0.0]]\nends = [[0.0, 1.0, 0.0]]\nradius = 0.1\nvalues = [1.0]\nvalue_range = [1.0, 0.0]',
     "value_range", "lo < hi"),
])
def test_bad_keys_name_file_object_and_key(extra, key, words):
    err = error_of(_cylinders(extra))
    assert err.exit_status == 2 and err.file == "bad.toml" and err.where == "object[0] (cylinders)"
    assert err.key == key and words in err.message, err


def test_a_bad_file_is_named(tmp_path):
    np.save(tmp_path / "c.npy", np.zeros((3, 5)))
    err = error_of(_cylinders('file = "c.npy"\nradius = 0.1'), tmp_path)
    assert err.key == "file" and "(N, 6) or (N, 7)" in err.message and "c.npy" in err.message


def test_the_bounds_cover_every_hit_and_stay_tight_with_colours(renderer):
    """Each member's bound (drawn alone, BOUND_ONLY, colours given) covers at least the pixels
    the set covers, and at most 2.5 fragments a covered pixel per member for a set of one."""
    from gpuobjects import EllipsoidSet, SphereSet

    cam = CASES["perspective"]
    rng = np.random.default_rng(3)
    for obj in (CylinderSet([[-0.6, -0.3, 0.1]], [[0.5, 0.4, -0.2]], 0.25, True, MATTE, "", [[[1, 0, 0], [0, 0, 1]]]),
                EllipsoidSet([[0.1, 0.0, 0.0]], [0.7, 0.4, 0.2], [[0.3, 0.2, 0.1, 0.9]], MATTE, "", [[0.2, 0.9, 0.1]]),
                SphereSet(rng.uniform(-0.5, 0.5, (5, 3)), 0.3, MATTE, "", rng.uniform(0, 1, (5, 3)))):
        sc = scene(cam, obj)
        covered = int(renderer.render(sc).coverage.sum())
        fragments = renderer.bound_fragments(sc)[1]
        assert covered > 300 and covered <= fragments <= 2.5 * covered * (len(obj) if obj.TYPE == "spheres" else 1), \
            (obj.TYPE, covered, fragments)
