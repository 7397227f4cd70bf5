"""Textbook ray casting of every primitive, in any number system.

The formulas are the ones a first implementation writes: the quadratic
``(-b +- sqrt(b^2 - 4ac)) / 2a`` in world coordinates, slabs as world planes
``n . x <= w``, Moller-Trumbore for triangles. Each kind writes its own once,
vectorised over rays (``textbook_crossings``, with the helpers of
:mod:`gpuobjects.primitives.naive`), and they run here in two number systems
(:class:`Arithmetic`):

* ``FLOAT32``: NumPy float32 on world-space data, the *naive* formulation
  the stress matrix (:mod:`gpuobjects.compare.stress`) sets against the
  robust renderer: no camera-relative coordinates, no stable quadratic;
* ``exact()``: mpmath at 40 significant digits on the very float64 inputs
  the twin sees, the arbitrary-precision *oracle* the float64 twin is
  checked against (cancellation in ``b^2 - 4ac`` costs at most the 16
  digits a float64 input carries, which 40 digits absorb).

``first_hit(obj, origins, dirs, t_min, t_max, arith)`` returns the ray
parameter of the nearest crossing in [t_min, t_max] (+inf on a miss), as
float64. Semantics follow the twin (``gpuobjects.primitives``): closed
solids are their surfaces, CSG shows the first change of the tree's inside
state.
"""

from __future__ import annotations

from dataclasses import dataclass

import mpmath
import numpy as np


@dataclass(frozen=True)
class Arithmetic:
    """A number system for vectorised code: arrays of its numbers over rays."""

    name: str
    array: object           # float64 ndarray -> array in this system
    scalar: object          # float -> scalar in this system
    sqrt: object
    to_float: object        # array -> float64 ndarray

    def where(self, cond, a, b):
        return np.where(cond, a, b)


FLOAT32 = Arithmetic(
    "float32",
    array=lambda x: np.asarray(x, dtype=np.float32),
    scalar=np.float32,
    sqrt=np.sqrt,
    to_float=lambda x: np.asarray(x, dtype=np.float64),
)


def exact(digits: int = 40) -> Arithmetic:
    """mpmath arithmetic with ``digits`` significant digits (sets mpmath's global precision)."""
    mpmath.mp.dps = digits
    to_mpf = np.vectorize(mpmath.mpf, otypes=[object])
    return Arithmetic(
        f"mpmath {digits} digits",
        array=lambda x: to_mpf(np.asarray(x, dtype=np.float64)),
        scalar=lambda x: mpmath.mpf(float(x)),
        sqrt=np.vectorize(mpmath.sqrt, otypes=[object]),
        to_float=lambda x: np.array([float(v) for v in np.ravel(x)]).reshape(np.shape(x)),
    )


def first_hit(obj, origins, dirs, t_min, t_max, A: Arithmetic) -> np.ndarray:
    """Nearest crossing in [t_min, t_max] per ray (float64, +inf on a miss), computed in ``A``
    by the kind's own textbook formulas (``textbook_first_hit``)."""
    o = tuple(A.array(origins[:, i]) for i in range(3))
    d = tuple(A.array(dirs[:, i]) for i in range(3))
    lo, hi = A.array(t_min), A.array(t_max)
    with np.errstate(all="ignore"):
        return A.to_float(obj.textbook_first_hit(o, d, lo, hi, A))
