"""Faults and limits: interrupted commands exit 130 and lose nothing, two
processes render at once, limits are refused before work with the limit and
the value asked."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import OpenImageIO as oiio
import pytest

from gpuobjects import Renderer
from gpuobjects.cli import main
from gpuobjects.resources import default_scene_path

pytestmark = pytest.mark.gl
SCENES = default_scene_path().parent


def _sigint_by_default():
    # A shell's background job (`cmd &`) starts with SIGINT ignored and passes that on, and a
    # Python started so never turns SIGINT into KeyboardInterrupt: the commands would not be
    # interrupted when the suite itself runs in the background.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def gpuobjects(*args, cwd):
    """The installed command in its own process (from ``cwd``: a source checkout in
    the working folder must not shadow the installed package), SIGINT at its default."""
    return subprocess.Popen([sys.executable, "-m", "gpuobjects", *map(str, args)], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_sigint_by_default)


def cpu_seconds(pid: int) -> float:
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")     # utime + stime


def wait_for_cpu(p, seconds: float, timeout: float = 120.0) -> None:
    """Until the process has used ``seconds`` of CPU (imports take about 1.5 s)."""
    start = time.monotonic()
    while p.poll() is None and cpu_seconds(p.pid) < seconds and time.monotonic() - start < timeout:
        time.sleep(0.1)


def leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_interrupted_commands_exit_130_and_keep_what_was_there(tmp_path):
    """SIGINT in the middle of render, bench, compare and zoom: exit 130, one
    line, no partial file, and the outputs of an earlier run untouched."""
    old_png = tmp_path / "old.png"
    old_png.write_bytes(b"an earlier render")
    for name in ("compare_out", "zoom_out"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "results.csv").write_text("an earlier run\n")
        (tmp_path / name / "zoom.csv").write_text("an earlier run\n")
    runs = {
        "render": gpuobjects("render", SCENES / "ten_million_spheres.toml", "-o", old_png, cwd=tmp_path),
        "bench": gpuobjects("bench", SCENES / "million_spheres.toml", "--frames", "100000", cwd=tmp_path),
        "compare": gpuobjects("compare", SCENES / "compare_sphere.toml", "-o", tmp_path / "compare_out",
                              cwd=tmp_path),
        "zoom": gpuobjects("zoom", SCENES / "zoom_ellipse.toml", "-o", tmp_path / "zoom_out", "--frames", "400",
                           cwd=tmp_path),
    }
    try:
        for p in runs.values():         # past start-up and imports: into the work itself
            wait_for_cpu(p, seconds=4.0)
        for command, p in runs.items():
            assert p.poll() is None, f"{command} finished before the interrupt: make its work longer"
            p.send_signal(signal.SIGINT)
        for command, p in runs.items():
            _, err = p.communicate(timeout=120)
            assert p.returncode == 130, (command, p.returncode, err)
            assert err.strip().splitlines()[-1] == "gpuobjects: interrupted", (command, err)
            assert "Traceback" not in err, (command, err)
    finally:                            # a failed check leaves no command running on (the bench's
        for p in runs.values():         # 100,000 frames would run for hours)
            if p.poll() is None:
                p.kill()
                p.communicate()
    assert old_png.read_bytes() == b"an earlier render"
    for name in ("compare_out", "zoom_out"):
        assert sorted(p.name for p in (tmp_path / name).iterdir()) == ["results.csv", "zoom.csv"]
        assert (tmp_path / name / "results.csv").read_text() == "an earlier run\n"
    assert leftovers(tmp_path) == [] and leftovers(tmp_path / "compare_out") == []


def read_png(path):
    inp = oiio.ImageInput.open(str(path))
    assert inp is not None, oiio.geterror()
    pixels = inp.read_image()
    inp.close()
    return np.asarray(pixels)


def test_two_processes_render_at_the_same_time(tmp_path):
    """Four renders at once: two to their own files, two to the same file; all
    succeed, and every picture is the same complete frame."""
    scene = SCENES / "csg_classic.toml"
    outs = ["a.png", "b.png", "same.png", "same.png"]
    runs = [gpuobjects("render", scene, "-o", tmp_path / o, "--width", "160", cwd=tmp_path) for o in outs]
    for p in runs:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
    a, b, same = (read_png(tmp_path / o) for o in ("a.png", "b.png", "same.png"))
    assert a.shape[1] == 160 and np.array_equal(a, b) and np.array_equal(a, same)
    assert leftovers(tmp_path) == []


def test_limits_are_refused_before_work_with_the_limit_and_the_value(tmp_path, capsys, monkeypatch, renderer):
    """Another machine's limits, stood in for this context's (``Limits.read``): each refusal names
    the limit and the value asked, and nothing is written."""
    from dataclasses import replace

    from gpuobjects.gl.device import Limits
    from gpuobjects.scene import load_scene

    read = Limits.read
    scene = tmp_path / "s.toml"
    scene.write_text("""[camera]\neye = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nresolution = [64, 64]\n
[[object]]\ntype = "spheres"\ngenerate = "blob"\ncount = 20000\nradius = 0.01\n""")
    out = tmp_path / "out.png"

    def run(*args):
        status = main(["render", str(scene), "-o", str(out), *args])
        return status, capsys.readouterr().err.strip()

    def stand_in(**changes):
        monkeypatch.setattr(Limits, "read", classmethod(lambda cls, ctx, raw: replace(read(ctx, raw), **changes)))

    # GL's own maximum frame size, as this context reports it
    side = renderer.max_resolution()
    status, err = run("--width", str(side + 1), "--height", "8")
    assert status == 2 and f"resolution {side + 1} x 8 exceeds this GL context's limit of {side} x {side}" in err
    # a sphere set beyond one storage buffer: the splat path binds it window by window
    stand_in(storage_block=100_000)
    status, err = run("--sphere-path", "splat")
    assert status == 0 and out.exists()
    out.unlink()
    # ... unless the limit cannot hold a window
    stand_in(storage_block=1000)
    status, err = run("--sphere-path", "splat")
    assert status == 2 and "object[0] (spheres): the splat path binds the set in windows of at least 128" in err
    assert "GL_MAX_SHADER_STORAGE_BLOCK_SIZE is 1000 bytes: use --sphere-path points" in err
    # auto takes the points path there
    status, err = run()
    assert status == 0 and out.exists()
    assert Renderer().sphere_path_for(load_scene(scene).objects[0]) == "points"
    out.unlink()
    # beyond the memory available: the need is at least the frame's attachments and 16 bytes a sphere
    stand_in(storage_block=100_000, memory=(200_000, "a test's limit"))
    status, err = run()
    match = re.search(r"need ([\d.]+) KiB of GPU memory; ([\d.]+) KiB is available \(a test's limit\)", err)
    assert status == 2 and match, err
    assert float(match.group(1)) * 1024 >= 64 * 64 * 24 + 16 * 20000 > 200_000 and float(match.group(2)) == 195
    assert not out.exists() and leftovers(tmp_path) == []


def test_csg_beyond_its_leaf_limit_is_refused(tmp_path, capsys):
    shapes = "\n".join(f'[object.shapes.s{i}]\ntype = "sphere"\ncenter = [{i * 0.1}, 0.0, 0.0]\nradius = 0.2\n'
                       for i in range(33))
    tree = "union(" + ", ".join(f"s{i}" for i in range(33)) + ")"
    scene = tmp_path / "c.toml"
    scene.write_text(f'[camera]\neye = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\n\n[[object]]\ntype = "csg"\n'
                     f'tree = "{tree}"\n\n{shapes}')
    status = main(["render", str(scene), "-o", str(tmp_path / "c.png")])
    err = capsys.readouterr().err
    assert status == 2 and "at most 32 shapes, this one has 33" in err, err
    assert not (tmp_path / "c.png").exists()


def test_an_unlit_scene_renders_what_the_twin_does(renderer):
    """Found by the fuzzer: with only ambient light the compiler drops the mesh
    normal, and binding it failed. Colour = albedo * ambient everywhere."""
    from support.scenes import Camera, plane_mesh, scene, sphere

    from gpuobjects.lighting import Light
    from gpuobjects.reference import render_reference

    s = scene(Camera([0.0, 1.0, 4.0], [0.0, 0.0, 0.0], resolution=(48, 32)), plane_mesh(), sphere([0, 0.3, 0], 0.5),
              lights=(Light("ambient", intensity=0.5),))
    from support.frames import interior

    frame, ref = renderer.render(s), render_reference(s)
    hit = interior(ref.object_id, 1)
    assert hit.sum() > 500 and np.array_equal(frame.object_id[hit], ref.object_id[hit])
    assert np.abs(frame.color[hit, :3] - ref.color[hit, :3]).max() < 1e-5
