"""Scene files: strict validation with messages naming file, object and key (no GL)."""

from __future__ import annotations

import numpy as np
import pytest

from gpuobjects import InputError, load_scene, parse_scene
from gpuobjects.resources import scene_dir
from support.scenes import CAMERA, SPHERE, error_of, error_of_file


def test_example_scenes_load():
    for path in sorted(scene_dir().glob("*.toml")):
        sc = load_scene(path)
        assert sc.objects, path


def test_minimal_scene_and_defaults():
    sc = parse_scene(CAMERA + SPHERE)
    assert sc.camera.resolution == (64, 48) and sc.camera.fov_y == 45.0
    assert [light.type for light in sc.lights] == ["ambient", "directional"]
    assert sc.objects[0].radius == 1.0


@pytest.mark.parametrize("text, where, key, words", [
    (CAMERA + SPHERE.replace("radius = 1.0", "radius = 1.0\ncolour = [1, 0, 0]"),
     "object[0] (sphere)", "colour", "unknown key"),
    (CAMERA + SPHERE.replace("radius = 1.0", 'radius = "big"'), "object[0] (sphere)", "radius", "number"),
    (CAMERA + SPHERE.replace("radius = 1.0", "radius = nan"), "object[0] (sphere)", "radius", "finite"),
    (CAMERA + SPHERE.replace("center = [0.0, 0.0, 0.0]", "center = [0.0, inf, 0.0]"),
     "object[0] (sphere)", "center", "finite"),
    (CAMERA + SPHERE.replace("radius = 1.0", "radius = -1.0"), "object[0] (sphere)", "radius", "> 0"),
    (CAMERA + SPHERE.replace("center = [0.0, 0.0, 0.0]", "center = [0.0, 0.0]"),
     "object[0] (sphere)", "center", "3 numbers"),
    (CAMERA + SPHERE.replace('type = "sphere"', 'type = "blob"'), "object[0]", "type", "must be one of"),
    (CAMERA + SPHERE.replace("radius = 1.0", ""), "object[0] (sphere)", "radius", "required"),
    (CAMERA + SPHERE.replace("radius = 1.0", 'radius = 1.0\nmaterial = "glass"'),
     "object[0] (sphere)", "material", "unknown material"),
    (CAMERA.replace("target = [0.0, 0.0, 0.0]", "target = [0.0, 0.0, 5.0]") + SPHERE,
     "camera", "target", "same point"),
    (CAMERA + "near = 10.0\nfar = 1.0\n" + SPHERE, "camera", "far", "greater than near"),
    (CAMERA + "near = 1.0\nfar = 1.0\n" + SPHERE, "camera", "far", "greater than near"),
    (CAMERA.replace("[64, 48]", "[0, 48]") + SPHERE, "camera", "resolution", "at least 1 x 1"),
    (CAMERA.replace("[64, 48]", "[64.5, 48]") + SPHERE, "camera", "resolution", "whole pixels"),
    (CAMERA + "fov_y = 180.0\n" + SPHERE, "camera", "fov_y", "(0, 180)"),
    (CAMERA + 'projection = "fisheye"\n' + SPHERE, "camera", "projection", "must be one of"),
    (CAMERA + 'projection = "orthographic"\n' + SPHERE, "camera", "height", "required"),
    (CAMERA + 'projection = "orthographic"\nheight = 2.0\nfov_y = 30.0\n' + SPHERE, "camera", "fov_y",
     "unknown key"),
    (CAMERA + '[[light]]\ntype = "directional"\ndirection = [0, 0, 0]\n' + SPHERE, "light[0]", "direction",
     "zero"),
    (CAMERA + '[[light]]\ntype = "spot"\n' + SPHERE, "light[0]", "type", "must be one of"),
    (CAMERA + '[[material]]\nname = "m"\ncolor = [1, -1, 0]\n' + SPHERE, "material[0]", "color", ">= 0"),
    (CAMERA + '[[object]]\ntype = "spheres"\ncenters = [[0, 0, 0]]\n', "object[0] (spheres)", "radius",
     "required"),
    (CAMERA + '[[object]]\ntype = "spheres"\ncenters = [[0, 0, 0], [1, 1, 1]]\nradius = [1.0, -2.0]\n',
     "object[0] (spheres)", "radius", "sphere 1"),
    (CAMERA + SPHERE + "[extra]\nx = 1\n", "", "extra", "unknown key"),
    (CAMERA + '[[material]]\nname = "m"\nreflect = 1.5\n' + SPHERE, "material[0]", "reflect", "<= 1"),
    (CAMERA + '[[material]]\nname = "m"\nrefract = -0.1\n' + SPHERE, "material[0]", "refract", ">= 0"),
    (CAMERA + '[[material]]\nname = "m"\nior = 0.0\n' + SPHERE, "material[0]", "ior", "> 0"),
    (CAMERA + '[[material]]\nname = "m"\nior = "glass"\n' + SPHERE, "material[0]", "ior", "number"),
    (CAMERA + '[environment]\nfile = "nowhere.exr"\n' + SPHERE, "environment", "file", "not found"),
    (CAMERA + '[environment]\nintensity = 2.0\n' + SPHERE, "environment", "intensity", "give 'file'"),
    (CAMERA + '[environment]\ncolour = [0, 0, 0]\n' + SPHERE, "environment", "colour", "unknown key"),
    ('environment = 3\n' + CAMERA + SPHERE, "", "environment", "table"),
])
def test_bad_scene_names_place_and_key(text, where, key, words):
    err = error_of(text)
    assert err.file == "bad.toml"
    assert err.where == where or (where == "" and not err.where)
    assert err.key == key
    assert words in err.message, err.message
    assert str(err).startswith("bad.toml")


@pytest.mark.parametrize("transform, words", [
    ("[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1]]", "invertible"),
    ("[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]", "4 x 4"),
    ("[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, nan], [0, 0, 0, 1]]", "finite"),
])
def test_bad_mesh_transform(transform, words):
    plane = (scene_dir() / "meshes" / "plane.obj").as_posix()
    err = error_of(CAMERA + f'[[object]]\ntype = "mesh"\nfile = "{plane}"\ntransform = {transform}\n')
    assert err.where == "object[0] (mesh)" and err.key == "transform" and words in err.message, str(err)


def test_environment_and_materials_are_read(tmp_path):
    from gpuobjects.environment import studio
    from gpuobjects.images import write_environment

    write_environment(tmp_path / "sky.exr", studio(16, 8))
    (tmp_path / "s.toml").write_text(CAMERA + '[environment]\nfile = "sky.exr"\nintensity = 2.0\nbackground = false\n'
                                     'color = [0.1, 0.2, 0.3]\n[[material]]\nname = "glass"\nrefract = 0.9\n'
                                     'ior = 1.33\nreflect = 0.1\n' + SPHERE + 'material = "glass"\n')
    sc = load_scene(tmp_path / "s.toml")
    assert sc.environment.size == (16, 8) and sc.environment.intensity == 2.0 and not sc.shows_environment
    assert sc.background == (0.1, 0.2, 0.3)
    m = sc.objects[0].material
    assert (m.reflect, m.refract, m.ior) == (0.1, 0.9, 1.33)
    assert sc.features == {"reflect", "refract", "envmap"}


def test_unreadable_environment_image(tmp_path):
    (tmp_path / "sky.exr").write_bytes(b"not an image")
    (tmp_path / "s.toml").write_text(CAMERA + '[environment]\nfile = "sky.exr"\n' + SPHERE)
    err = error_of_file(tmp_path / "s.toml")
    assert err.where == "environment" and err.key == "file" and "sky.exr" in err.message


def test_broken_toml():
    err = error_of(CAMERA + "[[object]\n")
    assert "invalid TOML" in err.message and err.file == "bad.toml"


def test_missing_camera():
    assert "[camera]" in error_of(SPHERE).message


def test_missing_and_unreadable_files(tmp_path):
    err = error_of(CAMERA + '[[object]]\ntype = "mesh"\nfile = "nowhere.obj"\n', tmp_path)
    assert err.where == "object[0] (mesh)" and err.key == "file" and "not found" in err.message
    (tmp_path / "junk.obj").write_bytes(b"\x00\x01 not a mesh")
    err = error_of(CAMERA + '[[object]]\ntype = "mesh"\nfile = "junk.obj"\n', tmp_path)
    assert err.key == "file"
    (tmp_path / "pts.npy").write_bytes(b"\x93NUMPY truncated")
    err = error_of(CAMERA + '[[object]]\ntype = "spheres"\nfile = "pts.npy"\nradius = 0.1\n', tmp_path)
    assert "pts.npy" in str(err)
    with pytest.raises(InputError, match="not found"):
        load_scene(tmp_path / "absent.toml")


def test_spheres_from_npy_with_and_without_radii(tmp_path):
    pts = np.random.default_rng(1).normal(size=(20, 4))
    pts[:, 3] = np.abs(pts[:, 3]) + 0.1
    np.save(tmp_path / "p4.npy", pts)
    np.save(tmp_path / "p3.npy", pts[:, :3])
    (tmp_path / "s.toml").write_text(
        CAMERA + '[[object]]\ntype = "spheres"\nfile = "p4.npy"\n'
        '[[object]]\ntype = "spheres"\nfile = "p3.npy"\nradius = 0.05\n')
    sc = load_scene(tmp_path / "s.toml")
    np.testing.assert_array_equal(sc.objects[0].radii, pts[:, 3])
    np.testing.assert_array_equal(sc.objects[1].radii, np.full(20, 0.05))
    assert sc.objects[0].pack().nbytes == 16 * 20
    np.save(tmp_path / "p2.npy", pts[:, :2])
    with pytest.raises(InputError, match=r"shape \(N, 3\) or \(N, 4\)"):
        load_scene(_write(tmp_path, CAMERA + '[[object]]\ntype = "spheres"\nfile = "p2.npy"\nradius = 1.0\n'))


def _write(tmp_path, text):
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("name", ["box", "torus", "plane"])
def test_a_mesh_file_is_one_shape_from_1e_9_to_1e9(tmp_path, name):
    """trimesh's loader merges vertices closer than ``tol.merge`` (1e-8) whatever the mesh's
    size: the shipped box written at 1e-9 of its size came out with 6 vertices instead of 24,
    the torus with 834 of 1,152, the plane with one. The file at 1e-9 to 1e9 must be the file
    at unit size, scaled: the same vertices, faces and normals."""
    import re

    src = (scene_dir() / "meshes" / f"{name}.obj").read_text()
    scene = CAMERA + '[[object]]\ntype = "mesh"\nfile = "{}"\n'
    ref = load_scene_text(tmp_path, scene.format(scene_dir() / "meshes" / f"{name}.obj")).objects[0]
    for scale in (1e-9, 1e-4, 1e9):
        scaled = re.sub(r"^v (\S+) (\S+) (\S+)",
                        lambda m: "v " + " ".join(repr(float(x) * scale) for x in m.groups()), src, flags=re.M)
        (tmp_path / f"{name}.obj").write_text(scaled)
        got = load_scene_text(tmp_path, scene.format(tmp_path / f"{name}.obj")).objects[0]
        assert got.vertices.shape == ref.vertices.shape, scale
        np.testing.assert_array_equal(got.faces, ref.faces)
        np.testing.assert_allclose(got.vertices / scale, ref.vertices, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(got.normals, ref.normals, atol=1e-12)


def load_scene_text(folder, text):
    path = folder / "scene.toml"
    path.write_text(text)
    return load_scene(path)
