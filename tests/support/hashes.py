"""Frame hashes: every example scene, TOML or USD (by every sphere path where it has a set) and the
catalogue's shapes at seeded poses, each frame's colour, depth, ids and normals hashed.
A change that must not change any picture keeps them all (tests/test_frame_hashes.py);
``python -m support.hashes OUT.json`` from ``tests/`` writes them for a side-by-side check."""

from __future__ import annotations

import hashlib
import json
import sys

import numpy as np

from gpuobjects import Renderer, load_scene
from gpuobjects.resources import scene_dir

from .catalogue import LABELS, camera_for, make, tilted_plane
from .scenes import scene

SKIP = {"ten_million_spheres"}
"""Scenes left out: 10^7 spheres take minutes to draw by quads."""


def digest(frame, normals: bool) -> str:
    h = hashlib.sha256()
    for a in (frame.color, frame.depth, frame.object_id) + ((frame.normal,) if normals else ()):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def frame_hashes(ctx=None) -> dict[str, str]:
    """name -> hash of every frame (see the module)."""
    renderers = {}
    out = {}
    for path in sorted([*scene_dir().glob("*.toml"), *scene_dir().glob("*.usda")]):
        if path.stem in SKIP:
            continue
        sc = load_scene(path)
        sets = any(o.DRAWN_BY == "spheres" and o.TYPE == "spheres" for o in sc.objects)
        for sphere_path in ("auto", "quads", "points", "splat") if sets else ("auto",):
            if sphere_path not in renderers:
                renderers[sphere_path] = Renderer(ctx, sphere_path=sphere_path)
            r = renderers[sphere_path]
            for normals in (False, True):
                out[f"{path.stem}/{sphere_path}/{'normals' if normals else 'plain'}"] = \
                    digest(r.render(sc, normals=normals), normals)
    r = renderers.get("auto") or Renderer(ctx)
    offset = (0.3, -0.2, 0.1)
    for label in LABELS:
        for projection in ("perspective", "orthographic"):
            rng = np.random.default_rng(sum(map(ord, label)) + (projection == "orthographic"))
            obj = make(label, rng, 1.0, offset)
            cam = camera_for(rng, 1.0, offset, projection)
            out[f"catalogue/{label}/{projection}"] = digest(
                r.render(scene(cam, obj, tilted_plane(rng, 1.0, offset)), normals=True), True)
    return out


if __name__ == "__main__":
    renderer = Renderer()
    json.dump({"renderer": renderer.gl_renderer, "hashes": frame_hashes(renderer.ctx)}, open(sys.argv[1], "w"),
              indent=1, sort_keys=True)
