"""The fuzzer: generated and mutated scene files, data files and command
lines through the real CLI. Every case must end in success (a complete
output) or exit 2 with one line naming the file; never a traceback, a hang
or an output file on failure.

``--fuzz-cases N`` sets the number of cases per test (default 200, derandomised
so CI runs the same cases; with ``--fuzz-cases`` the cases are random).
docs/robustness.md records the long runs and what they found.
"""

from __future__ import annotations

import copy
import gzip
import math
import re
import shutil
import signal
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gpuobjects import cli
from gpuobjects.resources import default_scene_path

SEEDS = ("mixed_occlusion", "sphere_set", "csg_classic", "gallery", "paper_fig5", "paper_fig6b", "zoom_ellipse",
         "implicit", "superquadrics", "shadows", "molecule_ball_and_stick")
INTERESTING = [0, -1, 1, 7, -0.0, 0.5, 1e-300, -1e-300, 1e300, -1e300, math.nan, math.inf, -math.inf,
               2 ** 63 - 1, -(2 ** 63), 1e20, "", "x", "sphere", "../../etc/passwd", True, False, [], [1.0],
               [1.0, 2.0], [math.nan, 0.0, 0.0], [1e300, 1e300, 1e300], [0.0, 0.0, 0.0], [[1.0, 0.0], [0.0]],
               {"a": 1}, [{"b": 2}], "ünïcødé", [1, "a", 2.0]]
KEYS = ["type", "radius", "center", "file", "material", "color", "eye", "target", "resolution", "near", "far",
        "count", "generate", "tree", "extra_key", "position", "direction", "intensity", "matrix", "bounds",
        "samples", "shadows", "ao", "colors", "expression", "exponents", "major", "minor", "bonds"]
HANG_SECONDS = 120


def fuzz_settings(request, share=1.0):
    """200 derandomised cases (CI), or ``--fuzz-cases N`` random ones."""
    n = request.config.getoption("--fuzz-cases")
    return settings(max_examples=max(20, int((n or 200) * share)), deadline=None, derandomize=n is None,
                    suppress_health_check=list(HealthCheck), database=None)


@pytest.fixture(scope="module")
def world(tmp_path_factory, renderer):
    """A copy of the shipped scenes (their data files resolve beside them), and
    point files of every loader format next to them."""
    root = tmp_path_factory.mktemp("fuzz")
    scenes = root / "scenes"
    shutil.copytree(default_scene_path().parent, scenes, ignore=shutil.ignore_patterns("*.py", "__pycache__"))
    rng = np.random.default_rng(0)
    points = rng.normal(size=(64, 3)) * 0.5
    np.save(scenes / "data" / "pts.npy", np.c_[points, np.full(64, 0.05)])
    (scenes / "data" / "pts.xyz").write_text("".join(f"{x} {y} {z} 0.05\n" for x, y, z in points))
    import trimesh

    trimesh.PointCloud(points).export(scenes / "data" / "pts.ply")
    with gzip.open(scenes / "data" / "adk_oplsaa.pdb.gz", "rt") as f:
        (scenes / "data" / "pts.pdb").write_text("".join(f.readlines()[:400]))
    return scenes


@pytest.fixture(scope="module")
def seeds(world):
    return {name: tomllib.loads((world / f"{name}.toml").read_text()) for name in SEEDS}


@pytest.fixture
def shared_renderer(monkeypatch, renderer):
    """The CLI's own code path, on the session's renderer (its compiled programs kept)."""
    monkeypatch.setattr(cli, "_renderer", lambda args: renderer)


class Hang(Exception):
    pass


def _alarm(signum, frame):
    raise Hang(f"a case ran longer than {HANG_SECONDS} s")


def run_cli(argv, capsys):
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(HANG_SECONDS)
    try:
        status = cli.main(argv)
    except SystemExit as exc:           # argparse
        status = exc.code
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    captured = capsys.readouterr()
    return status, captured.err


def check_outcome(status, err, out: Path, names):
    folder = out.parent
    assert "Traceback" not in err and "Warning" not in err, err
    assert status in (0, 2), (status, err)
    leftovers = [p.name for p in folder.iterdir() if p.name.startswith(f".{out.stem}")]
    assert not leftovers, leftovers
    if status == 0:
        assert out.is_file() and out.stat().st_size > 0
        out.unlink()
    else:
        lines = err.strip().splitlines()
        if len(lines) == 3:         # an implicit expression's refusal: the expression, a caret at the column
            assert lines[1].startswith("    ") and lines[2].strip() == "^" and "at column" in lines[0], err
            lines = lines[:1]
        assert len(lines) == 1 and lines[0].startswith("gpuobjects: error: "), err
        assert any(n in lines[0] for n in names), (names, err)
        assert not out.exists(), err
        return lines[0]


PLACE = re.compile(r"(invalid TOML|not UTF-8|camera|environment|light\[\d+\]|material\[\d+\]|object\[\d+\]|"
                   r"key '[^']+')")


def check_located(message):
    """A scene's error names where: the TOML syntax, or the table (camera, light[i],
    material[i], object[i] (type), environment) and the key where there is one."""
    assert PLACE.search(message), message


# -- mutations of parsed scenes ---------------------------------------------
def paths_of(value, prefix=()):
    """Every (path) to a value inside nested dicts and lists."""
    out = [prefix]
    if isinstance(value, dict):
        for k, v in value.items():
            out += paths_of(v, prefix + (k,))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += paths_of(v, prefix + (i,))
    return out


def parent_of(doc, path):
    node = doc
    for p in path[:-1]:
        node = node[p]
    return node


@st.composite
def mutated_scene(draw, seeds):
    name = draw(st.sampled_from(SEEDS))
    doc = copy.deepcopy(seeds[name])
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in paths_of(doc) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = parent_of(doc, path)
        op = draw(st.sampled_from(["set", "set", "set", "delete", "extra", "float"]))
        if op == "set":
            parent[path[-1]] = copy.deepcopy(draw(st.sampled_from(INTERESTING)))
        elif op == "float":
            parent[path[-1]] = draw(st.floats(allow_nan=True, allow_infinity=True))
        elif op == "delete":
            del parent[path[-1]]
        else:
            target = parent if isinstance(parent, dict) else doc
            target[draw(st.sampled_from(KEYS))] = copy.deepcopy(draw(st.sampled_from(INTERESTING)))
    try:
        text = tomli_w.dumps(doc)
    except (TypeError, ValueError):
        text = tomli_w.dumps(seeds[name])
    if draw(st.integers(0, 9)) == 0:        # text-level damage: truncation or stray bytes
        cut = draw(st.integers(0, len(text)))
        stray = draw(st.sampled_from(["", "[", "=", "\"", "]]", "\x00", "é"]))
        text = text[:cut] + stray + (text[cut:] if stray else "")
    return name, text, draw(st.sampled_from(["render", "render", "render", "export"]))


def test_mutated_scenes(world, seeds, shared_renderer, capsys, request):
    """Rendered, or exported as a USD stage that renders back wherever the scene itself renders."""
    @fuzz_settings(request)
    @given(case=mutated_scene(seeds))
    def one(case):
        name, text, command = case
        path = world / f"fuzz_{name}.toml"
        path.write_text(text, encoding="utf-8")
        out = world.parent / ("out.usda" if command == "export" else "out.png")
        out.unlink(missing_ok=True)             # a failed case's, not this one's
        status, err = run_cli([command, str(path), "-o", str(out), "--width", "8", "--height", "8"], capsys)
        if command == "export" and status == 0:     # the stage renders back where the scene renders
            back = world.parent / "back.png"
            size = ["--width", "8", "--height", "8"]
            again, err_again = run_cli(["render", str(out), "-o", str(back), *size], capsys)
            if again != 0:
                first, _ = run_cli(["render", str(path), "-o", str(back), *size], capsys)
                assert first != 0, (text, err_again)
            back.unlink(missing_ok=True)
        message = check_outcome(status, err, out, [path.name])
        if message:
            check_located(message)

    one()


# -- damaged data files --------------------------------------------------------
POINT_FILES = ("pts.npy", "pts.xyz", "pts.ply", "pts.pdb", "helix.npy", "adk_oplsaa.pdb.gz")


@st.composite
def damaged_data(draw):
    name = draw(st.sampled_from(POINT_FILES))
    op = draw(st.sampled_from(["truncate", "flip", "garbage", "empty"]))
    return name, op, draw(st.floats(0.0, 1.0)), draw(st.integers(0, 2 ** 32 - 1))


def damage(data: bytes, op: str, where: float, rng) -> bytes:
    """``data`` truncated at ``where`` (a fraction of it), with 8 bytes flipped, with 64 bytes of
    garbage inserted there, or empty."""
    cut = int(where * len(data))
    if op == "truncate":
        return data[:cut]
    if op == "flip":
        b = bytearray(data)
        for i in rng.integers(0, len(b), size=8):
            b[i] ^= int(rng.integers(1, 256))
        return bytes(b)
    if op == "garbage":
        return data[:cut] + rng.bytes(64) + data[cut:]
    return b""


def test_damaged_point_files(world, shared_renderer, capsys, request):
    @fuzz_settings(request)
    @given(case=damaged_data())
    def one(case):
        name, op, where, seed = case
        data = damage((world / "data" / name).read_bytes(), op, where, np.random.default_rng(seed))
        damaged = world / "data" / f"damaged_{name}"
        damaged.write_bytes(data)
        scene = world / "fuzz_points.toml"
        scene.write_text(f"""[camera]\neye = [0.0, 0.0, 6.0]\ntarget = [0.0, 0.0, 0.0]\n
[[object]]\ntype = "spheres"\nfile = "data/{damaged.name}"\nradius = 0.05\n""")
        out = world.parent / "out.png"
        status, err = run_cli(["render", str(scene), "-o", str(out), "--width", "8", "--height", "8"], capsys)
        check_outcome(status, err, out, [damaged.name, scene.name])

    one()


# -- command lines ---------------------------------------------------------------
OPTIONS = ["--width", "--height", "--frames", "--warmup", "--zooms", "--levels", "--at", "--sphere-path",
           "--plate-depth", "--max-triangles", "--target-error", "--show", "-o", "--samples", "--set-path",
           "--camera", "--time", "--orbit"]
VALUES = ["0", "-3", "8", "abc", "1e400", "nan", "", "1,2", "auto", "splat", "camera", ",", "9" * 30, "/dev/null/x"]


@st.composite
def command_line(draw, world):
    command = draw(st.sampled_from(["render", "export", "bench", "zoom", "compare", "composite", "view", "nothing"]))
    argv = [command]
    if command == "composite":
        argv.append(draw(st.sampled_from(["plate.exr", str(world / "mixed_occlusion.toml")])))
    argv.append(str(world / draw(st.sampled_from(["csg_classic.toml", "stage.usda", "missing.toml", "data/pts.npy"]))))
    for _ in range(draw(st.integers(0, 4))):
        argv += [draw(st.sampled_from(OPTIONS)), draw(st.sampled_from(VALUES))]
    return argv


def test_command_lines(world, shared_renderer, capsys, request, monkeypatch):
    """Bad options end in exit 2 and one line, argparse's own errors included;
    each command is stopped by a bad option before any long work."""
    monkeypatch.delenv("DISPLAY", raising=False)        # `view` must refuse, not open a window

    @fuzz_settings(request, share=0.25)
    @given(argv=command_line(world))
    def one(argv):
        if argv[0] in ("zoom", "compare"):
            argv = argv + ["--width", "0"]
        elif argv[0] == "bench":
            argv = argv + ["--frames", "0"]
        status, err = run_cli(argv, capsys)
        assert "Traceback" not in err, err
        assert status == 2, (argv, status, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("gpuobjects: error: "), (argv, err)

    one()


# -- damaged plates (`composite`) ---------------------------------------------------
@pytest.fixture(scope="module")
def plate(world, renderer):
    from gpuobjects.images import write_frame
    from gpuobjects.scene import load_scene

    scene = load_scene(world / "csg_classic.toml")
    camera = scene.camera.with_resolution(32, 32)
    frame = renderer.render(scene, camera)
    return write_frame(world / "plate.exr", frame.color, frame.depth).read_bytes()


def test_damaged_plates(world, plate, shared_renderer, capsys, request):
    @fuzz_settings(request, share=0.25)
    @given(case=damaged_data())
    def one(case):
        _, op, where, seed = case
        data = damage(plate, op, where, np.random.default_rng(seed))
        damaged = world / "damaged_plate.exr"
        damaged.write_bytes(data)
        out = world.parent / "out.exr"
        status, err = run_cli(["composite", str(damaged), str(world / "csg_classic.toml"), "-o", str(out),
                               "--width", "32", "--height", "32"], capsys)
        check_outcome(status, err, out, [damaged.name])

    one()


# -- damaged USD stages ---------------------------------------------------------------
NUMBER = re.compile(rb"(?<![\w.])-?\d+(\.\d+)?(e-?\d+)?(?![\w.])")
USD_VALUES = [b"nan", b"inf", b"-inf", b"1e300", b"-1e300", b"1e-300", b"1e39", b"0", b"-1", b"-0.5", b"7"]
PRIM_TYPE = re.compile(rb"(?<=def )[A-Za-z]+(?= )")
USD_TYPES = [b"Sphere", b"Cube", b"Cylinder", b"Cylinder_1", b"Cone", b"Capsule", b"Capsule_1", b"Plane", b"Points",
             b"PointInstancer", b"Mesh", b"Camera", b"Xform", b"Scope", b"Material", b"Shader", b"DomeLight",
             b"DistantLight", b"SphereLight", b"RectLight", b"BasisCurves", b"NoSuchSchema"]


@st.composite
def damaged_stage(draw):
    op = draw(st.sampled_from(["numbers", "numbers", "types", "lines", "truncate", "flip", "garbage", "empty"]))
    return op, draw(st.floats(0.0, 1.0)), draw(st.integers(0, 2 ** 32 - 1))


def test_damaged_stages(world, shared_renderer, capsys, request):
    """The shipped USD stage with its numbers replaced (NaN, inf, 1e300, negative sizes), prims
    turned into other schemas, lines deleted, or truncated, with bytes flipped or garbage
    inserted: drawn, or refused in one line naming it."""
    stage = (world / "stage.usda").read_bytes()
    spans = [m.span() for m in NUMBER.finditer(stage)]

    @fuzz_settings(request, share=0.25)
    @given(case=damaged_stage())
    def one(case):
        op, where, seed = case
        rng = np.random.default_rng(seed)
        if op == "numbers":
            data = bytearray(stage)
            for i in sorted(rng.choice(len(spans), size=int(rng.integers(1, 4)), replace=False), reverse=True):
                a, b = spans[i]
                data[a:b] = USD_VALUES[int(rng.integers(len(USD_VALUES)))]
            data = bytes(data)
        elif op == "types":         # a prim of another schema keeps the attributes it had
            data = bytearray(stage)
            found = [m.span() for m in PRIM_TYPE.finditer(stage)]
            for i in sorted(rng.choice(len(found), size=int(rng.integers(1, 3)), replace=False), reverse=True):
                a, b = found[i]
                data[a:b] = USD_TYPES[int(rng.integers(len(USD_TYPES)))]
            data = bytes(data)
        elif op == "lines":         # an attribute, a connection, a brace or a metadata line gone
            lines = stage.split(b"\n")
            for i in sorted(rng.choice(len(lines), size=int(rng.integers(1, 4)), replace=False), reverse=True):
                del lines[i]
            data = b"\n".join(lines)
        else:
            data = damage(stage, op, where, rng)
        damaged = world / "damaged_stage.usda"
        damaged.write_bytes(data)
        out = world.parent / "out.png"
        status, err = run_cli(["render", str(damaged), "-o", str(out), "--width", "8", "--height", "8"], capsys)
        check_outcome(status, err, out, [damaged.name])

    one()
