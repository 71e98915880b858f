"""Round-off bounds for tests that compare two floating-point computations of one quantity.

Two computations that are equal in exact arithmetic differ in floating point by their rounding,
and how much depends on the machine, not only on the formula: BLAS (``@``, ``np.dot``) picks its
kernel, its summation order and its use of fused multiply-add by CPU, and libm or numpy's SIMD
paths give sin, cos, exp, ... to within a few ulps, not to the last bit. A tolerance of a few ulps
of a sum therefore holds on one CPU and fails on another; it tests no physics either way.

The bound used instead: ``n`` roundings, each at most one unit of ``eps`` times the largest
magnitude they touch (``of``). ``n`` is counted generously from the operations in the longer of
the two computations and written beside each use with what it counts. A wrong formula (a sign, a
factor, a swapped axis) moves the result by order ``of``, some 1e13 times more, so the bound still
fails every mistake a test is there to catch.

Comparisons that are exact in floating point as well (a copy, a sign flip, a multiplication by a
power of two, one correctly rounded operation repeated in the same order) assert equality
instead, and say so.
"""

from __future__ import annotations

import numpy as np

#: The spacing of float64 numbers at 1, 2**-52. [-]
EPS = float(np.finfo(np.float64).eps)


def ulps(n: float, of: float = 1.0) -> float:
    """Return the round-off bound of ``n`` roundings on magnitudes up to ``of``: ``n eps |of|``.

    n : the number of roundings counted (operations, terms of a sum, a few ulps per libm call).
    of : the largest magnitude involved, in the unit of the compared values; 1 for a relative
        tolerance (``rel=``, ``rtol=``).
    """
    return float(n) * EPS * abs(float(of))
