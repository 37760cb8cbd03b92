"""Special functions for compiled kernels: scipy's own ``i0e`` and ``gammaln``, called from
numba code by symbol (so kernels that use them can be cached on disk), and the log densities
built on them (docs/model.md section 2: ``log I0(k) = log i0e(k) + k``)."""

from __future__ import annotations

import math

import llvmlite.binding as llvm
from numba import njit, types
from numba.extending import get_cython_function_address

__all__ = ["gamma_logpdf1", "gammaln1", "i0e1", "log_i0_1", "normal_logpdf1",
           "vonmises_logpdf1"]

_SIGNATURE = types.float64(types.float64)


def _external(name: str):
    """scipy.special's ``name`` (double -> double) as a numba external function."""
    symbol = f"bnptree_scipy_{name}"
    llvm.add_symbol(symbol, get_cython_function_address("scipy.special.cython_special", name))
    return types.ExternalFunction(symbol, _SIGNATURE)


i0e1 = _external("i0e")
gammaln1 = _external("gammaln")

LOG_2PI = math.log(2.0 * math.pi)


@njit(cache=True)
def log_i0_1(kappa):
    """``log I0(kappa)`` for one kappa >= 0, as ``log(i0e(kappa)) + kappa``."""
    k = abs(kappa)
    return math.log(i0e1(k)) + k


@njit(cache=True)
def vonmises_logpdf1(theta, mu, kappa):
    """Log density of vM(mu, kappa) at theta."""
    return kappa * math.cos(theta - mu) - LOG_2PI - log_i0_1(kappa)


@njit(cache=True)
def gamma_logpdf1(x, shape, rate):
    """Log density of Gamma(shape, rate) at x (``-inf`` for x <= 0)."""
    if x <= 0.0:
        return -math.inf
    return shape * math.log(rate) - gammaln1(shape) + (shape - 1.0) * math.log(x) - rate * x


@njit(cache=True)
def normal_logpdf1(x, mean, precision):
    """Log density of a normal with the given precision at x."""
    d = x - mean
    return 0.5 * (math.log(precision) - LOG_2PI) - 0.5 * precision * d * d
