"""The expressions of implicit surfaces (``type = "implicit"``, ``f = "..."``): one tree,
from which come the float64 twin, forward-mode dual numbers for the gradient, an interval
form for root isolation, and the GLSL of all three.

The grammar is Python's (``ast.parse`` in ``eval`` mode) with a whitelist of node types,
never ``eval``: numbers, ``x``, ``y``, ``z``, ``+ - * /``, unary minus, ``^`` (or ``**``)
with an integer exponent, parentheses, and the calls ``sqrt abs min max exp log sin cos``
(``min`` and ``max`` of two or more arguments). ``^`` is Python's exclusive or, of lower
precedence than ``+``; it is read as a power by turning each ``^`` into ``**`` before
parsing, and columns are mapped back to the text the user wrote. Anything else is an
:class:`~gpuobjects.errors.InputError` naming the 1-based column.

A tree is tuples: ``("num", value)``, ``("var", i)``, ``("neg", a)``, ``(op, a, b)`` for
``+ - * /``, ``("pow", a, n)``, ``("call", name, a, ...)``.
"""

from __future__ import annotations

import ast
import hashlib
import math
import warnings

import numpy as np

from ..errors import InputError

FUNCTIONS = {"sqrt": 1, "abs": 1, "exp": 1, "log": 1, "sin": 1, "cos": 1, "min": -2, "max": -2}
"""The calls an expression may make and their arity (-2: two or more)."""
VARIABLES = {"x": 0, "y": 1, "z": 2}
MAX_POWER = 64
"""The largest |integer exponent| of ``^``."""
MAX_NODES = 400
"""The most nodes an expression may have (the GLSL is one statement per node, three times)."""
_OPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}


def _error(message, text, col, key):
    """An InputError pointing at 1-based column ``col`` of ``text``."""
    col = max(1, min(col, len(text) + 1))
    return InputError(f"{message} at column {col}\n    {text}\n    {' ' * (col - 1)}^", key=key)


def parse(text: str, key: str = "f"):
    """The tree of expression ``text`` (see the module), or InputError with the column."""
    if not isinstance(text, str) or not text.strip():
        raise InputError("must be a non-empty expression in x, y, z (empty at column 1)", key=key)
    if "\n" in text or "\r" in text:
        raise _error("the expression must be on one line", text, text.find("\n") + 1, key)
    # '^' -> '**': remember where each character of the new text came from
    src, origin = [], []
    for i, ch in enumerate(text):
        if ch == "^":
            src.append("**")
            origin += [i, i]
        else:
            src.append(ch)
            origin.append(i)
    source = "".join(src)
    origin.append(len(text))

    def col_of(offset):                 # 0-based offset in source -> 1-based column in text
        return origin[max(0, min(offset, len(origin) - 1))] + 1

    try:
        with warnings.catch_warnings():
            # a number run into a word ("1or x"), or a string with an invalid escape ("\F", a
            # DeprecationWarning before Python 3.12), is refused, not parsed with Python's warning
            # printed
            warnings.simplefilter("error", SyntaxWarning)
            warnings.simplefilter("error", DeprecationWarning)
            tree = ast.parse(source, mode="eval")
    except SyntaxError as exc:
        if not exc.offset:              # Python's offset 0: the text ended where more was due
            raise _error(f"syntax error ({exc.msg}: the expression ends too soon)", text, len(text) + 1,
                         key) from None
        raise _error(f"syntax error ({exc.msg})", text, col_of(exc.offset - 1), key) from None
    except (ValueError, RecursionError, MemoryError) as exc:
        raise _error(f"cannot read the expression ({type(exc).__name__})", text, 1, key) from None
    count = [0]

    def walk(node):
        count[0] += 1
        col = col_of(getattr(node, "col_offset", 0))
        if count[0] > MAX_NODES:
            raise _error(f"the expression has more than {MAX_NODES} terms", text, col, key)
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise _error(f"{node.value!r} is not a number", text, col, key)
            v = float(node.value)
            if not math.isfinite(v):
                raise _error("numbers must be finite", text, col, key)
            return ("num", v)
        if isinstance(node, ast.Name):
            if node.id in VARIABLES:
                return ("var", VARIABLES[node.id])
            if node.id in FUNCTIONS:
                raise _error(f"'{node.id}' is a function: call it, {node.id}(...)", text, col, key)
            raise _error(f"unknown name '{node.id}' (the variables are x, y, z)", text, col, key)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            a = walk(node.operand)
            return ("neg", a) if isinstance(node.op, ast.USub) else a
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            return (_OPS[type(node.op)], walk(node.left), walk(node.right))
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            n = _integer(node.right)
            if n is None:
                raise _error("the exponent of ^ must be an integer", text, col_of(node.right.col_offset), key)
            if abs(n) > MAX_POWER:
                raise _error(f"the exponent of ^ must be at most {MAX_POWER} in size", text,
                             col_of(node.right.col_offset), key)
            return ("pow", walk(node.left), n)
        if isinstance(node, ast.Call):
            name = node.func.id if isinstance(node.func, ast.Name) else None
            if name not in FUNCTIONS:
                what = f"'{name}'" if name else "this"
                raise _error(f"{what} is not a function of the list ({', '.join(FUNCTIONS)})", text, col, key)
            if node.keywords:
                raise _error(f"{name}() takes no keyword arguments", text, col, key)
            arity = FUNCTIONS[name]
            if (arity > 0 and len(node.args) != arity) or (arity < 0 and len(node.args) < -arity):
                want = f"{arity} argument" if arity > 0 else f"at least {-arity} arguments"
                raise _error(f"{name}() takes {want}, got {len(node.args)}", text, col, key)
            args = [walk(a) for a in node.args]
            if name in ("min", "max"):          # a chain of two-argument calls
                out = args[0]
                for a in args[1:]:
                    out = ("call", name, out, a)
                return out
            return ("call", name, *args)
        what = type(node).__name__
        raise _error(f"{what} is not allowed (numbers, x, y, z, + - * / ^, parentheses, "
                     f"{', '.join(FUNCTIONS)})", text, col, key)

    try:
        return walk(tree.body)
    except RecursionError:
        raise _error("the expression is nested too deeply", text, 1, key) from None


def _integer(node):
    neg = False
    while isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        neg ^= isinstance(node.op, ast.USub)
        node = node.operand
    if isinstance(node, ast.Constant) and not isinstance(node.value, bool) and isinstance(node.value, (int, float)):
        v = node.value
        if float(v).is_integer() and math.isfinite(v):
            return -int(v) if neg else int(v)
    return None


def canonical(tree) -> str:
    """A text naming the tree exactly (numbers by their float64 bits): the cache key's source."""
    if tree[0] == "num":
        return repr(float(tree[1]))
    if tree[0] == "var":
        return "xyz"[tree[1]]
    if tree[0] == "neg":
        return f"(-{canonical(tree[1])})"
    if tree[0] == "pow":
        return f"({canonical(tree[1])}^{tree[2]})"
    if tree[0] == "call":
        return f"{tree[1]}({', '.join(canonical(a) for a in tree[2:])})"
    return f"({canonical(tree[1])}{tree[0]}{canonical(tree[2])})"


def key_of(trees) -> str:
    """The short name of a list of trees (the generated chunk's and so the program cache's key)."""
    return hashlib.sha1("\n".join(canonical(t) for t in trees).encode()).hexdigest()[:16]


# -- float64 evaluation: the twin -----------------------------------------------------------
def value(tree, p):
    """f at points p (N, 3), float64."""
    with np.errstate(all="ignore"):
        return _value(tree, p)


def _value(t, p):
    k = t[0]
    if k == "num":
        return np.full(len(p), t[1])
    if k == "var":
        return p[:, t[1]].copy()
    if k == "neg":
        return -_value(t[1], p)
    if k == "pow":
        return _ipow(_value(t[1], p), t[2])
    if k == "call":
        args = [_value(a, p) for a in t[2:]]
        return _CALLS[t[1]](*args)
    a, b = _value(t[1], p), _value(t[2], p)
    return {"+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide}[k](a, b)


def _ipow(a, n):
    if n == 0:
        return np.ones_like(a)
    r = a
    for _ in range(abs(n) - 1):
        r = r * a
    return 1.0 / r if n < 0 else r


_CALLS = {"sqrt": np.sqrt, "abs": np.abs, "exp": np.exp, "log": np.log, "sin": np.sin, "cos": np.cos,
          "min": np.minimum, "max": np.maximum}


def dual(tree, p):
    """(f, grad f) at points p (N, 3): forward-mode dual numbers from the tree."""
    with np.errstate(all="ignore"):
        return _dual(tree, p)


def _dual(t, p):
    k = t[0]
    n = len(p)
    if k == "num":
        return np.full(n, t[1]), np.zeros((n, 3))
    if k == "var":
        g = np.zeros((n, 3))
        g[:, t[1]] = 1.0
        return p[:, t[1]].copy(), g
    if k == "neg":
        v, g = _dual(t[1], p)
        return -v, -g
    if k == "pow":
        v, g = _dual(t[1], p)
        e = t[2]
        if e == 0:
            return np.ones(n), np.zeros((n, 3))
        return _ipow(v, e), (e * _ipow(v, e - 1))[:, None] * g
    if k == "call":
        name = t[1]
        if name in ("min", "max"):
            (a, ga), (b, gb) = _dual(t[2], p), _dual(t[3], p)
            pick = (a <= b) if name == "min" else (a >= b)
            value = np.minimum(a, b) if name == "min" else np.maximum(a, b)     # NaN (undefined) propagates
            return value, np.where(pick[:, None], ga, gb)
        v, g = _dual(t[2], p)
        if name == "sqrt":
            s = np.sqrt(v)
            return s, (0.5 / s)[:, None] * g
        if name == "abs":
            return np.abs(v), np.sign(v)[:, None] * g
        if name == "exp":
            e = np.exp(v)
            return e, e[:, None] * g
        if name == "log":
            return np.log(v), (1.0 / v)[:, None] * g
        if name == "sin":
            return np.sin(v), np.cos(v)[:, None] * g
        return np.cos(v), (-np.sin(v))[:, None] * g
    (a, ga), (b, gb) = _dual(t[1], p), _dual(t[2], p)
    if k == "+":
        return a + b, ga + gb
    if k == "-":
        return a - b, ga - gb
    if k == "*":
        return a * b, ga * b[:, None] + gb * a[:, None]
    return a / b, (ga * b[:, None] - gb * a[:, None]) / (b * b)[:, None]


def interval(tree, lo, hi, d=None):
    """Bounds of f over the boxes [lo, hi] (N, 3), and of its derivative along direction d (N, 3)
    (zero when d is None): (L, U, DL, DU), interval arithmetic with forward-mode duals from the
    tree. Conservative; an undefined part (NaN) widens to the whole line."""
    if d is None:
        d = np.zeros_like(lo)
    with np.errstate(all="ignore"):
        (a, b), (da, db) = _interval(tree, lo, hi, d)
    out = []
    for x, y in ((a, b), (da, db)):
        bad = ~(x <= y)
        out += [np.where(bad, -np.inf, x), np.where(bad, np.inf, y)]
    return tuple(out)


def _hull(a, b):
    return np.minimum(a[0], b[0]), np.maximum(a[1], b[1])


def _imul(a, b):
    prods = np.stack([a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]])
    prods = np.where(np.isnan(prods), 0.0, prods)       # 0 * inf
    return prods.min(axis=0), prods.max(axis=0)


def _idiv(a, b):
    spans_zero = (b[0] <= 0.0) & (b[1] >= 0.0)
    lo, hi = _imul(a, (1.0 / b[1], 1.0 / b[0]))
    return np.where(spans_zero, -np.inf, lo), np.where(spans_zero, np.inf, hi)


def _iconst(c, n):
    return np.full(n, float(c)), np.full(n, float(c))


IV_EPS = 4.5e-16
"""Outward rounding of every interval operation: each end moved by this much of itself (two
float64 ulps; the GLSL's ``IV_EPS`` is float's where it casts in float)."""


def _interval(t, lo, hi, d):
    (a, b), (da, db) = _interval_raw(t, lo, hi, d)
    if t[0] in ("num", "var"):
        return (a, b), (da, db)
    return (a - IV_EPS * np.abs(a), b + IV_EPS * np.abs(b)), (da - IV_EPS * np.abs(da), db + IV_EPS * np.abs(db))


def _interval_raw(t, lo, hi, d):
    k = t[0]
    n = len(lo)
    zero = _iconst(0.0, n)
    if k == "num":
        return _iconst(t[1], n), zero
    if k == "var":
        i = t[1]
        return (lo[:, i].copy(), hi[:, i].copy()), (d[:, i].copy(), d[:, i].copy())
    if k == "neg":
        (a, b), (da, db) = _interval(t[1], lo, hi, d)
        return (-b, -a), (-db, -da)
    if k == "pow":
        v, dv = _interval(t[1], lo, hi, d)
        e = t[2]
        if e == 0:
            return _iconst(1.0, n), zero
        return ipow_interval(*v, e), _imul(_imul(_iconst(e, n), ipow_interval(*v, e - 1)), dv)
    if k == "call":
        name = t[1]
        if name in ("min", "max"):
            (a, da), (b, db) = _interval(t[2], lo, hi, d), _interval(t[3], lo, hi, d)
            f = np.minimum if name == "min" else np.maximum
            value = f(a[0], b[0]), f(a[1], b[1])
            a_only = (a[1] < b[0]) if name == "min" else (a[0] > b[1])
            b_only = (b[1] < a[0]) if name == "min" else (b[0] > a[1])
            h = _hull(da, db)
            return value, (np.where(a_only, da[0], np.where(b_only, db[0], h[0])),
                           np.where(a_only, da[1], np.where(b_only, db[1], h[1])))
        (a, b), dv = _interval(t[2], lo, hi, d)
        if name == "sqrt":
            sv = np.sqrt(np.maximum(a, 0.0)), np.where(b < 0.0, np.nan, np.sqrt(np.maximum(b, 0.0)))
            return sv, _idiv(dv, _imul(_iconst(2.0, n), sv))
        if name == "abs":
            m = np.maximum(np.abs(a), np.abs(b))
            spans = (a <= 0.0) & (b >= 0.0)
            sign = np.where(spans, -1.0, np.sign(a)), np.where(spans, 1.0, np.sign(a))
            return (np.where(spans, 0.0, np.minimum(np.abs(a), np.abs(b))), m), _imul(sign, dv)
        if name == "exp":
            ev = np.exp(a), np.exp(b)
            return ev, _imul(ev, dv)
        if name == "log":
            lv = np.where(a > 0.0, np.log(np.maximum(a, 1e-300)), -np.inf), np.where(b > 0.0, np.log(b), np.nan)
            return lv, _idiv(dv, (a, b))
        sv, cv = trig_interval(a, b, False), trig_interval(a, b, True)
        if name == "sin":
            return sv, _imul(cv, dv)
        return cv, _imul((-sv[1], -sv[0]), dv)
    (a, da), (b, db) = _interval(t[1], lo, hi, d), _interval(t[2], lo, hi, d)
    if k == "+":
        return (a[0] + b[0], a[1] + b[1]), (da[0] + db[0], da[1] + db[1])
    if k == "-":
        return (a[0] - b[1], a[1] - b[0]), (da[0] - db[1], da[1] - db[0])
    if k == "*":
        p, q = _imul(da, b), _imul(a, db)
        return _imul(a, b), (p[0] + q[0], p[1] + q[1])
    p, q = _imul(da, b), _imul(a, db)
    return _idiv(a, b), _idiv((p[0] - q[1], p[1] - q[0]), _imul(b, b))


def ipow_interval(a, b, n):
    if n == 0:
        return np.ones_like(a), np.ones_like(a)
    if n < 0:
        pa, pb = ipow_interval(a, b, -n)
        spans_zero = (pa <= 0.0) & (pb >= 0.0)
        return np.where(spans_zero, -np.inf, 1.0 / pb), np.where(spans_zero, np.inf, 1.0 / pa)
    pa, pb = _ipow(a, n), _ipow(b, n)
    if n % 2:
        return pa, pb
    lo = np.where((a <= 0.0) & (b >= 0.0), 0.0, np.minimum(pa, pb))
    return lo, np.maximum(pa, pb)


def trig_interval(a, b, cosine):
    """sin (or cos) over [a, b]: the endpoints' values, widened to +-1 where an extremum lies inside."""
    shift = np.pi / 2 if cosine else 0.0
    a2, b2 = a + shift, b + shift                      # cos x = sin(x + pi/2)
    fa, fb = np.sin(a2), np.sin(b2)
    lo, hi = np.minimum(fa, fb), np.maximum(fa, fb)
    # maxima at pi/2 + 2 k pi, minima at -pi/2 + 2 k pi
    has_max = np.floor((b2 - np.pi / 2) / (2 * np.pi)) >= np.ceil((a2 - np.pi / 2) / (2 * np.pi))
    has_min = np.floor((b2 + np.pi / 2) / (2 * np.pi)) >= np.ceil((a2 + np.pi / 2) / (2 * np.pi))
    wide = ~((b - a) < 2 * np.pi)
    return np.where(has_min | wide, -1.0, lo), np.where(has_max | wide, 1.0, hi)


# -- GLSL -----------------------------------------------------------------------------------
def _num(v: float) -> str:
    s = repr(float(v))
    if "e" not in s and "." not in s and "inf" not in s:
        s += ".0"
    return f"real({s})"


class _Emitter:
    """One statement per node: ``real vN = ...`` (value), ``real vN; real3 gN`` (dual) or
    ``real2 vN`` (interval), returning the name of the node's result."""

    def __init__(self, mode):
        self.mode = mode
        self.lines = []
        self.count = 0

    def new(self):
        self.count += 1
        return f"v{self.count}"

    def emit(self, t):
        return getattr(self, f"_{self.mode}")(t)

    # value
    def _value(self, t):
        k, v = t[0], self.new()
        if k == "num":
            e = _num(t[1])
        elif k == "var":
            e = f"p.{'xyz'[t[1]]}"
        elif k == "neg":
            e = f"-{self.emit(t[1])}"
        elif k == "pow":
            e = f"implicit_ipow({self.emit(t[1])}, {t[2]})"
        elif k == "call":
            args = [self.emit(a) for a in t[2:]]
            e = f"implicit_{t[1]}({', '.join(args)})"
        else:
            a, b = self.emit(t[1]), self.emit(t[2])
            e = f"{a} {k} {b}"
        self.lines.append(f"    real {v} = {e};")
        return v

    # dual: (value, gradient)
    def _dual(self, t):
        k, v = t[0], self.new()
        g = "g" + v[1:]
        if k == "num":
            val, grad = _num(t[1]), "real3(0.0)"
        elif k == "var":
            val, grad = f"p.{'xyz'[t[1]]}", f"real3({', '.join('1.0' if i == t[1] else '0.0' for i in range(3))})"
        elif k == "neg":
            a = self.emit(t[1])
            val, grad = f"-{a}", f"-g{a[1:]}"
        elif k == "pow":
            a = self.emit(t[1])
            n = t[2]
            val = f"implicit_ipow({a}, {n})"
            grad = "real3(0.0)" if n == 0 else f"(real({n}) * implicit_ipow({a}, {n - 1})) * g{a[1:]}"
        elif k == "call":
            name = t[1]
            if name in ("min", "max"):
                a, b = self.emit(t[2]), self.emit(t[3])
                pick = f"{a} <= {b}" if name == "min" else f"{a} >= {b}"
                val, grad = f"({pick}) ? {a} : {b}", f"({pick}) ? g{a[1:]} : g{b[1:]}"
            else:
                a = self.emit(t[2])
                ga = f"g{a[1:]}"
                val = f"implicit_{name}({a})"
                grad = {"sqrt": f"(0.5 / implicit_sqrt({a})) * {ga}", "abs": f"sign({a}) * {ga}",
                        "exp": f"implicit_exp({a}) * {ga}", "log": f"(1.0 / {a}) * {ga}",
                        "sin": f"implicit_cos({a}) * {ga}", "cos": f"-implicit_sin({a}) * {ga}"}[name]
        else:
            a, b = self.emit(t[1]), self.emit(t[2])
            ga, gb = f"g{a[1:]}", f"g{b[1:]}"
            val = f"{a} {k} {b}"
            grad = {"+": f"{ga} + {gb}", "-": f"{ga} - {gb}", "*": f"{ga} * {b} + {gb} * {a}",
                    "/": f"({ga} * {b} - {gb} * {a}) / ({b} * {b})"}[k]
        self.lines.append(f"    real {v} = {val};")
        self.lines.append(f"    real3 {g} = {grad};")
        return v

    # interval with its derivative along the ray: real2 vN (value), real2 wN (d/dt)
    def _interval(self, t):
        k, v = t[0], self.new()
        w = "w" + v[1:]
        if k == "num":
            e, de = f"real2({_num(t[1])})", "real2(0.0)"
        elif k == "var":
            c = "xyz"[t[1]]
            e, de = f"real2(lo.{c}, hi.{c})", f"real2(d.{c})"
        elif k == "neg":
            a = self.emit(t[1])
            e, de = f"-{a}.yx", f"-w{a[1:]}.yx"
        elif k == "pow":
            a = self.emit(t[1])
            n = t[2]
            e = f"iv_ipow({a}, {n})"
            de = "real2(0.0)" if n == 0 else f"iv_mul(iv_mul(real2(real({n})), iv_ipow({a}, {n - 1})), w{a[1:]})"
        elif k == "call":
            name = t[1]
            if name in ("min", "max"):
                a, b = self.emit(t[2]), self.emit(t[3])
                e = f"iv_{name}({a}, {b})"
                de = f"iv_{name}_slope({a}, {b}, w{a[1:]}, w{b[1:]})"
            else:
                a = self.emit(t[2])
                wa = f"w{a[1:]}"
                e = f"iv_{name}({a})"
                de = {"sqrt": f"iv_div({wa}, 2.0 * iv_sqrt({a}))", "abs": f"iv_mul(iv_sign({a}), {wa})",
                      "exp": f"iv_mul(iv_exp({a}), {wa})", "log": f"iv_div({wa}, {a})",
                      "sin": f"iv_mul(iv_cos({a}), {wa})", "cos": f"iv_mul(-iv_sin({a}).yx, {wa})"}[name]
        else:
            a, b = self.emit(t[1]), self.emit(t[2])
            wa, wb = f"w{a[1:]}", f"w{b[1:]}"
            e = {"+": f"{a} + {b}", "-": f"{a} - {b}.yx", "*": f"iv_mul({a}, {b})", "/": f"iv_div({a}, {b})"}[k]
            de = {"+": f"{wa} + {wb}", "-": f"{wa} - {wb}.yx",
                  "*": f"iv_mul({wa}, {b}) + iv_mul({a}, {wb})",
                  "/": f"iv_div(iv_mul({wa}, {b}) - iv_mul({a}, {wb}).yx, iv_mul({b}, {b}))"}[k]
        self.lines.append(f"    real2 {v} = {e};" if k in ("num", "var") else f"    real2 {v} = iv_out({e});")
        self.lines.append(f"    real2 {w} = iv_out({de});")
        return v


def glsl_functions(tree, index: int) -> str:
    """The three GLSL functions of one expression: ``implicit_value_<i>(p)``,
    ``implicit_dual_<i>(p, out grad)`` and ``implicit_range_<i>(lo, hi)``."""
    out = []
    for mode, head, tail in (
            ("value", f"real implicit_value_{index}(real3 p) {{", "    return {r};"),
            ("dual", f"real implicit_dual_{index}(real3 p, out real3 grad) {{", "    grad = g{rg};\n    return {r};"),
            ("interval", f"real4 implicit_range_{index}(real3 lo, real3 hi, real3 d) {{",
             "    return real4({r}, w{rg});")):
        e = _Emitter(mode)
        r = e.emit(tree)
        out += [head, *e.lines, tail.format(r=r, rg=r[1:]), "}"]
    return "\n".join(out)


def glsl_chunk(trees, texts) -> str:
    """The generated chunk of a set of expressions: each one's functions, the dispatch on the
    object's ``which`` (the expression's :func:`tree_id`), then the shipped ray caster
    ``primitives/implicit.glsl``."""
    ids = [tree_id(t) for t in trees]
    lines = ["// Generated from the implicit expressions below (gpuobjects/primitives/implicit_expr.py): do not edit.",
             *(f"//   f{i} = {t}" for i, t in zip(ids, texts)),
             "#include <primitives/implicit_ops.glsl>"]
    for i, tree in zip(ids, trees):
        lines.append(glsl_functions(tree, i))
    for name, sig, call, ret in (("value", "real3 p", "p", "real"), ("dual", "real3 p, out real3 grad", "p, grad", "real"),
                                 ("range", "real3 lo, real3 hi, real3 d", "lo, hi, d", "real4")):
        lines.append(f"{ret} implicit_{name}(int which, {sig}) {{")
        for i in ids[1:]:
            lines.append(f"    if (which == {i}) return implicit_{name}_{i}({call});")
        lines.append(f"    return implicit_{name}_{ids[0]}({call});")
        lines.append("}")
    lines.append("#include <primitives/implicit.glsl>")
    return "\n".join(lines) + "\n"


CHUNKS: dict[str, str] = {}
"""Generated chunks by include name (``generated/implicit/<key>.glsl``), registered by
:func:`register` as objects are made; served by :func:`gpuobjects.primitives.generated.chunk`."""
PREFIX = "generated/implicit/"
SET_DEFINE = "IMPLICIT_SET"
"""The define naming, by its :func:`register` key, the chunk of a frame's implicit occluders: a
frame whose exact shadow rays test implicit surfaces gives it to every program
(gpuobjects/gl/shadows.py), and a program with implicit chunks of its own (an implicit
receiver's, a CSG object's) gets one chunk of both (:func:`union`; the assembler,
gpuobjects/gl/shaders.py), since a program holds one. Its value is ``k`` and the key (a GLSL
identifier)."""
SET_CHUNK = f"{PREFIX}set.glsl"
"""The include name the occluders' loop (``<generated/occluders.glsl>``) gives the implicit
kind's chunk: the one :data:`SET_DEFINE` names."""
_IDS: dict[str, int] = {}
_EXPRESSIONS: dict[str, list] = {}
"""Each registered chunk's (tree, text) pairs, for :func:`union`."""


def tree_id(tree) -> int:
    """The expression's number in this process, an implicit object's ``which``: the same in
    every chunk that holds it, so a chunk of more expressions serves an object as well as its
    own (numbered as first seen; below 2^24, exact in the float32 row it is packed in)."""
    key = canonical(tree)
    if key not in _IDS and len(_IDS) >= 1 << 24:
        raise RuntimeError("more than 2^24 distinct implicit expressions in one process")
    return _IDS.setdefault(key, len(_IDS))


def register(trees, texts) -> str:
    """The include name of the chunk of these expressions (made once per set; the order and
    repeats of ``trees`` do not matter)."""
    seen = {}
    for tree, text in zip(trees, texts):
        seen.setdefault(canonical(tree), (tree, text))
    pairs = [seen[c] for c in sorted(seen)]
    name = f"{PREFIX}{key_of([t for t, _ in pairs])}.glsl"
    if name not in CHUNKS:
        CHUNKS[name] = glsl_chunk([t for t, _ in pairs], [x for _, x in pairs])
        _EXPRESSIONS[name] = pairs
    return name


def union(names) -> str:
    """The include name of the chunk of every expression of the registered chunks ``names``."""
    pairs = [pair for name in names for pair in _EXPRESSIONS[name]]
    return register([t for t, _ in pairs], [x for _, x in pairs])


def set_define(name: str) -> str:
    """The value of :data:`SET_DEFINE` for the chunk registered as ``name``."""
    return "k" + name[len(PREFIX):-len(".glsl")]


def set_chunk(value: str) -> str:
    """The include name :data:`SET_DEFINE`'s ``value`` names."""
    return f"{PREFIX}{value[1:]}.glsl"


__all__ = ["CHUNKS", "FUNCTIONS", "PREFIX", "SET_CHUNK", "SET_DEFINE", "canonical", "dual", "glsl_chunk", "interval",
           "key_of", "parse", "register", "set_chunk", "set_define", "tree_id", "union", "value"]
