"""The ``gpuobjects`` command line.

Exit status: 0 success, 2 bad input (one line on stderr, no traceback),
1 internal failure (GL context, shader), 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

from .errors import GpuObjectsError, InputError
from .gl.instance_pass import InstancePass
from .gl.renderer import Renderer
from .gl.sphere_pass import SpherePass
from .outputs import staged_folder
from .resources import default_scene_path


def _scene_path(args) -> Path:
    return Path(args.scene) if args.scene else default_scene_path()


def _scene_and_camera(args):
    from .scene import load_scene

    path = _scene_path(args)
    scene = load_scene(path, camera=args.camera, time=args.time)
    _warnings(path, scene)
    return scene, _camera(args, scene)


def _warnings(path, scene) -> None:
    for line in scene.warnings:
        print(f"gpuobjects: warning: {path}: {line}", file=sys.stderr)


def _camera(args, scene):
    camera = scene.camera
    width, height = args.width, args.height
    for name, value in (("--width", width), ("--height", height)):
        if value is not None and value < 1:
            raise InputError(f"{name} must be at least 1, got {value}")
    if width is not None or height is not None:
        # One given: keep the scene's aspect ratio.
        if width is None:
            width = max(1, round(height * camera.aspect))
        if height is None:
            height = max(1, round(width / camera.aspect))
        camera = camera.with_resolution(width, height)
    samples = getattr(args, "samples", None)
    if samples is not None:
        if samples < 1:
            raise InputError(f"--samples must be at least 1, got {samples}")
        camera = camera.with_samples(samples)
    return camera


def _renderer(args):
    path = getattr(args, "sphere_path", "auto")
    set_path = getattr(args, "set_path", "auto")
    try:
        return Renderer(sphere_path=path, set_path=set_path)
    except RuntimeError as exc:         # --sphere-path or --set-path splat without GL 4.3
        raise InputError(str(exc), key="--sphere-path" if path == "splat" else "--set-path") from None


def cmd_render(args) -> int:
    from .images import check_output_path, write_frame

    out = check_output_path(args.output)
    scene, camera = _scene_and_camera(args)
    frame = _renderer(args).render(scene, camera)
    write_frame(out, frame.color, frame.depth)
    print(f"wrote {out} ({camera.width}x{camera.height}, {len(scene.objects)} objects)", file=sys.stderr)
    return 0


def cmd_export(args) -> int:
    from .usd.write import export_scene

    scene, camera = _scene_and_camera(args)
    notes = export_scene(scene.with_camera(camera), args.output, args.target_error)
    for line in notes:
        print(f"gpuobjects: warning: {line}", file=sys.stderr)
    print(f"wrote {args.output} ({len(scene.objects)} objects, {len(scene.lights)} lights)", file=sys.stderr)
    return 0


def cmd_bench(args) -> int:
    if args.frames < 1 or args.warmup < 0:
        raise InputError("--frames must be >= 1 and --warmup >= 0")
    if not math.isfinite(args.orbit):
        raise InputError("--orbit must be a finite number of degrees")
    scene, camera = _scene_and_camera(args)
    t0 = time.perf_counter()
    renderer = _renderer(args)
    renderer.check_limits(scene, camera)
    gpu_scene = renderer.prepare(scene)
    target = renderer.target(camera.width, camera.height, renderer.needs_normals(scene))
    renderer.draw(gpu_scene, camera, target)
    renderer.ctx.finish()
    first_frame_ms = (time.perf_counter() - t0) * 1e3
    cameras = None
    if args.orbit:                      # the eye turning about the target, from the first frame's view on
        from .viewer import orbit
        cameras = [orbit(camera, math.radians(args.orbit * k), 0.0) for k in range(1, args.warmup + args.frames + 1)]
    # the floor (gpuobjects/gl/floor.py) at the frame's size and samples, just before the frames
    from .gl.floor import FloorProbe, uses_atomics
    probe = FloorProbe(renderer)
    floor_ms = probe.measure(target, camera, uses_atomics(gpu_scene), args.frames, args.warmup)
    probe.release()
    times = renderer.time_frames(gpu_scene, camera, target, args.frames, args.warmup, cameras=cameras)
    passes = [q for p in gpu_scene.passes for q in getattr(p, "parts", [p])]     # a molecule's atoms and bonds
    result = {
        "scene": str(scene.path),
        "width": camera.width,
        "height": camera.height,
        "frames": args.frames,
        "warmup": args.warmup,
        "orbit_degrees": args.orbit,
        "median_ms": statistics.median(times),
        "min_ms": min(times),
        "max_ms": max(times),
        "fps": 1e3 / statistics.median(times),
        "floor_ms": floor_ms,
        "floor_atomics": uses_atomics(gpu_scene),
        "x_floor": statistics.median(times) / floor_ms,
        "first_frame_ms": first_frame_ms,
        "programs": len(renderer.programs),
        "samples": camera.samples,
        "memory_bytes": gpu_scene.memory_bytes(),
        "frame_bytes": renderer.frame_bytes(camera),
        "upload_bytes": gpu_scene.upload_bytes(),
        "depth_mode": renderer.depth_mode,
        "sphere_paths": sorted({p.path for p in passes if isinstance(p, SpherePass)}),
        "frame_sphere_paths": sorted({p.frame_path for p in passes if isinstance(p, SpherePass) and p.frame_path}),
        "set_paths": sorted({p.path for p in passes if isinstance(p, InstancePass)}),
        "frame_set_paths": sorted({p.frame_path for p in passes if isinstance(p, InstancePass) and p.frame_path}),
        "precisions": [{"object": p.object_id - 1, "type": p.obj.TYPE, "precision": p.precision}
                       for p in gpu_scene.passes if hasattr(p, "precision")],
        "renderer": renderer.gl_renderer,
        "objects": scene.count_by_type(),
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{result['scene']}: {camera.width}x{camera.height}"
              + (f" at {camera.samples} samples" if camera.samples > 1 else "") + f", median {result['median_ms']:.2f} ms "
              f"({result['fps']:.1f} fps), min {result['min_ms']:.2f}, max {result['max_ms']:.2f} ms over "
              f"{args.frames} frames on {result['renderer']}; "
              f"floor {floor_ms:.2f} ms, {result['x_floor']:.1f}x it"
              + (f", turning {args.orbit:g} degrees a frame" if args.orbit else ""))
    gpu_scene.release()
    return 0


def _output_folder(path) -> Path:
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a folder", file=out)
    if not out.parent.resolve().is_dir():
        raise InputError(f"parent folder does not exist: {out.parent.resolve()}", file=out)
    return out


def _zoom_factors(text) -> tuple[float, ...]:
    try:
        zooms = tuple(float(z) for z in text.split(","))
    except ValueError:
        raise InputError(f"--zooms must be numbers separated by commas, got {text!r}") from None
    if not zooms or any(not (z >= 1.0) or z != z or z == float("inf") for z in zooms):
        raise InputError(f"--zooms must all be finite and >= 1, got {text!r}")
    return zooms


def _triangle_budgets(text) -> tuple[int, ...]:
    """``--levels``: mesh levels as triangle budgets, comma separated ('' for none)."""
    try:
        levels = tuple(int(v) for v in text.split(",")) if text else ()
    except ValueError:
        raise InputError(f"--levels must be triangle counts separated by commas, got {text!r}") from None
    if any(v < 1 for v in levels):
        raise InputError(f"--levels must be >= 1 triangles, got {text!r}")
    return levels


def _cluster_spec(args):
    """``--workers`` / ``--scheduler``: where the sweep runs (None: here, serially; Dask is not imported)."""
    from .compare.cluster import ClusterSpec

    return ClusterSpec.from_options(args.workers, args.scheduler)


def _bundle_and_camera(args):
    """The scene as sent to a cluster's workers (its text and data files), the scene, the camera."""
    from .compare.bundle import SceneBundle

    path = _scene_path(args)
    bundle, scene = SceneBundle.of(path, camera=args.camera, time=args.time)
    _warnings(path, scene)
    return bundle, scene, _camera(args, scene)


def _progress_bar(args, desc, unit, total=None):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr,
                disable=not sys.stderr.isatty() and not args.progress)


def cmd_zoom(args) -> int:
    from tqdm import tqdm

    from .compare.zoom import ZoomSettings, run

    out = _output_folder(args.output)
    zooms = _zoom_factors(args.zooms)
    levels = _triangle_budgets(args.levels)
    at = None
    if args.at:
        try:
            x, y = (float(v) for v in args.at.split(","))
        except ValueError:
            raise InputError(f"--at must be X,Y in pixels, got {args.at!r}") from None
        at = (x, y)
    if args.frames < 2:
        raise InputError("--frames (of the animation) must be >= 2")
    settings = ZoomSettings(zooms=zooms, levels=levels, at=at, animation_frames=args.frames)
    spec = _cluster_spec(args)
    if at is not None and spec is None:
        from .compare import zoom_shadow

        scene, camera = _scene_and_camera(args)
        light = zoom_shadow.shadow_light_at(scene, camera, at)
        if light is not None:
            renderer = _renderer(args)
            renderer.check_limits(scene, camera)
            with tqdm(total=len(zooms), desc="zoom (shadow edge)", file=sys.stderr,
                      disable=not sys.stderr.isatty() and not args.progress) as bar, staged_folder(out) as stage:
                rows = zoom_shadow.run(renderer, scene.with_camera(camera), stage, zooms, at, light,
                                       progress=bar.update)
            worst = {}
            for r in rows:
                worst[r["path"]] = max(worst.get(r["path"], 0.0), r["edge_error_px"])
            summary = ", ".join(f"{k} {v:.2g} px" for k, v in worst.items())
            print(f"pixel ({at[0]:g}, {at[1]:g}) lies in light[{light}]'s shadow: zoomed into its edge; wrote {out}/ "
                  f"(contact_sheet.png, shadow_edge_error_vs_zoom.png, zoom.csv); worst mean edge error over "
                  f"{len(zooms)} zooms: {summary}", file=sys.stderr)
            return 0
    if spec is None:
        scene, camera = _scene_and_camera(args)
        renderer = _renderer(args)
        renderer.check_limits(scene, camera)
        with tqdm(total=len(zooms), desc="zoom", file=sys.stderr,
                  disable=not sys.stderr.isatty() and not args.progress) as bar, staged_folder(out) as stage:
            rows = run(renderer, scene.with_camera(camera), stage, settings, progress=bar.update)
    else:
        rows = _zoom_on_cluster(args, spec, out, settings)
    worst = {}
    for r in rows:
        key = r["path"] if r["path"] == "procedural" else f"{r['path']} {r['level']}"
        worst[key] = max(worst.get(key, 0.0), r["silhouette_err_px_max"])
    summary = ", ".join(f"{k} {v:.2g} px" for k, v in worst.items())
    print(f"wrote {out}/ (contact_sheet.png, zoom.gif, silhouette_error_vs_zoom.png, zoom.csv); worst silhouette "
          f"error over {len(zooms)} zooms: {summary}", file=sys.stderr)
    return 0


def _zoom_on_cluster(args, spec, out, settings):
    from .compare import cluster_sweeps
    from .compare.cluster import Progress, Session, note
    from .compare.zoom import subject, write_outputs

    bundle, scene, camera = _bundle_and_camera(args)
    obj = subject(scene)
    with Session(spec) as session:
        note(f"zoom on {session.describe()}")
        with _progress_bar(args, "zoom", "cell", 0) as bar:
            rows, sheet, frames = cluster_sweeps.zoom(session, bundle, camera, settings, args.sphere_path,
                                                      Progress(bar))
    with staged_folder(out) as stage:
        write_outputs(stage, rows, sheet, obj, frames)
    return rows


def cmd_view(args) -> int:
    from .viewer import Viewer, zoom_by

    if args.frames is not None and args.frames < 1:
        raise InputError("--frames must be >= 1")
    if not (args.zoom >= 1.0 and math.isfinite(args.zoom)):
        raise InputError(f"--zoom must be a finite factor >= 1, got {args.zoom:g}")
    levels = _triangle_budgets(args.levels)
    scene, camera = _scene_and_camera(args)
    camera = zoom_by(camera, args.zoom)
    viewer = Viewer(scene, camera, levels, show=args.show)
    viewer.run(frames=args.frames, screenshot=args.screenshot)
    if args.screenshot:
        print(f"wrote {args.screenshot} ({camera.width}x{camera.height})", file=sys.stderr)
    return 0


def cmd_compare(args) -> int:
    import datetime

    from .compare.report import write_all
    from .compare.sweep import Settings, cheapest, object_levels, object_point, object_rows

    out = _output_folder(args.output)
    zooms = _zoom_factors(args.zooms)
    if args.frames < 1 or args.max_triangles < 1:
        raise InputError("--frames and --max-triangles must be >= 1")
    if args.target_error is not None and not args.target_error > 0.0:
        raise InputError(f"--target-error must be > 0 pixels, got {args.target_error:g}")
    spec = _cluster_spec(args)
    if spec is None:
        scene, camera = _scene_and_camera(args)
    else:
        bundle, scene, camera = _bundle_and_camera(args)
    indexed = [(i, o) for i, o in enumerate(scene.objects) if o.MESH_LEVELS]
    objects = [o for _, o in indexed]
    if not objects:
        raise InputError("the scene has no GPU Object to compare (meshes and sphere sets are left out)",
                         file=scene.path)
    settings = Settings(resolution=camera.resolution, zooms=zooms, frames=args.frames,
                        decimation=not args.no_decimation, max_triangles=args.max_triangles,
                        pyrender=not args.no_pyrender)
    if spec is not None:
        return _compare_on_cluster(args, spec, out, bundle, scene, camera, settings)
    renderer = _renderer(args)
    renderer.check_limits(scene, camera)
    rows = []
    from tqdm import tqdm

    points = [object_point(scene, o, camera, where=f"object[{i}] ({o.TYPE})") for i, o in indexed]
    levels = [object_levels(o, settings) for o in objects]
    with tqdm(total=sum(map(len, levels)) * len(zooms), desc="compare", unit="render", file=sys.stderr,
              disable=not sys.stderr.isatty() and not args.progress) as bar:
        for obj, obj_levels, point in zip(objects, levels, points):
            bar.set_postfix_str(obj.name or obj.TYPE)
            rows += object_rows(renderer, scene.with_camera(camera), obj, settings, progress=lambda: bar.update(1),
                                levels=obj_levels, point=point)
    header = (f"Scene `{scene.name}`, {camera.width} x {camera.height}, {camera.samples} sample(s) per pixel, zooms "
              f"{', '.join(f'{z:g}' for z in zooms)}; "
              f"GL_RENDERER: {renderer.gl_renderer}; {datetime.date.today()}.")
    target = cheapest(rows, args.target_error) if args.target_error is not None else None
    with staged_folder(out) as stage:
        written = write_all(rows, stage, header, target)
    print(f"wrote {len(written)} files to {out} ({len(rows)} rows)", file=sys.stderr)
    return 0


def _compare_on_cluster(args, spec, out, bundle, scene, camera, settings) -> int:
    import datetime

    from .compare import cluster_sweeps
    from .compare.cluster import Progress, Session, note
    from .compare.report import write_all
    from .compare.sweep import COLUMNS, cheapest

    with Session(spec) as session:
        note(f"compare on {session.describe()}")
        with _progress_bar(args, "compare", "cell", 0) as bar:
            rows, about = cluster_sweeps.compare(session, bundle, scene.with_camera(camera), settings,
                                                 args.sphere_path, Progress(bar), exclusive=args.exclusive_timing)
    header = (f"Scene `{scene.name}`, {camera.width} x {camera.height}, zooms "
              f"{', '.join(f'{z:g}' for z in settings.zooms)}; {about} {datetime.date.today()}.")
    target = cheapest(rows, args.target_error) if args.target_error is not None else None
    with staged_folder(out) as stage:
        written = write_all(rows, stage, header, target, columns=COLUMNS + cluster_sweeps.CLUSTER_COLUMNS)
    print(f"wrote {len(written)} files to {out} ({len(rows)} rows)", file=sys.stderr)
    return 0


def cmd_composite(args) -> int:
    from .composite import check_output, composite, composite_samples, read_plate
    from .images import write_frame

    out = check_output(args.output)
    scene, camera = _scene_and_camera(args)
    plate = read_plate(args.plate, camera, args.plate_depth)
    renderer = _renderer(args)
    if camera.samples > 1:
        color, z, ours = composite_samples(renderer, scene, plate, camera, args.plate_depth)
    else:
        color, z, ours = composite(plate, renderer.render(scene, camera), camera, args.plate_depth)
    write_frame(out, color, z)
    print(f"wrote {out} ({camera.width}x{camera.height}; GPU Objects nearer than the plate at "
          f"{int(ours.sum())} of {ours.size} pixels; Z as the plate's: {args.plate_depth})", file=sys.stderr)
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line, like every other bad input."""

    def error(self, message):
        self.exit(2, f"gpuobjects: error: {message} (see: {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="gpuobjects", formatter_class=argparse.RawDescriptionHelpFormatter,
                     description="Ray-cast GPU Objects (quadrics, planar shapes, CSG, tori, superquadrics, implicit "
                                 "surfaces, sets of millions)\nper pixel with their exact depth beside polygon meshes, "
                                 "and measure them against their tessellations.",
                     epilog="Exit status: 0 success, 2 bad input (one line on stderr), 1 internal failure (GL "
                            "context, shader),\n130 interrupted. The scene format: docs/scene-format.md; every "
                            "command: docs/cli.md.")
    sub = parser.add_subparsers(dest="command", required=True)

    def cluster_args(p, timing=False):
        p.add_argument("--workers", type=int, metavar="N",
                       help="run the sweep's cells on a local Dask cluster of N processes, each with its own GL "
                            "context (docs/cluster.md)")
        p.add_argument("--scheduler", metavar="ADDRESS",
                       help="run the sweep's cells on a running Dask cluster, e.g. tcp://10.0.0.5:8786 "
                            "(dask scheduler; dask worker ADDRESS --nthreads 1 on each GPU; docs/cluster.md)")
        if timing:
            p.add_argument("--exclusive-timing", action="store_true",
                           help="with --workers or --scheduler: after the sweep, time every cell again with its "
                                "host running nothing else of the sweep (a serial run always times so)")

    def scene_args(p):
        p.add_argument("scene", nargs="?", help="scene file: TOML, or a USD stage (.usda, .usdc, .usd, .usdz); "
                       "default: the embedded mixed_occlusion scene")
        p.add_argument("--camera", metavar="PRIM", help="USD stages: the camera prim to look through, e.g. "
                       "/World/Cam (default: the render settings' camera, else the stage's first, else one "
                       "framing the stage)")
        p.add_argument("--time", type=float, metavar="CODE", help="USD stages: the time code animated attributes "
                       "are read at (default: the stage's start time code, else its earliest samples)")
        p.add_argument("--width", type=int, help="override the scene's width in pixels")
        p.add_argument("--height", type=int, help="override the scene's height in pixels")
        p.add_argument("--samples", type=int, metavar="N",
                       help="rays per pixel, overriding the scene's [camera] samples: 1, or a multisample "
                            "count of the GL context (4 on llvmpipe); colour antialiased, Z and ids the pixel "
                            "centre's")
        p.add_argument("--sphere-path", choices=Renderer.SPHERE_PATHS, default="auto",
                       help="how sphere sets are drawn: instanced quads, one point per sphere (quads where "
                            "GL would not draw the point whole), the compute splat path (GL 4.3), or auto "
                            "(splat from 4,096 spheres where available, a frame of tiny or wide spheres by points; "
                            "points from 256, else quads)")
        p.add_argument("--set-path", choices=Renderer.SET_PATHS, default="auto",
                       help="how cylinder and ellipsoid sets are drawn: instanced bounds (quads), the compute "
                            "splat path (GL 4.3), or auto (splat for a frame of a set of 16,384 members or more "
                            "that is dense on screen by the frame's estimated overdraw, else quads)")

    render = sub.add_parser("render", help="render one frame headless to PNG (sRGB) or EXR (RGBA + Z)")
    scene_args(render)
    render.add_argument("-o", "--output", required=True, help="output image (.png, .jpg or .exr)")
    render.set_defaults(func=cmd_render)

    export = sub.add_parser("export", help="write the scene as a USD stage: implicit prims where USD has them, "
                                           "meshes for the kinds it lacks (docs/usd.md)")
    scene_args(export)
    export.add_argument("-o", "--output", required=True, help="output stage (.usda, .usdc or .usd)")
    export.add_argument("--target-error", type=float, default=0.5, metavar="PX",
                        help="the kinds USD lacks are written as the coarsest mesh level whose geometric error is "
                             "within PX pixels at the scene's camera (default 0.5)")
    export.set_defaults(func=cmd_export)

    bench = sub.add_parser("bench", help="frame-time statistics (median of N after warm-up)")
    scene_args(bench)
    bench.add_argument("--frames", type=int, default=20)
    bench.add_argument("--warmup", type=int, default=3)
    bench.add_argument("--orbit", type=float, default=0.0, metavar="DEGREES",
                       help="turn the eye this many degrees about the target every frame, warm-up included "
                            "(default 0: the scene's camera throughout); what the splat path keeps from the "
                            "last frame is measured as it fares under motion")
    bench.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    bench.set_defaults(func=cmd_bench)

    compare = sub.add_parser("compare", help="the tessellation sweep: procedural vs mesh levels, error and cost")
    scene_args(compare)
    compare.add_argument("-o", "--output", required=True, help="output folder (created if missing)")
    compare.add_argument("--zooms", default="1,10,100,1000,10000",
                         help="magnifications into a silhouette point, comma-separated (default 1,10,100,1000,10000)")
    compare.add_argument("--target-error", type=float, help="pixels: report the cheapest mesh level meeting it")
    compare.add_argument("--frames", type=int, default=10, help="timed frames per measurement (median)")
    compare.add_argument("--max-triangles", type=int, default=1_400_000, help="skip mesh levels above this")
    compare.add_argument("--no-decimation", action="store_true", help="leave out the fast-simplification family")
    compare.add_argument("--no-pyrender", action="store_true", help="do not time the meshes through pyrender")
    compare.add_argument("--progress", action="store_true", help="show progress even when stderr is not a terminal")
    cluster_args(compare, timing=True)
    compare.set_defaults(func=cmd_compare)

    zoom = sub.add_parser("zoom", help="the resolution-independence demo: procedural vs mesh levels vs a texture")
    scene_args(zoom)
    zoom.add_argument("-o", "--output", required=True, help="output folder (created if missing)")
    zoom.add_argument("--zooms", default="1,10,100,1000,10000", help="zoom factors, comma separated (>= 1)")
    zoom.add_argument("--levels", default="100,500,2000,30000",
                      help="mesh levels as triangle budgets (the nearest subdivision level each); '' for none")
    zoom.add_argument("--at", help="zoom into the hit under pixel X,Y (from the top left) instead of the silhouette; "
                      "a pixel in a shadowed light's shadow zooms into that shadow's edge, exact against maps "
                      "(docs/shadows.md)")
    zoom.add_argument("--frames", type=int, default=36, help="frames of the animated zoom")
    zoom.add_argument("--progress", action="store_true", help="show progress even when stderr is not a terminal")
    cluster_args(zoom)
    zoom.set_defaults(func=cmd_zoom)

    comp = sub.add_parser("composite", help="render the scene's GPU Objects over an RGBA + Z plate from any "
                                             "renderer, keeping the nearer per pixel")
    comp.add_argument("plate", help="the plate: an image with R, G, B, [A] and Z (or '*.Z') channels, e.g. EXR")
    scene_args(comp)
    comp.add_argument("-o", "--output", required=True, help="output EXR (RGBA + Z, Z in the plate's convention)")
    comp.add_argument("--plate-depth", choices=("camera", "distance", "ndc"), default="camera",
                      help="the plate's Z: camera-space depth (default), distance to the eye along the ray, "
                           "or OpenGL window depth in [0, 1] with the scene's near/far")
    comp.set_defaults(func=cmd_composite)

    view = sub.add_parser("view", help="an interactive window: orbit, pan, zoom, switch procedural / mesh levels")
    scene_args(view)
    view.add_argument("--levels", default="100,500,2000,30000", help="mesh levels to switch between (triangle budgets)")
    view.add_argument("--show", type=int, default=0, help="start on path N: 0 procedural, 1.. the mesh levels")
    view.add_argument("--zoom", type=float, default=1.0, help="start with the view narrowed this many times about "
                                                               "its centre (Shift + wheel, Z and X zoom in the window)")
    view.add_argument("--frames", type=int, help="draw N frames, then stop (for scripts)")
    view.add_argument("--screenshot", help="after the frames, save the window's pixels to this PNG")
    view.set_defaults(func=cmd_view)
    return parser


def main(argv=None) -> int:
    import warnings

    args = build_parser().parse_args(argv)
    try:
        with warnings.catch_warnings():
            # numpy's overflow and invalid-value warnings are the arithmetic of extreme input, which
            # is refused or drawn on its own terms; on a terminal they only bury the one line that says
            warnings.simplefilter("ignore", RuntimeWarning)
            return args.func(args)
    except InputError as exc:
        print(f"gpuobjects: error: {exc}", file=sys.stderr)
        return 2
    except GpuObjectsError as exc:
        print(f"gpuobjects: {exc}", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        print("gpuobjects: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
