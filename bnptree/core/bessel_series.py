"""``i0e(x) = exp(-x) I0(x)`` for many x at once, as piecewise Chebyshev series: the matrix
Fisher normaliser's quadrature (docs/model.md section 10) takes about a hundred of them per
value, and the 2-D launch alignment's score (:func:`sum_log_i0`) one per frame and turn.

scipy's ``i0e`` (:func:`bnptree.core.special.i0e1`) is one external call per value whose
Chebyshev recurrence is a chain of about 30 dependent steps. Here the series are fitted to
scipy's own values when the module loads: on ten pieces of [0, 32] in x (``EDGES``), short
enough for 12 to 15 terms, and as ``sqrt(x) i0e(x)`` in w = 32 / x on [32, inf) (8 terms),
within 3e-15 of scipy's values (tested); :func:`i0e4` steps the recurrences of four
arguments together, so that independent steps overlap.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.polynomial import chebyshev
from scipy.special import i0e

__all__ = ["DEGREES", "EDGES", "TAIL", "i0e4", "series_coefficients", "sum_log_i0"]

EDGES = (0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0, 32.0)  # the pieces below TAIL
TAIL = 32.0
# terms per piece (the last: the tail), the fewest within 3e-15 of scipy's values
DEGREES = (14, 13, 13, 12, 14, 13, 15, 13, 15, 13, 8)
_FIT_DEGREE = 80  # the interpolant each series is the start of


def series_coefficients() -> np.ndarray:
    """The Chebyshev coefficients (piece, term): interpolants of degree ``_FIT_DEGREE`` at
    Chebyshev points, truncated to the piece's ``DEGREES`` terms and padded with zeros."""
    rows = []
    for j in range(len(EDGES)):
        if j < len(EDGES) - 1:
            lo, hi = EDGES[j], EDGES[j + 1]

            def f(t, lo=lo, hi=hi):
                return i0e(lo + 0.5 * (hi - lo) * (t + 1.0))
        else:
            def f(t):
                w = 0.5 * (t + 1.0)  # w = TAIL / x
                x = TAIL / np.where(w > 0.0, w, 1.0)
                return np.where(w > 0.0, np.sqrt(x) * i0e(x), 1.0 / math.sqrt(2.0 * math.pi))
        row = np.zeros(max(DEGREES))
        row[:DEGREES[j]] = chebyshev.chebinterpolate(f, _FIT_DEGREE)[:DEGREES[j]]
        rows.append(row)
    return np.array(rows)


_COEF = series_coefficients()
_LAST = len(EDGES) - 1  # the tail's piece
_DEG = np.array(DEGREES)
# the piece of each x below TAIL, by floor(x)
_PIECE_OF = np.searchsorted(np.array(EDGES), np.arange(int(TAIL)), side="right") - 1


@njit(cache=True, inline="always")
def _start(x):
    """The piece of x and twice its argument in [-1, 1]."""
    if x < TAIL:
        k = _PIECE_OF[int(x)]
        lo, hi = EDGES[k], EDGES[k + 1]
        return k, 2.0 * (2.0 * x - lo - hi) / (hi - lo)
    return _LAST, 2.0 * (2.0 * TAIL / x - 1.0)


@njit(cache=True, inline="always")
def _finish(x, k, t2, b1, b2):
    """The series' value from Clenshaw's last two terms (``sqrt(x) i0e(x)`` on the tail)."""
    f = _COEF[k, 0] + 0.5 * t2 * b1 - b2
    if k == _LAST:
        return f / math.sqrt(x)
    return 1.0 if x == 0.0 else f


@njit(cache=True)
def i0e4(x0, x1, x2, x3):
    """``(i0e(x0), i0e(x1), i0e(x2), i0e(x3))`` for x >= 0: four Clenshaw recurrences
    stepped together (four independent chains, which the processor overlaps)."""
    k0, u0 = _start(x0)
    k1, u1 = _start(x1)
    k2, u2 = _start(x2)
    k3, u3 = _start(x3)
    a0 = a1 = a2 = a3 = 0.0  # b_{m+1} of each chain
    c0 = c1 = c2 = c3 = 0.0  # b_{m+2}
    top = max(max(_DEG[k0], _DEG[k1]), max(_DEG[k2], _DEG[k3]))
    for m in range(top - 1, 0, -1):  # a shorter series' leading zeros leave its chain at 0
        n0 = u0 * a0 + (_COEF[k0, m] - c0)
        n1 = u1 * a1 + (_COEF[k1, m] - c1)
        n2 = u2 * a2 + (_COEF[k2, m] - c2)
        n3 = u3 * a3 + (_COEF[k3, m] - c3)
        c0, c1, c2, c3 = a0, a1, a2, a3
        a0, a1, a2, a3 = n0, n1, n2, n3
    return (_finish(x0, k0, u0, a0, c0), _finish(x1, k1, u1, a1, c1),
            _finish(x2, k2, u2, a2, c2), _finish(x3, k3, u3, a3, c3))


@njit(cache=True)
def sum_log_i0(kappa):
    """``sum_n log I0(kappa_n)`` for kappa >= 0 (n,), four at a time through :func:`i0e4`:
    within about 3e-15 per term of scipy's values, for scores that are compared (a launch
    alignment's grid), not for densities."""
    n = kappa.size
    total = 0.0
    j = 0
    while j + 4 <= n:
        v0, v1, v2, v3 = i0e4(kappa[j], kappa[j + 1], kappa[j + 2], kappa[j + 3])
        total += (math.log(v0) + math.log(v1)) + (math.log(v2) + math.log(v3))
        total += (kappa[j] + kappa[j + 1]) + (kappa[j + 2] + kappa[j + 3])
        j += 4
    r = n - j  # the last one to three, the others' places taken by zeros
    if r:
        v = i0e4(kappa[j], kappa[j + 1] if r > 1 else 0.0, kappa[j + 2] if r > 2 else 0.0,
                 0.0)
        for m in range(r):
            total += math.log(v[m]) + kappa[j + m]
    return total
