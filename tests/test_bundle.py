"""What a sweep's workers are sent of a scene (gpuobjects.compare.bundle): its text and the
bytes of every data file it names, under the names the scene gives them; the scene rebuilt
from that alone, with none of its files left where the submitter read them."""

from __future__ import annotations

import numpy as np

from gpuobjects.compare.bundle import SceneBundle
from gpuobjects.reference import render_reference
from gpuobjects.resources import scene_dir
from support.cluster import write_scene


def test_scene_reaches_workers_as_text_and_bytes(tmp_path):
    """The bundle holds the scene's text and its data files' bytes under the names the scene
    gives them (relative, ../ or absolute), and rebuilds the scene with every file gone."""
    folder = tmp_path / "scenes"
    path = write_scene(folder)
    outside = tmp_path / "elsewhere" / "torus.obj"
    outside.parent.mkdir()
    outside.write_bytes((scene_dir() / "meshes" / "torus.obj").read_bytes())
    text = path.read_text() + f'''
[[object]]
type = "mesh"
name = "up"
file = "../elsewhere/torus.obj"

[[object]]
type = "mesh"
name = "absolute"
file = "{outside.as_posix()}"
'''
    path.write_text(text)
    bundle, scene = SceneBundle.of(path)
    assert bundle.text == text
    assert {v for v, _ in bundle.files} == {outside.as_posix(), "../elsewhere/torus.obj", "meshes/box.obj"}
    assert bundle.size == len(text.encode()) + sum(len(b) for _, b in bundle.files)
    for f in (outside, folder / "meshes" / "box.obj", path):
        f.unlink()
    rebuilt = bundle.load()
    assert rebuilt.path == path and rebuilt.name == "two_objects"
    assert [o.name for o in rebuilt.objects] == [o.name for o in scene.objects]
    for a, b in zip(scene.objects, rebuilt.objects):
        if a.TYPE == "mesh":
            assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)


def test_the_bundle_digest_names_the_scene_and_its_data(tmp_path):
    path = write_scene(tmp_path)
    first, _ = SceneBundle.of(path)
    assert SceneBundle.of(path)[0].digest == first.digest
    mesh = tmp_path / "meshes" / "box.obj"
    mesh.write_text(mesh.read_text() + "\n# the same box, other bytes\n")
    assert SceneBundle.of(path)[0].digest != first.digest


def test_scenes_with_point_files_and_environments_are_rebuilt_the_same():
    """A sphere set's .npy and an environment's EXR travel as bytes: the twin's frame of the
    rebuilt scene is the original's, bit for bit."""
    for name, kinds in (("sphere_set", {"data/helix.npy", "meshes/box.obj", "meshes/plane.obj"}),
                        ("paper_fig5", {"env/studio.exr"})):
        bundle, scene = SceneBundle.of(scene_dir() / f"{name}.toml")
        assert {v for v, _ in bundle.files} == kinds
        camera = scene.camera.with_resolution(24, 16)
        a, b = render_reference(scene, camera), render_reference(bundle.load(), camera)
        assert np.array_equal(a.color, b.color) and np.array_equal(a.depth, b.depth), name
