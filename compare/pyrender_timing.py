"""The mesh path through pyrender: an independent mesh renderer timed on the
same meshes and camera as gpuobjects' own mesh pass.

Run in its own process (pyrender makes its own EGL context current, which
would take moderngl's away): ``python -m gpuobjects.compare.pyrender_timing
LEVELS.npz`` reads the meshes and the camera, and prints one JSON object
``{level name: median ms}``. Each frame is ``OffscreenRenderer.render``:
drawing and reading colour and depth back, which is what pyrender offers
offscreen, so it is an upper bound of its drawing time.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def available() -> bool:
    try:
        import importlib.util

        return importlib.util.find_spec("pyrender") is not None
    except (ImportError, ValueError):
        return False


def time_levels(levels, camera, frames=5) -> dict[str, float]:
    """{name: median ms} for (name, trimesh) levels, in a subprocess; {} when pyrender is missing."""
    if not available() or not levels:
        return {}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "levels.npz"
        arrays = {"names": np.array([n for n, _ in levels]), "frames": np.array(frames),
                  "eye": camera.eye, "target": camera.target, "up": camera.up,
                  "fov_y": np.array(camera.fov_y), "size": np.array(camera.resolution),
                  "near": np.array(camera.near), "far": np.array(camera.far)}
        for i, (_, mesh) in enumerate(levels):
            arrays[f"v{i}"] = np.asarray(mesh.vertices, dtype=np.float32)
            arrays[f"f{i}"] = np.asarray(mesh.faces, dtype=np.int32)
        np.savez(path, **arrays)
        env = {**os.environ, "PYOPENGL_PLATFORM": os.environ.get("PYOPENGL_PLATFORM", "egl")}
        if env.get("PYTHONPATH"):
            env["PYTHONPATH"] = os.pathsep.join(str(Path(p).resolve()) for p in env["PYTHONPATH"].split(os.pathsep))
        # From the temporary folder: a source checkout in the working folder
        # must not shadow the installed package (its compare/ lies outside).
        out = subprocess.run([sys.executable, "-m", "gpuobjects.compare.pyrender_timing", str(path)],
                             capture_output=True, text=True, env=env, timeout=1800, cwd=tmp)
        if out.returncode != 0:
            raise RuntimeError(f"pyrender timing failed: {out.stderr.strip().splitlines()[-1:]}")
        return json.loads(out.stdout)


def _look_at(eye, target, up):
    f = target - eye
    f = f / np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = s, u, -f, eye
    return pose


def main(argv=None) -> int:
    import pyrender
    import trimesh

    data = np.load((argv or sys.argv[1:])[0])
    w, h = (int(x) for x in data["size"])
    renderer = pyrender.OffscreenRenderer(w, h)
    pose = _look_at(data["eye"], data["target"], data["up"])
    camera = pyrender.PerspectiveCamera(yfov=np.radians(float(data["fov_y"])), aspectRatio=w / h,
                                        znear=float(data["near"]), zfar=float(data["far"]))
    result = {}
    for i, name in enumerate(data["names"]):
        mesh = trimesh.Trimesh(data[f"v{i}"], data[f"f{i}"], process=False)
        scene = pyrender.Scene(ambient_light=np.full(3, 0.1))
        scene.add(pyrender.Mesh.from_trimesh(mesh, smooth=True))
        scene.add(camera, pose=pose)
        scene.add(pyrender.DirectionalLight(intensity=2.0), pose=pose)
        renderer.render(scene)
        times = []
        for _ in range(int(data["frames"])):
            start = time.perf_counter()
            renderer.render(scene)
            times.append(time.perf_counter() - start)
        result[str(name)] = 1e3 * statistics.median(times)
    renderer.delete()
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
