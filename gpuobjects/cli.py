"""The ``gpuobjects`` command line.

Exit status: 0 success, 2 bad input (one line on stderr, no traceback),
1 internal failure (GL context, shader), 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

from .errors import GpuObjectsError, InputError
from .resources import default_scene_path


def _scene_and_camera(args):
    from .scene import load_scene

    path = Path(args.scene) if args.scene else default_scene_path()
    scene = load_scene(path)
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
    return scene, camera


def cmd_render(args) -> int:
    from .gl.renderer import Renderer
    from .images import check_output_path, write_frame

    out = check_output_path(args.output)
    scene, camera = _scene_and_camera(args)
    frame = Renderer().render(scene, camera)
    write_frame(out, frame.color, frame.depth)
    print(f"wrote {out} ({camera.width}x{camera.height}, {len(scene.objects)} objects)", file=sys.stderr)
    return 0


def cmd_bench(args) -> int:
    from .gl.renderer import Renderer

    if args.frames < 1 or args.warmup < 0:
        raise InputError("--frames must be >= 1 and --warmup >= 0")
    scene, camera = _scene_and_camera(args)
    t0 = time.perf_counter()
    renderer = Renderer()
    gpu_scene = renderer.prepare(scene)
    target = renderer.target(camera.width, camera.height)
    renderer.draw(gpu_scene, camera, target)
    renderer.ctx.finish()
    first_frame_ms = (time.perf_counter() - t0) * 1e3
    for _ in range(args.warmup):
        renderer.draw(gpu_scene, camera, target)
    renderer.ctx.finish()
    # Wall clock around draw + glFinish: on llvmpipe GL time queries end
    # before the deferred rasterisation runs, so they would under-report.
    times = []
    for _ in range(args.frames):
        start = time.perf_counter()
        renderer.draw(gpu_scene, camera, target)
        renderer.ctx.finish()
        times.append((time.perf_counter() - start) * 1e3)
    result = {
        "scene": str(scene.path),
        "width": camera.width,
        "height": camera.height,
        "frames": args.frames,
        "warmup": args.warmup,
        "median_ms": statistics.median(times),
        "min_ms": min(times),
        "max_ms": max(times),
        "fps": 1e3 / statistics.median(times),
        "first_frame_ms": first_frame_ms,
        "programs": len(renderer.programs),
        "memory_bytes": gpu_scene.memory_bytes(),
        "upload_bytes": gpu_scene.upload_bytes(),
        "depth_mode": renderer.depth_mode,
        "renderer": renderer.gl_renderer,
        "objects": scene.count_by_type(),
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{result['scene']}: {camera.width}x{camera.height}, median {result['median_ms']:.2f} ms "
              f"({result['fps']:.1f} fps), min {result['min_ms']:.2f}, max {result['max_ms']:.2f} ms over "
              f"{args.frames} frames on {result['renderer']}")
    gpu_scene.release()
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="gpuobjects", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    def scene_args(p):
        p.add_argument("scene", nargs="?", help="scene file (TOML); default: the embedded mixed_occlusion scene")
        p.add_argument("--width", type=int, help="override the scene's width in pixels")
        p.add_argument("--height", type=int, help="override the scene's height in pixels")

    render = sub.add_parser("render", help="render one frame headless to PNG (sRGB) or EXR (RGBA + Z)")
    scene_args(render)
    render.add_argument("-o", "--output", required=True, help="output image (.png, .jpg or .exr)")
    render.set_defaults(func=cmd_render)

    bench = sub.add_parser("bench", help="frame-time statistics (median of N after warm-up)")
    scene_args(bench)
    bench.add_argument("--frames", type=int, default=20)
    bench.add_argument("--warmup", type=int, default=3)
    bench.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    bench.set_defaults(func=cmd_bench)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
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
