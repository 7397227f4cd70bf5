"""Shadows and ambient occlusion, measured (docs/shadows.md).

    python docs/shadows_table.py    # writes docs/shadows_zoom/, docs/set_shadows.png and docs/tables/shadows.md

1. The shadow edge against the twin: what `gpuobjects zoom scenes/shadows.toml --at 165,228
   --zooms 1,10,100,1000,1e5,1e7 -o docs/shadows_zoom` runs (`gpuobjects.compare.zoom_shadow.run`):
   the key light's shadow edge by `exact` and by maps of 2048 and 512 texels.
2. The cost of a shadowed light per kind: one object over a mesh floor, 512 x 512, lit by one
   directional light with `shadow` none, `map` (2048) and `exact`; frames timed in one
   process, the three variants interleaved and run in both orders.
3. Whole scenes of sets under their key light's `shadow` none, `map` and `exact` (the sets
   cast through their grid), timed the same way; and `docs/set_shadows.png`, the ball and
   stick molecule by each.
4. Ambient occlusion against the ray-traced twin (256 rays a pixel) on a sphere resting on a
   mesh floor, and its cost per frame.
"""

from __future__ import annotations

import io
import statistics
import sys
import time
from dataclasses import replace

import numpy as np

import measured
from gpuobjects import Camera, CylinderSet, Material, Mesh, Renderer, Sphere, SphereSet, load_scene
from gpuobjects.compare.zoom_shadow import run as zoom_run
from gpuobjects.gl.set_occluders import OccluderGrid
from gpuobjects.images import to_srgb8, write_srgb8
from gpuobjects.lighting import AmbientOcclusion, Light
from gpuobjects.primitives import Implicit, Torus
from gpuobjects.primitives.kinds import set_occluders
from gpuobjects.outputs import staged_folder
from gpuobjects.reference import ambient_occlusion
from gpuobjects.resources import scene_dir
from gpuobjects.scene import Scene, parse_scene

ZOOMS = (1.0, 10.0, 100.0, 1000.0, 1e5, 1e7)
AT = (165.0, 228.0)
FRAMES = 8
GREY = Material("grey", (0.5, 0.5, 0.55), 0.1, 8.0)
RED = Material("red", (0.8, 0.15, 0.1), 0.5, 40.0)


def floor() -> Mesh:
    v = np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], dtype=np.float64) * 3.0
    return Mesh(v, [[0, 2, 1], [0, 3, 2]], np.tile([0.0, 1.0, 0.0], (4, 1)), np.eye(4), GREY, "floor")


def kinds() -> list[tuple[str, object]]:
    one = parse_scene("""
[camera]
eye = [0, 0, 5]
target = [0, 0, 0]
[[object]]
type = "box"
center = [0.0, 0.6, 0.0]
half_extents = [0.5, 0.5, 0.5]
[[object]]
type = "cylinder"
start = [0.0, 0.0, 0.0]
end = [0.0, 1.4, 0.0]
radius = 0.5
[[object]]
type = "csg"
tree = "difference(cube, ball)"
[object.shapes.cube]
type = "box"
center = [0.0, 0.6, 0.0]
half_extents = [0.6, 0.6, 0.6]
[object.shapes.ball]
type = "sphere"
center = [0.0, 0.6, 0.0]
radius = 0.75
""").objects
    rng = np.random.default_rng(3)
    centers = rng.uniform([-1.0, 0.3, -1.0], [1.0, 1.5, 1.0], (10_000, 3))
    dense = rng.uniform([-1.0, 0.3, -1.0], [1.0, 1.5, 1.0], (100_000, 3))
    starts = rng.uniform([-1.0, 0.3, -1.0], [1.0, 1.5, 1.0], (10_000, 3))
    sticks = CylinderSet(starts, starts + rng.normal(size=(10_000, 3)) * 0.05, 0.015, True, RED)
    torus = load_scene(scene_dir() / "mixed_occlusion.toml").objects[2]
    torus = replace(torus, world_from_object=np.array([[1, 0, 0, 0], [0, 1, 0, 0.8], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
    lifted = {"scale": 0.6, "offset": (0.0, 0.8, 0.0), "material": RED}
    return [("sphere", Sphere.make([0.0, 0.7, 0.0], 0.6, RED)), ("box", one[0]), ("cylinder", one[1]),
            ("csg (box minus sphere)", one[2]), ("sphere set (10,000)", SphereSet(centers, np.full(10_000, 0.04), RED)),
            ("sphere set (100,000)", SphereSet(dense, np.full(100_000, 0.02), RED)),
            ("cylinder set (10,000)", sticks),
            ("mesh torus", torus), ("torus", Torus.example(**lifted)),
            ("implicit (genus 2)", Implicit.example("genus 2", **lifted))]


CAMERA = Camera(eye=[0.0, 3.0, 4.5], target=[0.0, 0.4, 0.0], fov_y=45.0, resolution=(512, 512))


def variant(obj, shadow: str) -> Scene:
    light = Light("directional", vector=tuple(np.array([-0.4, -1.0, -0.3]) / np.linalg.norm([-0.4, -1.0, -0.3])),
                  shadow=shadow)
    return Scene(CAMERA, (floor(), obj), (Light("ambient", intensity=0.15), light))


def timed(renderer, scenes: dict, camera: Camera = CAMERA) -> dict:
    """Median ms per frame of each scene seen by ``camera``, interleaved, in both orders."""
    prepared = {k: renderer.prepare(s) for k, s in scenes.items()}
    target = renderer.target(camera.width, camera.height, True)
    times = {k: [] for k in scenes}
    try:
        for order in (list(scenes), list(scenes)[::-1]):
            for k in order:
                times[k] += renderer.time_frames(prepared[k], camera, target, FRAMES, warmup=2)
    finally:
        for g in prepared.values():
            g.release()
    return {k: statistics.median(v) for k, v in times.items()}


def edge_section(renderer) -> str:
    scene = load_scene(scene_dir() / "shadows.toml")
    with staged_folder(measured.DOCS / "shadows_zoom") as stage:
        rows = zoom_run(renderer, scene, stage, ZOOMS, AT, 1)
    out = io.StringIO()
    out.write("Mean shadow edge error in pixels against the float64 twin (wrong-side pixels over the edge's "
              f"length), zooming into the key light's shadow edge of `scenes/shadows.toml` at pixel "
              f"({AT[0]:g}, {AT[1]:g}); cells of 192 x 192. From 1000x the map's error is the cell's own size: "
              "nothing of its edge is left in the view. Past a few hundred times the exact shadow's rays are cast "
              "in double (docs/shadows.md). Pictures and CSV in "
              "[`docs/shadows_zoom/`](../shadows_zoom/).\n\n")
    paths = list(dict.fromkeys(r["path"] for r in rows))
    out.write("| shadow | " + " | ".join(f"{z:g}x" for z in ZOOMS) + " |\n|---|" + "---|" * len(ZOOMS) + "\n")
    for p in paths:
        here = {r["zoom"]: r["edge_error_px"] for r in rows if r["path"] == p}
        out.write(f"| {p} | " + " | ".join(f"{here[z]:.3g}" for z in ZOOMS) + " |\n")
    return out.getvalue()


def cost_section(renderer) -> str:
    out = io.StringIO()
    out.write(f"\n## Cost of a shadowed light\n\nMedian ms per frame at {CAMERA.width} x {CAMERA.height} "
              f"({FRAMES} frames per variant and order, interleaved), one object over a mesh floor, one "
              "directional light; the map is 2048 x 2048, drawn on the first frame and kept (the light and the "
              "scene are still). `exact` draws a map of the meshes alone (the floor), casts a shadow ray against "
              "each analytic and CSG object and walks the sets' grid of their members (docs/shadows.md); a set takes "
              "the splat path under it (`auto`: the cylinder set takes the quads otherwise).\n\n")
    out.write("| object | no shadow | map | exact | map / none | exact / none |\n|---|---|---|---|---|---|\n")
    for label, obj in kinds():
        print(f"timing {label}", file=sys.stderr)
        t = timed(renderer, {s: variant(obj, s) for s in ("none", "map", "exact")})
        out.write(f"| {label} | {t['none']:.1f} | {t['map']:.1f} | {t['exact']:.1f} | {t['map'] / t['none']:.2f} | "
                  f"{t['exact'] / t['none']:.2f} |\n")
    return out.getvalue()


SCENES = ("molecule_ball_and_stick.toml", "molecule.toml", "bunny_spheres.toml", "ribosome_size.toml",
          "million_spheres.toml")


def keyed(scene, shadow: str) -> Scene:
    """``scene`` with its first directional light's shadow ``shadow`` (2048 texels for a map)."""
    lights = list(scene.lights)
    k = next(i for i, light in enumerate(lights) if light.type == "directional")
    lights[k] = replace(lights[k], shadow=shadow, shadow_resolution=2048)
    return replace(scene, lights=tuple(lights))


def scenes_section(renderer) -> str:
    out = io.StringIO()
    out.write("\n## Sets under an exact light\n\nWhole scenes of `scenes/`, their first directional light's "
              "`shadow` none, `map` (2048) and `exact`, median ms per frame at each scene's size (8 frames per "
              "variant and order, interleaved, the map kept between frames); `exact` walks the grid of the sets' "
              "members (docs/shadows.md), whose size and build time on the CPU (once per uploaded scene) are the "
              "last columns. Under `exact` every set takes the splat path (`auto`, docs/shadows.md); under none "
              "and `map` the path `auto` takes for its size. [`docs/set_shadows.png`](../set_shadows.png): the ball and stick molecule by each.\n\n")
    out.write("| scene | members | no shadow | map | exact | exact / none | exact / map | grid MB | grid built, s |\n"
              "|---|---|---|---|---|---|---|---|---|\n")
    for name in SCENES:
        print(f"timing {name}", file=sys.stderr)
        scene = load_scene(scene_dir() / name)
        sets = set_occluders(scene.objects)
        start = time.perf_counter()
        grid = OccluderGrid.of(sets)
        built = time.perf_counter() - start
        members = sum(len(p) for s in sets for p in getattr(s, "parts", (s,)))
        cam = scene.camera
        t = timed(renderer, {v: keyed(scene, v) for v in ("none", "map", "exact")}, cam)
        out.write(f"| `{name}` | {members:,} | {t['none']:.1f} | {t['map']:.1f} | {t['exact']:.1f} | "
                  f"{t['exact'] / t['none']:.2f} | {t['exact'] / t['map']:.2f} | {grid.bytes() / 1e6:.1f} | "
                  f"{built:.2f} |\n")
    scene = load_scene(scene_dir() / SCENES[0])
    cam = replace(scene.camera, fov_y=10.0, resolution=(320, 320))        # into the middle, 4 times
    frames = [to_srgb8(renderer.render(keyed(scene, v), cam).color) for v in ("none", "map", "exact")]
    gap = np.full((320, 6, 3), 255, np.uint8)
    write_srgb8(measured.DOCS / "set_shadows.png", np.concatenate([frames[0], gap, frames[1], gap, frames[2]], axis=1))
    return out.getvalue()


def ao_section(renderer) -> str:
    cam = Camera(eye=[0.0, 2.0, 3.0], target=[0.0, 0.3, 0.0], fov_y=40.0, resolution=(128, 96))
    lights = (Light("ambient", intensity=1.0),)
    objects = (floor(), Sphere.make([0.0, 0.5, 0.0], 0.5, RED))
    plain = Scene(cam, objects, lights)
    base = renderer.render(plain).color[..., :3].mean(axis=-1)
    out = io.StringIO()
    out.write("\n## Ambient occlusion\n\nA sphere of radius 0.5 resting on a mesh floor, radius 0.5, "
              f"{cam.width} x {cam.height}: the screen-space occlusion (1 - colour with it / colour without, "
              "intensity 1) against the twin's ray-traced occlusion (256 cosine-distributed rays a pixel), over "
              "every pixel the twin sees; then the cost of the pass at 512 x 512 (frames interleaved with the "
              "same scene without it, both orders).\n\n")
    out.write("| samples | mean error | 99th percentile error | max error | ms without | ms with | with / without |\n"
              "|---|---|---|---|---|---|---|\n")
    ref = None
    for samples in (8, 16, 32, 64):
        ao = AmbientOcclusion(radius=0.5, samples=samples, intensity=1.0)
        if ref is None:
            ref = ambient_occlusion(plain, ao, rays=256)
        dark = renderer.render(Scene(cam, objects, lights, ambient_occlusion=ao)).color[..., :3].mean(axis=-1)
        occ = np.where(base > 0, 1.0 - dark / np.maximum(base, 1e-12), 0.0)
        seen = np.isfinite(ref)
        err = np.abs(occ - ref)[seen]
        big = Scene(CAMERA, objects, lights)
        t = timed(renderer, {"without": big, "with": Scene(CAMERA, objects, lights, ambient_occlusion=ao)})
        out.write(f"| {samples} | {err.mean():.3f} | {np.percentile(err, 99):.3f} | {err.max():.3f} | "
                  f"{t['without']:.1f} | {t['with']:.1f} | {t['with'] / t['without']:.2f} |\n")
    return out.getvalue()


def main() -> None:
    renderer = Renderer()
    body = edge_section(renderer) + cost_section(renderer) + scenes_section(renderer) + ao_section(renderer)
    measured.write("shadows", "Shadows and ambient occlusion", renderer.gl_renderer, body, timed=True)


if __name__ == "__main__":
    main()
