"""The two-float variant of a program: its double variant's GLSL, rewritten onto floats.

A context without doubles (the GL 3.3 floor: no ``ARB_gpu_shader_fp64``) cannot
run the double variant (``PRECISE``, shaders/common/real.glsl) that a zoomed
object needs. Its hit code is written once, in ``real`` types with GLSL's
operators; GLSL has no operator overloading, so a "double-float" copy written
by hand would be a third copy of every kind. This module writes it instead: it
parses the assembled double source (a C-like subset of GLSL: structs,
functions, declarations, statements, expressions), types every expression,
and rewrites each one of double type onto the two-float functions of
shaders/common/two_float.glsl (``double`` -> ``vec2`` hi + lo, ``dvecN`` ->
``matNx2``, ``dmatN`` -> ``df_matN``; ``a + b`` -> ``df_add(a, b)``, ``a < b`` ->
``df_lt(a, b)``, ``sqrt``, ``length``... -> ``df_sqrt``, ``df_length``...). Double
uniforms become two float uniforms, ``<name>_hi`` and ``<name>_lo``, that
:meth:`gpuobjects.gl.shaders.Program.set` fills from float64 values; a double
uniform block's array likewise (``gpuobjects.gl.passes.CsgPass``). Float code
is written back as it was. What the rewriting cannot do (a double builtin with
no two-float version, a literal beyond float's range) raises
:class:`~gpuobjects.errors.ShaderError` naming it, never a wrong program.
docs/precision.md says where the variant runs and what it holds.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import ShaderError

TWO_FLOAT_VERSION = "#version 330 core"

# ---------------------------------------------------------------- preprocessing

_TOKEN = re.compile(r"""
    (?P<ws>\s+)
  | (?P<num>0[xX][0-9a-fA-F]+[uU]?|(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?(?:lf|LF|f|F|u|U)?)
  | (?P<id>[A-Za-z_]\w*)
  | (?P<op><<=|>>=|\+\+|--|\+=|-=|\*=|/=|%=|&=|\|=|\^=|==|!=|<=|>=|&&|\|\||\^\^|<<|>>|[-+*/%<>=!&|^~?:;,.(){}\[\]\#])
""", re.X)


def _tokens(text: str) -> list[tuple[str, str]]:
    out, pos = [], 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m:
            raise ShaderError(f"two-float: cannot read {text[pos:pos + 30]!r}")
        pos = m.end()
        if m.lastgroup != "ws":
            out.append((m.lastgroup, m.group()))
    return out


@dataclass
class _Macro:
    params: list[str] | None
    body: list[tuple[str, str]]


def _expand(toks, macros, hide=frozenset()):
    out, i = [], 0
    while i < len(toks):
        kind, value = toks[i]
        macro = macros.get(value) if kind == "id" and value not in hide else None
        if macro is None:
            out.append(toks[i])
            i += 1
            continue
        if macro.params is None:
            out += _expand(macro.body, macros, hide | {value})
            i += 1
            continue
        if i + 1 >= len(toks) or toks[i + 1] != ("op", "("):
            out.append(toks[i])
            i += 1
            continue
        args, depth, j = [[]], 0, i + 2
        while True:
            if j >= len(toks):
                raise ShaderError(f"two-float: macro {value} not closed on its line")
            t = toks[j]
            if t == ("op", ")") and depth == 0:
                break
            depth += {"(": 1, ")": -1}.get(t[1], 0) if t[0] == "op" else 0
            if t == ("op", ",") and depth == 0:
                args.append([])
            else:
                args[-1].append(t)
            j += 1
        if not macro.params and args == [[]]:
            args = []
        body = []
        for t in macro.body:
            if t[0] == "id" and t[1] in macro.params:
                body += _expand(args[macro.params.index(t[1])], macros, hide)
            else:
                body.append(t)
        out += _expand(body, macros, hide | {value})
        i = j + 1
    return out


def _condition(expr: str, macros) -> bool:
    expr = re.sub(r"\bdefined\s*\(\s*(\w+)\s*\)|\bdefined\s+(\w+)",
                  lambda m: "1" if (m.group(1) or m.group(2)) in macros else "0", expr)
    text = " ".join(v for _, v in _expand(_tokens(expr), macros))
    text = text.replace("&&", " and ").replace("||", " or ").replace("!", " not ").replace("not =", "!=")
    text = re.sub(r"\b[A-Za-z_]\w*\b", lambda m: m.group() if m.group() in ("and", "or", "not") else "0", text)
    try:
        return bool(eval(text, {"__builtins__": {}}))     # integers and operators only (names are 0)
    except Exception as exc:
        raise ShaderError(f"two-float: cannot decide #if {expr}: {exc}") from None


def preprocess(source: str) -> tuple[list[str], list[tuple[str, str]]]:
    """The ``#extension`` lines and the macro-expanded tokens of a GLSL source."""
    source = re.sub(r"/\*.*?\*/", " ", source, flags=re.S)
    source = re.sub(r"//[^\n]*", "", source)
    source = source.replace("\\\n", " ")
    macros: dict[str, _Macro] = {}
    extensions, toks, stack = [], [], []
    for line in source.splitlines():
        s = line.strip()
        active = all(stack)
        if s.startswith("#"):
            word, _, rest = s[1:].strip().partition(" ")
            rest = rest.strip()
            if word in ("if", "ifdef", "ifndef"):
                if not active:
                    stack.append(False)
                elif word == "if":
                    stack.append(_condition(rest, macros))
                else:
                    stack.append((rest.split()[0] in macros) == (word == "ifdef"))
                continue
            if word in ("else", "elif", "endif"):
                if word == "endif":
                    stack.pop()
                elif word == "else":
                    stack[-1] = not stack[-1] and all(stack[:-1])
                else:
                    raise ShaderError("two-float: #elif is not read")
                continue
            if not active:
                continue
            if word == "define":
                m = re.match(r"(\w+)(\(([^)]*)\))?\s*(.*)$", rest)
                params = None if m.group(2) is None else [p.strip() for p in m.group(3).split(",") if p.strip()]
                macros[m.group(1)] = _Macro(params, _tokens(m.group(4)))
            elif word == "undef":
                macros.pop(rest.split()[0], None)
            elif word == "extension":
                extensions.append(s)
            continue
        if active and s:
            toks += _expand(_tokens(s), macros)
    return extensions, toks


# ---------------------------------------------------------------- types

_SCALARS = ("bool", "int", "uint", "float", "double")
_VEC_PREFIX = {"vec": "float", "dvec": "double", "ivec": "int", "uvec": "uint", "bvec": "bool"}
_PREFIX_OF = {v: k for k, v in _VEC_PREFIX.items()}
_RANK = {"bool": 0, "int": 1, "uint": 2, "float": 3, "double": 4}


@dataclass(frozen=True)
class Ty:
    base: str
    array: str | None = None        # the size's source, for arrays

    @property
    def element(self) -> "Ty":
        return Ty(self.base)


UNKNOWN = Ty("?")


def _shape(base: str):
    """(component type, vector size or 0, matrix columns or 0) of a builtin type; None otherwise."""
    if base in _SCALARS:
        return base, 0, 0
    m = re.fullmatch(r"(d?)mat(\d)(?:x(\d))?", base)
    if m:
        return ("double" if m.group(1) else "float"), int(m.group(3) or m.group(2)), int(m.group(2))
    m = re.fullmatch(r"(dvec|ivec|uvec|bvec|vec)(\d)", base)
    if m:
        return _VEC_PREFIX[m.group(1)], int(m.group(2)), 0
    return None


def _make(comp: str, size: int) -> str:
    return comp if size == 0 else f"{_PREFIX_OF[comp]}{size}"


def is_df(ty: Ty) -> bool:
    s = _shape(ty.base)
    return s is not None and s[0] == "double"


def out_type(base: str) -> str:
    """The two-float spelling of a type."""
    s = _shape(base)
    if s is None or s[0] != "double":
        return base
    comp, size, cols = s
    if cols:
        if cols != size or cols not in (3, 4):
            raise ShaderError(f"two-float: no {base} (only dmat3, dmat4)")
        return f"df_mat{cols}"
    return "vec2" if size == 0 else f"mat{size}x2"


def _float_literal(x: float) -> str:
    text = repr(float(x))
    if "inf" in text or "nan" in text:
        raise ShaderError(f"two-float: {x!r} is beyond float's range")
    return text if any(c in text for c in ".e") else text + ".0"


def df_literal(value: float, where: str = "") -> str:
    with np.errstate(over="ignore"):
        hi = np.float32(value)
    if not np.isfinite(hi) or (value != 0.0 and hi == 0.0):
        raise ShaderError(f"two-float: the literal {where or value!r} is beyond float's range; "
                          "give the chunk a TWO_FLOAT branch")
    lo = np.float32(value - float(hi))
    return f"vec2({_float_literal(float(hi))}, {_float_literal(float(lo))})"


def split(value) -> tuple[np.ndarray, np.ndarray]:
    """float64 values as their float32 heads and tails (hi + lo, the two-float uniform halves)."""
    value = np.asarray(value, dtype=np.float64)
    hi = value.astype(np.float32)
    lo = (value - hi.astype(np.float64)).astype(np.float32)
    return hi, lo


def split_attributes(rows: np.ndarray, layout: str, names) -> tuple[np.ndarray, str, tuple[str, ...]]:
    """Per-instance float64 ``rows`` of vertex ``layout`` (``"4f 4f"``: the double variant's
    attributes ``names``) as the two-float variant's: each attribute's heads, then its tails
    (``<name>_hi``, ``<name>_lo``), float32. Returns (rows, layout, names)."""
    widths = [int(f[:-1] or 1) for f in layout.split()]
    rows = np.asarray(rows, dtype=np.float64).reshape(len(rows), sum(widths))
    hi, lo = split(rows)
    parts, at = [], 0
    for w in widths:
        parts += [hi[:, at:at + w], lo[:, at:at + w]]
        at += w
    out = np.ascontiguousarray(np.concatenate(parts, axis=1), dtype=np.float32)
    return (out, " ".join(f"{w}f" for w in widths for _ in (0, 1)),
            tuple(f"{n}_{h}" for n in names for h in ("hi", "lo")))


# ---------------------------------------------------------------- builtins

_BUILTIN_VARS = {
    "gl_FragCoord": "vec4", "gl_FrontFacing": "bool", "gl_PointCoord": "vec2", "gl_SamplePosition": "vec2",
    "gl_SampleID": "int", "gl_FragDepth": "float", "gl_VertexID": "int", "gl_InstanceID": "int",
    "gl_Position": "vec4", "gl_PrimitiveID": "int", "gl_Layer": "int", "gl_PointSize": "float",
    "gl_GlobalInvocationID": "uvec3", "gl_LocalInvocationID": "uvec3", "gl_WorkGroupID": "uvec3",
    "gl_NumWorkGroups": "uvec3", "gl_LocalInvocationIndex": "uint",
}
_BUILTIN_ARRAYS = {"gl_SampleMaskIn": "int", "gl_SampleMask": "int", "gl_ClipDistance": "float"}
_SAME = {"abs", "sign", "floor", "ceil", "fract", "trunc", "round", "roundEven", "sqrt", "inversesqrt", "exp",
         "exp2", "log", "log2", "sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "min", "max",
         "clamp", "normalize", "pow", "mod", "radians", "degrees", "fma", "reflect", "refract", "faceforward",
         "dFdx", "dFdy", "fwidth", "modf", "cross", "transpose", "inverse", "matrixCompMult"}
_FIRST = {"frexp", "ldexp", "mix"}
_LAST = {"step", "smoothstep"}
_SCALAR_OF = {"length", "distance", "dot", "determinant"}
_COMPARE = {"lessThan", "lessThanEqual", "greaterThan", "greaterThanEqual", "equal", "notEqual", "isnan", "isinf"}
_DF_FUNCS = {"abs", "sign", "floor", "ceil", "sqrt", "min", "max", "clamp", "normalize", "mix", "cross", "length",
             "dot", "frexp", "ldexp", "lessThan", "lessThanEqual", "greaterThan", "greaterThanEqual", "equal",
             "notEqual"}
_DF_INT_ARGS = {"frexp": 1, "ldexp": 1}     # the argument that stays an int
_QUALIFIERS = {"const", "in", "out", "inout", "uniform", "flat", "smooth", "noperspective", "centroid", "sample",
               "highp", "mediump", "lowp", "precise", "invariant", "readonly", "writeonly", "coherent", "restrict",
               "buffer", "shared", "volatile"}
_OPS = {"+": "df_add", "-": "df_sub", "*": "df_mul", "/": "df_div"}
_CMP = {"<": "df_lt", "<=": "df_le", ">": "df_gt", ">=": "df_ge", "==": "df_eq", "!=": "df_ne"}
_SWIZZLE = {c: i for s in ("xyzw", "rgba", "stpq") for i, c in enumerate(s)}


def _builtin_type(name: str, args: list[Ty]) -> Ty:
    shapes = [_shape(a.base) for a in args]

    def promoted(tys):
        ss = [_shape(t.base) for t in tys]
        if any(s is None for s in ss) or not ss:
            return UNKNOWN
        comp = max((s[0] for s in ss), key=_RANK.get)
        size = max(s[1] for s in ss)
        cols = max(s[2] for s in ss)
        if cols:
            return next(t for t, s in zip(tys, ss) if s[2])
        return Ty(_make(comp, size))

    if name in _SAME:
        return promoted(args)
    if name in _FIRST:
        return promoted(args[:2]) if name == "mix" else args[0]
    if name in _LAST:
        return args[-1]
    if name in _SCALAR_OF:
        return Ty(shapes[0][0]) if shapes and shapes[0] else UNKNOWN
    if name in _COMPARE:
        return Ty(_make("bool", shapes[0][1])) if shapes and shapes[0] else UNKNOWN
    if name in ("any", "all"):
        return Ty("bool")
    if name == "not":
        return args[0]
    if name in ("floatBitsToInt", "floatBitsToUint", "intBitsToFloat", "uintBitsToFloat"):
        comp = {"floatBitsToInt": "int", "floatBitsToUint": "uint"}.get(name, "float")
        return Ty(_make(comp, shapes[0][1])) if shapes[0] else UNKNOWN
    if name.startswith(("texture", "texelFetch", "imageLoad")):
        if name.startswith("textureSize") or name == "textureQueryLevels":
            return Ty("ivec2")
        sampler = args[0].base if args else ""
        if "Shadow" in sampler and not name.startswith("textureGather"):
            return Ty("float")
        return Ty("ivec4" if sampler.startswith(("isampler", "iimage")) else
                  "uvec4" if sampler.startswith(("usampler", "uimage")) else "vec4")
    if name.startswith("atomic"):
        return args[0] if args else UNKNOWN
    if name in ("bitCount", "findLSB", "findMSB", "bitfieldExtract"):
        return args[0]
    if name.startswith("pack"):
        return Ty("uint")
    if name.startswith("unpack"):
        return Ty("vec4" if "4x8" in name else "vec2")
    if name == "imageSize":
        return Ty("ivec2")
    if name == "outerProduct":
        return Ty(f"mat{shapes[1][1]}x{shapes[0][1]}" if shapes[0][1] != shapes[1][1] else f"mat{shapes[0][1]}")
    return UNKNOWN


# ---------------------------------------------------------------- parsing

class _Parser:
    def __init__(self, toks):
        self.toks = toks
        self.i = 0
        self.types = set(_SCALARS) | {"void"}

    def peek(self, k=0):
        j = self.i + k
        return self.toks[j] if j < len(self.toks) else ("eof", "")

    def next(self):
        t = self.peek()
        self.i += 1
        return t

    def accept(self, value):
        if self.peek()[1] == value and self.peek()[0] in ("op", "id"):
            self.i += 1
            return True
        return False

    def expect(self, value):
        t = self.next()
        if t[1] != value:
            context = " ".join(v for _, v in self.toks[max(0, self.i - 12):self.i + 3])
            raise ShaderError(f"two-float: expected {value!r}, read {t[1]!r} near: {context}")
        return t

    def is_type(self, name):
        return name in self.types or _shape(name) is not None or name.startswith(
            ("sampler", "isampler", "usampler", "image", "iimage", "uimage"))

    # top level -------------------------------------------------------
    def unit(self):
        items = []
        while self.peek()[0] != "eof":
            items.append(self.external())
        return items

    def qualifiers(self):
        quals = []
        while True:
            t = self.peek()
            if t[1] == "layout":
                start = self.i
                self.next()
                self.expect("(")
                depth = 1
                while depth:
                    v = self.next()[1]
                    depth += {"(": 1, ")": -1}.get(v, 0)
                quals.append(_join(self.toks[start:self.i]))
            elif t[0] == "id" and t[1] in _QUALIFIERS:
                quals.append(self.next()[1])
            else:
                return quals

    def array_suffix(self):
        if not self.accept("["):
            return None
        start = self.i
        depth = 1
        while True:
            v = self.next()[1]
            depth += {"[": 1, "]": -1}.get(v, 0)
            if depth == 0:
                break
        return _join(self.toks[start:self.i - 1])

    def external(self):
        if self.peek()[1] == "precision":
            start = self.i
            while self.next()[1] != ";":
                pass
            return ("raw", _join(self.toks[start:self.i]))
        quals = self.qualifiers()
        if self.peek()[1] == "struct":
            self.next()
            name = self.next()[1]
            fields = self.fields()
            self.expect(";")
            self.types.add(name)
            return ("struct", name, fields)
        if self.peek()[1] == ";":
            self.next()
            return ("raw", " ".join(quals) + ";")
        if self.peek()[0] == "id" and self.peek(1)[1] == "{" and not self.is_type(self.peek()[1]):
            block = self.next()[1]
            members = self.fields()
            instance = None if self.peek()[1] == ";" else self.next()[1]
            self.expect(";")
            return ("block", quals, block, members, instance)
        ty = self.type_spec()
        name = self.next()[1]
        if self.peek()[1] == "(":
            params = self.params()
            if self.accept(";"):
                return ("proto", quals, ty, name, params)
            return ("function", quals, ty, name, params, self.block())
        return ("global", quals, self.declarators(ty, name))

    def type_spec(self):
        t = self.next()
        if not self.is_type(t[1]):
            raise ShaderError(f"two-float: {t[1]!r} is not a type")
        return Ty(t[1], self.array_suffix())

    def fields(self):
        self.expect("{")
        fields = []
        while not self.accept("}"):
            quals = self.qualifiers()
            ty = self.type_spec()
            while True:
                name = self.next()[1]
                fields.append((quals, Ty(ty.base, self.array_suffix() or ty.array), name))
                if not self.accept(","):
                    break
            self.expect(";")
        return fields

    def params(self):
        self.expect("(")
        params = []
        if self.accept(")"):
            return params
        while True:
            quals = self.qualifiers()
            ty = self.type_spec()
            if ty.base == "void" and self.peek()[1] == ")":
                break
            name = self.next()[1] if self.peek()[0] == "id" else None
            params.append((quals, Ty(ty.base, self.array_suffix() or ty.array), name))
            if not self.accept(","):
                break
        self.expect(")")
        return params

    def declarators(self, ty, name):
        decls = []
        while True:
            arr = self.array_suffix()
            init = self.assignment() if self.accept("=") else None
            decls.append((Ty(ty.base, arr or ty.array), name, init))
            if not self.accept(","):
                break
            name = self.next()[1]
        self.expect(";")
        return decls

    # statements ------------------------------------------------------
    def block(self):
        self.expect("{")
        stmts = []
        while not self.accept("}"):
            stmts.append(self.statement())
        return ("block", stmts)

    def starts_declaration(self):
        t = self.peek()
        if t[0] != "id":
            return False
        if t[1] in _QUALIFIERS or t[1] == "layout":
            return True
        if not self.is_type(t[1]):
            return False
        n = self.peek(1)
        if n[0] == "id":
            return True
        if n[1] == "[":         # T[N] name
            j = 2
            while self.peek(j)[1] != "]":
                j += 1
            return self.peek(j + 1)[0] == "id"
        return False

    def statement(self):
        t = self.peek()
        if t[1] == "{":
            return self.block()
        if t[1] == ";":
            self.next()
            return ("empty",)
        if t[0] == "id":
            w = t[1]
            if w == "if":
                self.next()
                self.expect("(")
                cond = self.expression()
                self.expect(")")
                then = self.statement()
                other = self.statement() if self.accept("else") else None
                return ("if", cond, then, other)
            if w == "for":
                self.next()
                self.expect("(")
                init = self.statement()     # a declaration or expression statement, with its ';'
                cond = None if self.peek()[1] == ";" else self.expression()
                self.expect(";")
                step = None if self.peek()[1] == ")" else self.expression()
                self.expect(")")
                return ("for", init, cond, step, self.statement())
            if w == "while":
                self.next()
                self.expect("(")
                cond = self.expression()
                self.expect(")")
                return ("while", cond, self.statement())
            if w == "do":
                self.next()
                body = self.statement()
                self.expect("while")
                self.expect("(")
                cond = self.expression()
                self.expect(")")
                self.expect(";")
                return ("do", body, cond)
            if w == "return":
                self.next()
                value = None if self.peek()[1] == ";" else self.expression()
                self.expect(";")
                return ("return", value)
            if w in ("break", "continue", "discard"):
                self.next()
                self.expect(";")
                return (w,)
            if self.starts_declaration():
                quals = self.qualifiers()
                ty = self.type_spec()
                name = self.next()[1]
                return ("decl", quals, self.declarators(ty, name))
        e = self.expression()
        self.expect(";")
        return ("expr", e)

    # expressions -----------------------------------------------------
    def expression(self):
        e = self.assignment()
        while self.accept(","):
            e = ("binary", ",", e, self.assignment())
        return e

    def assignment(self):
        lhs = self.ternary()
        t = self.peek()
        if t[0] == "op" and t[1] in ("=", "+=", "-=", "*=", "/=", "%=", "&=", "|=", "^=", "<<=", ">>="):
            self.next()
            return ("assign", t[1], lhs, self.assignment())
        return lhs

    def ternary(self):
        c = self.binary(0)
        if self.accept("?"):
            a = self.assignment()
            self.expect(":")
            b = self.assignment()
            return ("ternary", c, a, b)
        return c

    _LEVELS = [("||",), ("^^",), ("&&",), ("|",), ("^",), ("&",), ("==", "!="), ("<", ">", "<=", ">="),
               ("<<", ">>"), ("+", "-"), ("*", "/", "%")]

    def binary(self, level):
        if level == len(self._LEVELS):
            return self.unary()
        e = self.binary(level + 1)
        while self.peek()[0] == "op" and self.peek()[1] in self._LEVELS[level]:
            op = self.next()[1]
            e = ("binary", op, e, self.binary(level + 1))
        return e

    def unary(self):
        t = self.peek()
        if t[0] == "op" and t[1] in ("-", "+", "!", "~", "++", "--"):
            self.next()
            return ("unary", t[1], self.unary())
        return self.postfix()

    def postfix(self):
        e = self.primary()
        while True:
            t = self.peek()
            if t[1] == "[" and t[0] == "op":
                self.next()
                idx = self.expression()
                self.expect("]")
                e = ("index", e, idx)
            elif t[1] == "." and t[0] == "op":
                self.next()
                e = ("field", e, self.next()[1])
            elif t[0] == "op" and t[1] in ("++", "--"):
                self.next()
                e = ("postfix", t[1], e)
            else:
                return e

    def primary(self):
        t = self.next()
        if t[1] == "(":
            e = self.expression()
            self.expect(")")
            return ("paren", e)
        if t[0] == "num":
            return ("lit", t[1])
        if t[1] in ("true", "false"):
            return ("bool", t[1])
        if t[0] != "id":
            raise ShaderError(f"two-float: unexpected {t[1]!r}")
        if self.peek()[1] == "[" and self.is_type(t[1]):        # T[N](...)
            size = self.array_suffix()
            return ("call", Ty(t[1], size), self.call_args())
        if self.peek()[1] == "(":
            return ("call", t[1], self.call_args())
        return ("name", t[1])

    def call_args(self):
        self.expect("(")
        args = []
        if self.accept(")"):
            return args
        if self.peek()[1] == "void" and self.peek(1)[1] == ")":
            self.next()
            self.next()
            return args
        while True:
            args.append(self.assignment())
            if not self.accept(","):
                break
        self.expect(")")
        return args


def _join(toks) -> str:
    out = ""
    for kind, value in toks:
        if out and (kind in ("id", "num") and out[-1:].isalnum() or out[-1:] == "_"):
            out += " "
        out += value
    return out


# ---------------------------------------------------------------- rewriting

@dataclass
class _Fn:
    ret: Ty
    params: list        # (quals, Ty, name)


@dataclass
class _Writer:
    structs: dict = field(default_factory=dict)         # name -> {field: Ty}
    functions: dict = field(default_factory=dict)       # name -> [_Fn]
    scopes: list = field(default_factory=lambda: [{}])
    split: dict = field(default_factory=dict)           # a double uniform / block member -> its Ty
    ret: Ty | None = None
    lines: list = field(default_factory=list)
    outputs: list = field(default_factory=list)         # double stage outputs, written at main's returns
    in_main: bool = False

    # types -----------------------------------------------------------
    def lookup(self, name):
        for scope in reversed(self.scopes):
            if name in scope:
                return scope[name]
        if name in _BUILTIN_VARS:
            return Ty(_BUILTIN_VARS[name])
        if name in _BUILTIN_ARRAYS:
            return Ty(_BUILTIN_ARRAYS[name], "?")
        return UNKNOWN

    def declare(self, name, ty):
        self.scopes[-1][name] = ty

    def is_split(self, name):
        return name in self.split and not any(name in s for s in self.scopes[1:])

    # conversions -----------------------------------------------------
    def conv(self, code: str, src: Ty, dst: Ty) -> str:
        if src == dst or dst == UNKNOWN or src == UNKNOWN or src.array or dst.array:
            return code
        if not is_df(dst):
            if is_df(src):
                ds = _shape(dst.base)
                if ds and ds[2] == 0:
                    f = f"df_to_float({code})"
                    if ds[0] == "float":
                        return f
                    return f"{dst.base}({f})" if ds[0] != "int" or ds[1] else f"df_to_int({code})"
                raise ShaderError(f"two-float: no conversion from {src.base} to {dst.base}")
            return code
        s, d = _shape(src.base), _shape(dst.base)
        if s is None:
            raise ShaderError(f"two-float: no conversion from {src.base} to {dst.base}")
        if s[0] == "double":
            if s[1:] == d[1:]:
                return code
            if s[1] == 0 and d[1] and not d[2]:
                return f"df_splat{d[1]}({code})"
            raise ShaderError(f"two-float: no conversion from {src.base} to {dst.base}")
        # float, int, uint, bool -> double of the same shape (or broadcast a scalar)
        if s[2] or d[2]:
            if s[2] and d[2] and s[2] == d[2]:
                return f"df_join({code}, {dst.base.replace('d', '')}(0.0))"
            raise ShaderError(f"two-float: no conversion from {src.base} to {dst.base}")
        if s[1] == 0:
            one = f"vec2({code if s[0] == 'float' else f'float({code})'}, 0.0)"
            return one if d[1] == 0 else f"df_splat{d[1]}({one})"
        vec = code if s[0] == "float" else f"vec{s[1]}({code})"
        if d[1] != s[1]:
            raise ShaderError(f"two-float: no conversion from {src.base} to {dst.base}")
        return f"df_of({vec})"

    @staticmethod
    def df_of_shape(ty: Ty) -> Ty:
        s = _shape(ty.base)
        if s is None:
            return ty
        if s[2]:
            return Ty(f"dmat{s[2]}")
        return Ty(_make("double", s[1]))

    # expressions -----------------------------------------------------
    def expr(self, e) -> tuple[str, Ty]:
        kind = e[0]
        if kind == "lit":
            text = e[1]
            if text.lower().endswith("lf"):
                return df_literal(float(text[:-2]), text), Ty("double")
            if re.search(r"[.eE]", text) and not text.lower().startswith("0x"):
                return text, Ty("float")
            return text, Ty("uint" if text.lower().endswith("u") else "int")
        if kind == "bool":
            return e[1], Ty("bool")
        if kind == "paren":
            code, ty = self.expr(e[1])
            return f"({code})", ty
        if kind == "name":
            name = e[1]
            ty = self.lookup(name)
            if self.is_split(name):
                ty = self.split[name]
                if ty.array:
                    return f"{name}_all()", ty
                return f"df_join({name}_hi, {name}_lo)", ty
            return name, ty
        if kind == "field":
            return self.field(e)
        if kind == "index":
            base = e[1]
            idx, _ = self.expr(e[2])
            if base[0] == "name" and self.is_split(base[1]):
                ty = self.split[base[1]]
                return f"df_join({base[1]}_hi[{idx}], {base[1]}_lo[{idx}])", ty.element
            code, ty = self.expr(base)
            if ty.array:
                return f"{code}[{idx}]", ty.element
            s = _shape(ty.base)
            if s is None:
                return f"{code}[{idx}]", UNKNOWN
            if s[2]:
                col = Ty(_make(s[0], s[1]))
                return (f"{code}.c[{idx}]" if s[0] == "double" else f"{code}[{idx}]"), col
            return f"{code}[{idx}]", Ty(s[0])
        if kind == "unary":
            code, ty = self.expr(e[2])
            if is_df(ty):
                if e[1] == "-":
                    return f"df_neg({code})", ty
                if e[1] == "+":
                    return code, ty
                raise ShaderError(f"two-float: {e[1]} on a double")
            return f"{e[1]}{code}" if e[1] not in ("-", "+") else f"{e[1]}({code})", ty
        if kind == "postfix":
            code, ty = self.expr(e[2])
            if is_df(ty):
                raise ShaderError(f"two-float: {e[1]} on a double")
            return f"{code}{e[1]}", ty
        if kind == "binary":
            return self.binary(e)
        if kind == "assign":
            return self.assign(e)
        if kind == "ternary":
            c, _ = self.expr(e[1])
            a, ta = self.expr(e[2])
            b, tb = self.expr(e[3])
            ty = ta
            if is_df(ta) or is_df(tb):
                ty = ta if is_df(ta) else tb
                a, b = self.conv(a, ta, ty), self.conv(b, tb, ty)
            return f"({c} ? {a} : {b})", ty
        if kind == "call":
            return self.call(e)
        raise ShaderError(f"two-float: cannot write {kind}")

    def field(self, e):
        code, ty = self.expr(e[1])
        name = e[2]
        if ty.base in self.structs and not ty.array:
            return f"{code}.{name}", self.structs[ty.base].get(name, UNKNOWN)
        s = _shape(ty.base)
        if s is None or ty.array:
            return f"{code}.{name}", UNKNOWN
        comp = s[0]
        if s[1] == 0:               # a scalar's swizzle (x.x)
            if comp == "double":
                if set(name) != {"x"}:
                    raise ShaderError(f"two-float: swizzle .{name} of a double")
                return (code, ty) if len(name) == 1 else (f"df_splat{len(name)}({code})", Ty(_make(comp, len(name))))
            return f"{code}.{name}", Ty(_make(comp, len(name)) if len(name) > 1 else comp)
        if comp != "double":
            return f"{code}.{name}", Ty(_make(comp, len(name)) if len(name) > 1 else comp)
        idx = [_SWIZZLE[c] for c in name]
        if len(idx) == 1:
            return f"{code}[{idx[0]}]", Ty("double")
        return f"mat{len(idx)}x2({', '.join(f'{code}[{i}]' for i in idx)})", Ty(_make("double", len(idx)))

    def binary(self, e):
        op = e[1]
        a, ta = self.expr(e[2])
        b, tb = self.expr(e[3])
        if op == ",":
            return f"{a}, {b}", tb
        if not (is_df(ta) or is_df(tb)):
            return f"({a} {op} {b})", self.result(op, ta, tb)
        if op in _CMP:
            ty = Ty("double")
            if _shape(ta.base)[1] or _shape(tb.base)[1]:
                if op not in ("==", "!="):
                    raise ShaderError(f"two-float: {op} between vectors")
                ty = ta if is_df(ta) else tb
                fn = "df_equal" if op == "==" else "df_notEqual"
                return f"{'all' if op == '==' else 'any'}({fn}({self.conv(a, ta, ty)}, {self.conv(b, tb, ty)}))", \
                    Ty("bool")
            return f"{_CMP[op]}({self.conv(a, ta, ty)}, {self.conv(b, tb, ty)})", Ty("bool")
        if op not in _OPS:
            raise ShaderError(f"two-float: {op} on a double")
        sa, sb = _shape(ta.base), _shape(tb.base)
        if sa is None or sb is None:
            raise ShaderError(f"two-float: {op} between {ta.base} and {tb.base}")
        if sa[2] or sb[2]:
            if op == "*" and sa[2] and not sb[2] and sb[1]:
                return f"df_mul({self.conv(a, ta, self.df_of_shape(ta))}, {self.conv(b, tb, self.df_of_shape(tb))})", \
                    Ty(_make("double", sa[1]))
            raise ShaderError(f"two-float: {op} with a matrix ({ta.base}, {tb.base})")
        da, db = self.df_of_shape(ta), self.df_of_shape(tb)
        return f"{_OPS[op]}({self.conv(a, ta, da)}, {self.conv(b, tb, db)})", self.result(op, ta, tb)

    @staticmethod
    def result(op, ta, tb):
        if op in ("<", ">", "<=", ">=", "==", "!=", "&&", "||", "^^"):
            return Ty("bool")
        sa, sb = _shape(ta.base), _shape(tb.base)
        if sa is None or sb is None:
            return ta if sb is None else tb
        comp = max(sa[0], sb[0], key=_RANK.get)
        if op == "*" and sa[2] and sb[1] and not sb[2]:
            return Ty(_make(comp, sa[1]))
        if op == "*" and sb[2] and sa[1] and not sa[2]:
            return Ty(_make(comp, sb[2]))
        if sa[2]:
            return ta
        if sb[2]:
            return tb
        return Ty(_make(comp, max(sa[1], sb[1])))

    def assign(self, e):
        op = e[1]
        if e[2][0] == "field" and len(e[2][2]) > 1 and is_df(self.expr(e[2][1])[1]):
            raise ShaderError(f"two-float: an assignment to the swizzle .{e[2][2]} of a double vector")
        target, tt = self.expr(e[2])
        value, tv = self.expr(e[3])
        if op == "=":
            return f"{target} = {self.conv(value, tv, tt)}", tt
        if is_df(tt):
            inner = op[:-1]
            if inner not in _OPS:
                raise ShaderError(f"two-float: {op} on a double")
            return f"{target} = {_OPS[inner]}({target}, {self.conv(value, tv, self.df_of_shape(tv))})", tt
        return f"{target} {op} {value}", tt

    def call(self, e):
        callee, args = e[1], e[2]
        parts = [self.expr(a) for a in args]
        codes = [c for c, _ in parts]
        tys = [t for _, t in parts]
        if isinstance(callee, Ty):          # T[N](...)
            el = Ty(callee.base)
            return (f"{out_type(callee.base)}[{callee.array}]({', '.join(self.conv(c, t, el) for c, t in parts)})",
                    Ty(callee.base, callee.array or str(len(args))))
        if callee in self.structs:
            fields = list(self.structs[callee].values())
            conv = [self.conv(c, t, f) for (c, t), f in zip(parts, fields)]
            return f"{callee}({', '.join(conv)})", Ty(callee)
        shape = _shape(callee)
        if shape is not None:
            return self.construct(callee, shape, parts)
        if callee in self.functions:
            fn = self.resolve(callee, tys)
            conv = [c if any(q in ("out", "inout") for q in p[0]) else self.conv(c, t, p[1])
                    for c, t, p in zip(codes, tys, fn.params)]
            return f"{callee}({', '.join(conv)})", fn.ret
        ty = _builtin_type(callee, tys)
        if any(is_df(t) for t in tys):
            if callee not in _DF_FUNCS:
                raise ShaderError(f"two-float: no two-float {callee}() (GLSL has no double {callee} either)")
            keep = _DF_INT_ARGS.get(callee)
            conv = [c if i == keep else self.conv(c, t, self.df_of_shape(t)) for i, (c, t) in enumerate(parts)]
            if callee in ("min", "max", "clamp", "mix"):
                # a scalar bound with a vector: df_min(T, vec2) exists; a float vector beside a double one
                # becomes double of its own shape above
                pass
            return f"df_{callee}({', '.join(conv)})", ty
        return f"{callee}({', '.join(codes)})", ty

    def construct(self, name, shape, parts):
        comp, size, cols = shape
        if comp != "double":
            if any(is_df(t) for _, t in parts):
                conv = [f"df_to_float({c})" if is_df(t) else c for c, t in parts]
                if cols:
                    raise ShaderError(f"two-float: {name} from a double")
                if comp == "int" and size == 0:
                    return f"df_to_int({parts[0][0]})", Ty(name)
                return f"{name}({', '.join(conv)})", Ty(name)
            return f"{name}({', '.join(c for c, _ in parts)})", Ty(name)
        if size == 0:                       # double(x)
            (c, t), = parts
            return self.conv(c, t, Ty("double")), Ty("double")
        if cols:                            # dmatN
            if len(parts) == 1:
                c, t = parts[0]
                if t.base == "dmat4" and name == "dmat3":
                    return f"df_mat3_of({c})", Ty(name)
                return self.conv(c, t, Ty(name)), Ty(name)
            col = Ty(_make("double", size))
            if len(parts) == cols:
                columns = [self.conv(c, t, col) for c, t in parts]
            elif len(parts) == cols * size:
                scalars = [self.conv(c, t, Ty("double")) for c, t in parts]
                columns = [f"mat{size}x2({', '.join(scalars[k * size:(k + 1) * size])})" for k in range(cols)]
            else:
                raise ShaderError(f"two-float: {name} from {len(parts)} arguments")
            return f"df_mat{cols}(mat{size}x2[{cols}]({', '.join(columns)}))", Ty(name)
        ty = Ty(name)
        if len(parts) == 1:
            c, t = parts[0]
            s = _shape(t.base)
            if s is not None and s[1] == 0:
                return f"df_splat{size}({self.conv(c, t, Ty('double'))})", ty
            if s is not None and s[1] == size:
                return self.conv(c, t, ty), ty
        comps = []
        for c, t in parts:
            s = _shape(t.base)
            if s is None:
                raise ShaderError(f"two-float: {name} from {t.base}")
            if s[1] == 0:
                comps.append(self.conv(c, t, Ty("double")))
            else:
                v = self.conv(c, t, Ty(_make("double", s[1])))
                comps += [f"{v}[{k}]" for k in range(s[1])]
        return f"mat{size}x2({', '.join(comps[:size])})", ty

    def resolve(self, name, tys):
        fns = self.functions[name]
        for fn in fns:
            if len(fn.params) == len(tys) and all(p[1].base == t.base for p, t in zip(fn.params, tys)):
                return fn
        for fn in fns:
            if len(fn.params) == len(tys) and all(_converts(t, p[1]) for p, t in zip(fn.params, tys)):
                return fn
        raise ShaderError(f"two-float: no {name}({', '.join(t.base for t in tys)})")

    # statements ------------------------------------------------------
    def stmt(self, s, indent):
        pad = "    " * indent
        kind = s[0]
        if kind == "block":
            self.scopes.append({})
            self.lines.append(pad + "{")
            for x in s[1]:
                self.stmt(x, indent + 1)
            self.lines.append(pad + "}")
            self.scopes.pop()
        elif kind == "empty":
            self.lines.append(pad + ";")
        elif kind == "decl":
            self.lines.append(pad + self.decl(s[1], s[2]) + ";")
        elif kind == "expr":
            self.lines.append(pad + self.expr(s[1])[0] + ";")
        elif kind == "if":
            self.lines.append(pad + f"if ({self.expr(s[1])[0]})")
            self.sub(s[2], indent)
            if s[3] is not None:
                self.lines.append(pad + "else")
                self.sub(s[3], indent)
        elif kind == "for":
            self.scopes.append({})
            init = s[1]
            if init[0] == "decl":
                init_code = self.decl(init[1], init[2])
            elif init[0] == "expr":
                init_code = self.expr(init[1])[0]
            else:
                init_code = ""
            cond = self.expr(s[2])[0] if s[2] is not None else ""
            step = self.expr(s[3])[0] if s[3] is not None else ""
            self.lines.append(pad + f"for ({init_code}; {cond}; {step})")
            self.sub(s[4], indent)
            self.scopes.pop()
        elif kind == "while":
            self.lines.append(pad + f"while ({self.expr(s[1])[0]})")
            self.sub(s[2], indent)
        elif kind == "do":
            self.lines.append(pad + "do")
            self.sub(s[1], indent)
            self.lines.append(pad + f"while ({self.expr(s[2])[0]});")
        elif kind == "return":
            if self.in_main and self.outputs:
                self.lines.append(pad + "{")
                self.write_outputs(pad + "    ")
                self.lines.append(pad + "    return;")
                self.lines.append(pad + "}")
            elif s[1] is None:
                self.lines.append(pad + "return;")
            else:
                code, ty = self.expr(s[1])
                self.lines.append(pad + f"return {self.conv(code, ty, self.ret)};")
        else:
            self.lines.append(pad + f"{kind};")

    def sub(self, s, indent):
        if s[0] == "block":
            self.stmt(s, indent)
        else:
            self.scopes.append({})
            self.stmt(s, indent + 1)
            self.scopes.pop()

    def decl(self, quals, decls):
        parts = []
        for ty, name, init in decls:
            text = f"{name}" + (f"[{ty.array}]" if ty.array else "")
            if init is not None:
                code, ti = self.expr(init)
                text += f" = {self.conv(code, ti, ty)}"
            self.declare(name, ty)
            parts.append(text)
        q = " ".join(quals)
        return (q + " " if q else "") + f"{out_type(decls[0][0].base)} " + ", ".join(parts)

    # top level -------------------------------------------------------
    def external(self, item):
        kind = item[0]
        if kind == "raw":
            self.lines.append(item[1])
        elif kind == "struct":
            _, name, fields = item
            self.structs[name] = {n: ty for _, ty, n in fields}
            body = "".join(f"    {' '.join(q) + ' ' if q else ''}{out_type(ty.base)} {n}"
                           f"{'[' + ty.array + ']' if ty.array else ''};\n" for q, ty, n in fields)
            self.lines.append(f"struct {name} {{\n{body}}};")
        elif kind == "block":
            _, quals, block, members, instance = item
            body = []
            for q, ty, n in members:
                if is_df(ty):
                    if instance is not None:
                        raise ShaderError(f"two-float: double member {n} of an instanced block")
                    self.split[n] = ty
                    body += [f"    {_float_type(ty.base)} {n}_{h}{'[' + ty.array + ']' if ty.array else ''};"
                             for h in ("hi", "lo")]
                else:
                    self.declare(n, ty)
                    body.append(f"    {' '.join(q) + ' ' if q else ''}{ty.base} {n}"
                                f"{'[' + ty.array + ']' if ty.array else ''};")
            self.lines.append(f"{' '.join(quals)} {block} {{\n" + "\n".join(body) + f"\n}}{' ' + instance if instance else ''};")
            for q, ty, n in members:
                if is_df(ty) and ty.array:
                    self.array_accessor(n, ty)
        elif kind == "global":
            _, quals, decls = item
            for ty, name, init in decls:
                if is_df(ty) and ("uniform" in quals or "in" in quals or "out" in quals):
                    self.split_global(quals, ty, name, init)
                else:
                    self.lines.append(self.decl(quals, [(ty, name, init)]) + ";")
        elif kind in ("proto", "function"):
            _, quals, ret, name, params = item[:5]
            fn = _Fn(ret, params)
            known = self.functions.setdefault(name, [])
            if not any([p[1] for p in f.params] == [p[1] for p in params] for f in known):
                known.append(fn)
            ret_text = out_type(ret.base) + (f"[{ret.array}]" if ret.array else "")
            ptext = ", ".join(f"{' '.join(q) + ' ' if q else ''}{out_type(ty.base)}"
                              f"{' ' + n if n else ''}{'[' + ty.array + ']' if ty.array else ''}"
                              for q, ty, n in params)
            head = f"{' '.join(quals) + ' ' if quals else ''}{ret_text} {name}({ptext})"
            if kind == "proto":
                self.lines.append(head + ";")
                return
            self.lines.append(head)
            self.scopes.append({n: ty for _, ty, n in params if n})
            self.ret = ret
            self.in_main = name == "main"
            self.stmt(item[5], 0)
            if self.in_main and self.outputs:
                self.lines.pop()            # the body's closing brace
                self.write_outputs("    ")
                self.lines.append("}")
            self.in_main = False
            self.ret = None
            self.scopes.pop()

    def split_global(self, quals, ty, name, init):
        """A double uniform, stage input or stage output as two float ones, ``<name>_hi`` and
        ``<name>_lo``: an input at location L takes L and L + 1 (a dvec3 or dvec4's two)."""
        if init is not None:
            raise ShaderError(f"two-float: double {name} with an initialiser")
        arr = f"[{ty.array}]" if ty.array else ""
        f = _float_type(ty.base)
        location = None
        rest = []
        for q in quals:
            m = re.fullmatch(r"layout\(location=(\d+)\)", q.replace(" ", ""))
            if m:
                location = int(m.group(1))
            elif q.startswith("layout"):
                raise ShaderError(f"two-float: {q} on double {name}")
            else:
                rest.append(q)
        q = " ".join(rest)
        if "out" in rest:
            if ty.array:
                raise ShaderError(f"two-float: double output array {name}")
            self.outputs.append(name)
            self.declare(name, ty)
            self.lines += [f"{out_type(ty.base)} {name};", f"{q} {f} {name}_hi;", f"{q} {f} {name}_lo;"]
            return
        self.split[name] = ty
        if location is not None:
            if ty.base not in ("dvec3", "dvec4"):
                raise ShaderError(f"two-float: input {name} at a location needs dvec3 or dvec4")
            self.lines += [f"layout(location = {location}) {q} {f} {name}_hi{arr};",
                           f"layout(location = {location + 1}) {q} {f} {name}_lo{arr};"]
        else:
            self.lines += [f"{q} {f} {name}_hi{arr};", f"{q} {f} {name}_lo{arr};"]
        if ty.array:
            self.array_accessor(name, ty)

    def write_outputs(self, pad):
        for name in self.outputs:
            self.lines += [pad + f"{name}_hi = df_hi({name});", pad + f"{name}_lo = df_lo({name});"]

    def array_accessor(self, name, ty):
        t = out_type(ty.base)
        self.lines.append(f"{t}[{ty.array}] {name}_all() {{ {t} r[{ty.array}]; "
                          f"for (int i = 0; i < {ty.array}; ++i) r[i] = df_join({name}_hi[i], {name}_lo[i]); "
                          "return r; }")


def _float_type(base: str) -> str:
    s = _shape(base)
    comp, size, cols = s
    if cols:
        return f"mat{cols}" if cols == size else f"mat{cols}x{size}"
    return "float" if size == 0 else f"vec{size}"


def _converts(src: Ty, dst: Ty) -> bool:
    if src.base == dst.base:
        return True
    s, d = _shape(src.base), _shape(dst.base)
    if s is None or d is None or s[1:] != d[1:]:
        return False
    return _RANK[s[0]] <= _RANK[d[0]] and s[0] != "bool" and not (s[0] == "double" and d[0] != "double")


def translate(source: str, library: str, version: str = TWO_FLOAT_VERSION) -> str:
    """The two-float program of a double (``PRECISE``) GLSL source: ``version``, the
    ``#extension`` lines, ``library`` (shaders/common/two_float.glsl), then the source with
    every double rewritten onto it."""
    extensions, toks = preprocess(source)
    items = _Parser(toks).unit()
    w = _Writer()
    for item in items:
        w.external(item)
    head = [version, "#extension GL_ARB_gpu_shader5 : enable"] + [e for e in extensions if "fp64" not in e]
    return "\n".join(head + [library] + w.lines) + "\n"


__all__ = ["TWO_FLOAT_VERSION", "df_literal", "is_df", "preprocess", "split", "split_attributes", "translate"]
