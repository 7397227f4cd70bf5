"""Shader assembly from GLSL chunks, and a program cache.

``#include <dir/name.glsl>`` is resolved recursively against the shader
root, each chunk included once, an unknown name raising
:class:`ShaderError`. The source starts with ``#version`` and a generated
``#define`` prefix holding only the features asked for.

Feature tests are resolved by the assembler, so a program's source holds
only the code of the features it uses: ``#ifdef X``, ``#ifndef X`` and
``#if`` over ``defined(X)`` joined by ``||`` or ``&&`` (each optionally
negated) are decided from the prefix and the ``#define`` lines seen so far;
the lines of a branch not taken, and the chunks it includes, are left out.
Any other ``#if`` (``#if NUM_LIGHTS > 0``) is left to the GLSL preprocessor
with everything inside it. A macro continued over several lines (``\\`` at a
line's end) is joined into one, as GLSL 4.20 reads it: the GLSL of 3.30 to 4.10
has no line continuation. The assembler keeps,
for every line of the result, the chunk file and line it came from, so
compiler messages are mapped back to ``chunk file:line`` (no ``#line``
source numbers: Mesa ignores them in its messages).
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import moderngl
import numpy as np

from ..errors import ShaderError
from ..primitives import generated, implicit_expr
from . import two_float
from ..resources import shader_dir

GLSL_VERSION = "#version 330 core"
COMPUTE_VERSION = "#version 430 core"
"""Compute shaders and the storage buffers of the sphere set's splat path (GL 4.3)."""
PRECISE_VERSION = "#version 410 core"
"""Programs that cast in double (``PRECISE``: doubles GL 4.0, double vertex attributes GL 4.1)."""
_INCLUDE = re.compile(r'^\s*#\s*include\s+[<"]([^>"]+)[>"]\s*$')
_DEFINE_NAME = re.compile(r"^[A-Z_][A-Z0-9_]*$")
_DIRECTIVE = re.compile(r"^\s*#\s*(ifdef|ifndef|if|elif|else|endif|define|undef)\b\s*(.*?)\s*(//.*)?$")
_DEFINED = re.compile(r"^(!?)\s*defined\s*(?:\(\s*(\w+)\s*\)|\s(\w+))$")


def _logical_lines(text: str):
    """(line number, line) of a chunk with continued lines joined: a backslash ending a line
    joins the next to it, backslash and newline removed, before comments and directives are
    read (GLSL 4.20's rule; the GLSL of 3.30 to 4.10 has no line continuation, so an assembled
    program holds none). A joined line is numbered by its first."""
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        start, line = i + 1, lines[i]
        while line.endswith("\\") and i + 1 < len(lines):
            i += 1
            line = line[:-1] + lines[i]
        yield start, line
        i += 1


def _feature_test(expr: str, defined: set[str]):
    """Value of an ``#if`` expression over ``defined(X)`` terms, or None
    when it is anything else (then GLSL decides)."""
    for op, join in (("||", any), ("&&", all)):
        other = "&&" if op == "||" else "||"
        if other in expr:
            continue
        values = []
        for term in expr.split(op):
            m = _DEFINED.match(term.strip())
            if not m:
                return None
            name = m.group(2) or m.group(3)
            values.append((name in defined) != bool(m.group(1)))
        return join(values)
    return None


@dataclass(frozen=True)
class Source:
    """Assembled GLSL and, per line (1-based), the (chunk file, line) it came from."""

    text: str
    origins: tuple[tuple[str, int], ...]

    @property
    def chunks(self) -> tuple[str, ...]:
        """Chunk files in the order they were first included."""
        return tuple(dict.fromkeys(name for name, _ in self.origins if name != "<prefix>"))

    def explain(self, log: str) -> str:
        """Rewrite compiler locations ``S:L(C)`` (Mesa), ``S(L)`` (NVIDIA) or ``S:L:`` (glslang) as
        ``chunk:line``."""
        def mesa(m):
            return f"{self._where(int(m.group(2)))}:{m.group(3)}"

        def nvidia(m):
            return self._where(int(m.group(2)))

        def glslang(m):
            return f"{m.group(1)}{self._where(int(m.group(3)))}:"

        log = re.sub(r"\b(\d+):(\d+)\((\d+)\)", mesa, log)
        log = re.sub(r"^((?:ERROR|WARNING): )(\d+):(\d+):", glslang, log, flags=re.M)
        return re.sub(r"\b(\d+)\((\d+)\)(?= ?:)", nvidia, log)

    def _where(self, line: int) -> str:
        if 1 <= line <= len(self.origins):
            name, number = self.origins[line - 1]
            return f"{name}:{number}"
        return f"<line {line}>"


class ShaderLibrary:
    """Chunks under one root folder: ``root``, else ``$GPUOBJECTS_SHADERS`` (a
    folder of edited chunks, for shader work), else the shipped ``shaders/``;
    and the chunks generated from Python declarations (include names under
    ``generated/`` and ``layout/``: :mod:`gpuobjects.primitives.generated`)."""

    def __init__(self, root: Path | None = None, generated_chunk=generated.chunk):
        if root is None and os.environ.get("GPUOBJECTS_SHADERS"):
            root = Path(os.environ["GPUOBJECTS_SHADERS"])
        self.root = Path(root) if root is not None else shader_dir()
        self.generated_chunk = generated_chunk

    def text(self, name: str, stack=()) -> str:
        """The source of chunk ``name`` (generated or read); ShaderError when there is none."""
        where = f" (included from {stack[-1]})" if stack else ""
        if name.startswith(generated.PREFIXES):
            text = self.generated_chunk(name)
            if text is None:
                raise ShaderError(f"unknown generated shader chunk <{name}>{where}")
            return text
        path = (self.root / name).resolve()
        if self.root.resolve() not in path.parents or not path.is_file():
            raise ShaderError(f"unknown shader chunk <{name}>{where}; looked in {self.root}")
        return path.read_text(encoding="utf-8")

    def assemble(self, entry: str, defines: dict | None = None, chunks: tuple[str, ...] = (),
                 version: str = GLSL_VERSION) -> Source:
        """``#version``, the define prefix, then ``chunks`` and ``entry`` with their includes."""
        defines = dict(defines or {})
        prefix = [version]
        for name in sorted(defines):
            if not _DEFINE_NAME.match(name):
                raise ShaderError(f"bad define name {name!r}")
            value = defines[name]
            prefix.append(f"#define {name}" if value is None or value is True else f"#define {name} {value}")
        origins = [("<prefix>", i + 1) for i in range(len(prefix))]
        body: list[str] = []
        seen: set[str] = set()
        defined = set(defines)
        # one chunk for every implicit one where a frame's exact shadows test implicit surfaces
        # (implicit_expr.SET_DEFINE): the occluders' expressions and the program's own, else each its own
        implicit_set = defines.get(implicit_expr.SET_DEFINE)
        redirect = lambda name: name  # noqa: E731
        if implicit_set is not None:
            merged = implicit_expr.set_chunk(implicit_set)
            own = [c for c in chunks if c.startswith(implicit_expr.PREFIX) and c != implicit_expr.SET_CHUNK]
            if own:
                merged = implicit_expr.union([merged, *own])
            redirect = lambda name: merged if name.startswith(implicit_expr.PREFIX) else name  # noqa: E731
        for name in (*chunks, entry):
            self._expand(redirect(name), body, origins, seen=seen, stack=(), defined=defined, redirect=redirect)
        return Source("\n".join(prefix + body) + "\n", tuple(origins))

    def _expand(self, name, out, origins, seen, stack, defined, redirect):
        if name in stack:
            raise ShaderError(f"include cycle: {' -> '.join(stack + (name,))}")
        if name in seen:
            return
        text = self.text(name, stack)
        seen.add(name)
        # One entry per open conditional: True/False (decided here: taken or
        # not, its directives dropped) or None (left to GLSL, kept verbatim).
        conditions: list[bool | None] = []
        for lineno, line in _logical_lines(text):
            active = all(c is not False for c in conditions)
            d = _DIRECTIVE.match(line)
            if d:
                kind, arg = d.group(1), d.group(2)
                if kind in ("ifdef", "ifndef", "if"):
                    if not active:
                        conditions.append(False)
                        continue
                    if kind == "if":
                        value = _feature_test(arg, defined)
                    else:
                        value = (arg.split()[0] in defined) == (kind == "ifdef") if arg else None
                    conditions.append(value)
                    if value is not None:
                        continue
                elif kind in ("else", "elif", "endif"):
                    if not conditions:
                        raise ShaderError(f"{name}:{lineno}: #{kind} without #if")
                    decided = conditions[-1]
                    outer_active = all(c is not False for c in conditions[:-1])
                    if kind == "endif":
                        conditions.pop()
                    elif decided is not None and kind == "elif":
                        raise ShaderError(f"{name}:{lineno}: #elif after a feature test; use #else and #if")
                    elif decided is not None:
                        conditions[-1] = (not decided) if outer_active else False
                    if decided is not None or not outer_active:
                        continue
                elif active and kind == "define" and arg:
                    defined.add(arg.split()[0].split("(")[0])
                elif active and kind == "undef" and arg:
                    defined.discard(arg.split()[0])
            if not active:
                continue
            m = _INCLUDE.match(line)
            if m:
                self._expand(redirect(m.group(1)), out, origins, seen, stack + (name,), defined, redirect)
            else:
                out.append(line)
                origins.append((name, lineno))
        if conditions:
            raise ShaderError(f"{name}: #if without #endif")


VALIDATE_ENV = "GPUOBJECTS_VALIDATE_GLSL"
"""Set to 1, every program a :class:`ProgramCache` builds is also checked by the Khronos
reference compiler, ``glslangValidator`` (Debian's glslang-tools), against the GLSL
specification of its ``#version``, and one it rejects raises :class:`ShaderError` naming the
chunk and line. llvmpipe accepts some GLSL that the specification (and a stricter driver) does
not; ``.ci/run`` sets this so the whole suite's programs are checked. A text that passed is
remembered for the process and, by its hash, under the temporary folder
(``gpuobjects-glsl-valid``), so the many processes of a test run check it once."""
_VALIDATED: set[tuple[str, str]] = set()
_VALIDATED_DIR = Path(tempfile.gettempdir()) / "gpuobjects-glsl-valid"


def validating() -> bool:
    return os.environ.get(VALIDATE_ENV, "") not in ("", "0")


def validate(source: Source, stage: str, name: str) -> None:
    """Check one assembled stage (``vert``, ``frag`` or ``comp``) with ``glslangValidator``;
    :class:`ShaderError` with its messages mapped to ``chunk:line`` where it is rejected.

    glslang reads ``precise`` only from GLSL 4.00 on, not from ``GL_ARB_gpu_shader5`` (which
    brings 4.00's gpu_shader5 features to the two-float programs, shaders/common/two_float.glsl),
    so a stage that enables the extension below 4.00 is checked as ``#version 400 core``, its
    line numbers unchanged."""
    text = source.text
    first, _, rest = text.partition("\n")
    if "#extension GL_ARB_gpu_shader5" in rest and int(first.split()[1]) < 400:
        text = "#version 400 core\n" + rest
    if (stage, text) in _VALIDATED:
        return
    # remembered across processes too (a test run's command-line processes build the same programs)
    seen = _VALIDATED_DIR / hashlib.sha256(f"{stage}\0{text}".encode()).hexdigest()
    if seen.exists():
        _VALIDATED.add((stage, text))
        return
    exe = shutil.which("glslangValidator")
    if exe is None:
        raise ShaderError(f"{VALIDATE_ENV} is set but glslangValidator is not on PATH "
                          "(Debian: apt-get install glslang-tools)")
    run = subprocess.run([exe, "--stdin", "-S", stage], input=text, capture_output=True, text=True)
    if run.returncode:
        log = "\n".join(line for line in (run.stdout + run.stderr).splitlines()
                        if line.startswith(("ERROR", "WARNING")))
        raise ShaderError(f"shader {name} is not valid GLSL by glslangValidator:\n{source.explain(log)}")
    _VALIDATED.add((stage, text))
    try:
        seen.parent.mkdir(exist_ok=True)
        seen.touch()
    except OSError:                     # a folder not ours to write: checked again next time
        pass


VERSION_NEEDS = {"SAMPLES": 400, "SHADOW_GATHER": 400, "PRECISE": 410, "SHADOW_PRECISE": 430, "OCC_SETS": 430}
"""The GLSL version a define's code needs: gl_SamplePosition and textureGather (GLSL 4.00),
double vertex attributes (4.10), a mesh's faces and the sphere sets' occluder grid in fragment
storage buffers (4.30)."""


def version_for(version: str, defines: dict) -> str:
    """``version`` raised to what ``defines`` need (:data:`VERSION_NEEDS`)."""
    number = int(version.split()[1])
    need = max([number] + [v for k, v in VERSION_NEEDS.items() if k in defines])
    return version if need == number else f"#version {need} core"


class ProgramCache:
    """Programs keyed by (vertex entry, fragment entry, leading chunks, sorted defines) for one context.

    ``chunks`` are included before each entry: a generic pass (e.g.
    ``passes/primitive.frag``) gets the one primitive it draws that way, so a
    program holds only the code its object needs.
    """

    def __init__(self, ctx: moderngl.Context, library: ShaderLibrary | None = None):
        self.ctx = ctx
        self.library = library or ShaderLibrary()
        self._programs: dict[tuple, "Program"] = {}

    def __len__(self):
        return len(self._programs)

    def __iter__(self):
        """The programs built so far (each variant once)."""
        return iter(list(self._programs.values()))

    def get(self, vertex: str, fragment: str, defines: dict | None = None,
            chunks: tuple[str, ...] = (), version: str = GLSL_VERSION,
            fragment_defines: dict | None = None, geometry: str | None = None) -> "Program":
        """The program of these entry points, leading chunks and defines; ``fragment_defines``
        are added to the fragment stage's only (``PRECISE`` for a pass whose vertex stage
        stays float); ``geometry``: a geometry stage between them, with ``defines``."""
        defines = dict(defines or {})
        extra = dict(fragment_defines or {})
        if "TWO_FLOAT" in defines or "TWO_FLOAT" in extra:
            # the double variant rewritten onto floats: both stages (in defines), or the fragment's
            (defines if "TWO_FLOAT" in defines else extra)["PRECISE"] = None
            version = version_for(version, {k: v for k, v in {**defines, **extra}.items()
                                            if k not in ("PRECISE", "TWO_FLOAT")})
        else:
            version = version_for(version, {**defines, **extra})
        key = (vertex, fragment, tuple(chunks), tuple(sorted((k, str(v)) for k, v in defines.items())), version,
               tuple(sorted((k, str(v)) for k, v in extra.items())), geometry)
        program = self._programs.get(key)
        if program is None:
            program = self._programs[key] = self._build(vertex, fragment, defines, tuple(chunks), version, extra,
                                                        geometry)
        return program

    def compute(self, entry: str, defines: dict | None = None, chunks: tuple[str, ...] = ()) -> "Program":
        """A compute program (GLSL 4.30), cached like the others."""
        defines = dict(defines or {})
        key = (entry, None, tuple(chunks), tuple(sorted((k, str(v)) for k, v in defines.items())), COMPUTE_VERSION)
        program = self._programs.get(key)
        if program is None:
            source = self.library.assemble(entry, defines, tuple(chunks), version=COMPUTE_VERSION)
            try:
                shader = self.ctx.compute_shader(source.text)
            except moderngl.Error as exc:
                raise ShaderError(f"shader {entry} failed to compile:\n{source.explain(str(exc))}") from None
            if validating():
                validate(source, "comp", entry)
            program = self._programs[key] = Program(shader, source.text, key_defines=defines)
        return program

    def _build(self, vertex, fragment, defines, chunks=(), version=GLSL_VERSION, fragment_defines=None,
               geometry=None) -> "Program":
        vs = self.library.assemble(vertex, defines, chunks, version)
        fs = self.library.assemble(fragment, {**defines, **(fragment_defines or {})}, chunks, version)
        gs = None if geometry is None else self.library.assemble(geometry, defines, chunks, version)
        # A stage of the two-float variant is the double variant's, translated
        # (gpuobjects/gl/two_float.py); its compile errors name the translated lines.
        if "TWO_FLOAT" in defines:
            vs = self._two_float(vs, version)
        if "TWO_FLOAT" in defines or "TWO_FLOAT" in (fragment_defines or {}):
            fs = self._two_float(fs, version)
        try:
            prog = self.ctx.program(vertex_shader=vs.text, fragment_shader=fs.text,
                                    geometry_shader=None if gs is None else gs.text)
        except moderngl.Error as exc:
            log = str(exc)
            head = log.split("=====")[0]
            stage, source = (vertex, vs) if "vertex_shader" in head else \
                (geometry, gs) if "geometry_shader" in head else (fragment, fs)
            raise ShaderError(f"shader {stage} failed to compile:\n{source.explain(log)}") from None
        if validating():
            validate(vs, "vert", vertex)
            if gs is not None:
                validate(gs, "geom", geometry)
            validate(fs, "frag", fragment)
        return Program(prog, vs.text + (gs.text if gs is not None else "") + fs.text,
                       key_defines={**defines, **(fragment_defines or {})})

    def _two_float(self, source: Source, version: str) -> Source:
        library = "\n".join(line for _, line in _logical_lines(self.library.text("common/two_float.glsl")))
        text = two_float.translate(source.text, library, version)
        return Source(text, tuple(("<two-float>", i + 1) for i in range(text.count("\n"))))

    def release(self):
        for program in self._programs.values():
            program.prog.release()
        self._programs.clear()


class Program:
    """A linked program whose uniform setter refuses misspelt names."""

    def __init__(self, prog: moderngl.Program, source: str, key_defines: dict):
        self.prog = prog
        self.source = source
        self.defines = key_defines
        # Names declared in the source, read once: a uniform the compiler
        # removed as unused is set silently, an undeclared one raises.
        self.declared = frozenset(re.findall(r"\buniform\s+\w+\s+(\w+)", source))
        # moderngl's programs have no __contains__: ``name in prog`` walks every member
        self.members = {name: prog[name] for name in prog}

    def set(self, **values) -> None:
        """Set uniforms by name.

        numpy arrays are written as float32 (int32 for integer arrays) in C
        order, and any value of a double uniform as float64: pass matrices
        through :func:`gl_matrix` (column-major; :func:`gl_matrix64` for doubles). A name
        the program lacks raises, unless the name is declared in the source
        (then the compiler removed it as unused, which is fine).
        """
        for name, value in values.items():
            uniform = self.members.get(name)
            if uniform is None and (f"{name}_hi" in self.members or f"{name}_hi" in self.declared):
                # a double uniform of the two-float variant: its float64 value as float heads and tails
                hi, lo = two_float.split(value)
                self.set(**{f"{name}_hi": hi, f"{name}_lo": lo})
                continue
            if uniform is not None:
                if getattr(uniform, "fmt", "").endswith("d"):      # a double uniform: float64 as given
                    value = np.asarray(value, dtype=np.float64)
                    if value.ndim == 2 and value.shape[1] == uniform.dimension and uniform.array_length < len(value):
                        value = value[:uniform.array_length]
                    uniform.write(np.ascontiguousarray(value).tobytes())
                elif hasattr(value, "dtype"):
                    kind = "i4" if value.dtype.kind in "iub" else "f4"
                    if value.ndim == 2 and value.shape[1] == uniform.dimension and uniform.array_length < len(value):
                        # the linker trims an array to the elements the code reads
                        value = value[:uniform.array_length]
                    uniform.write(np.ascontiguousarray(value, dtype=kind).tobytes())
                else:
                    uniform.value = value
            elif name not in self.declared:
                raise ShaderError(f"no uniform named {name!r} in the program")


def gl_matrix(m) -> np.ndarray:
    """A float64 (n, n) matrix as float32 in OpenGL's column-major order."""
    return np.ascontiguousarray(np.asarray(m, dtype=np.float64).T, dtype=np.float32)


def gl_matrix64(m) -> np.ndarray:
    """A float64 (n, n) matrix in OpenGL's column-major order, kept float64 (double uniforms)."""
    return np.ascontiguousarray(np.asarray(m, dtype=np.float64).T)
