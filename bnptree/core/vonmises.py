"""The von Mises sampler as a compiled kernel: Best & Fisher's (1979) rejection sampler,
written so that every quantity it tests is computed without cancellation, which makes it
exact (up to rounding) for every concentration from 0 to beyond 1e12 (numpy's own sampler
switches to a wrapped normal above 1e6). The uniforms come from the caller's
``numpy.random.Generator``: three per trial (angle, acceptance, sign), one trial in most
draws."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .rng_handle import as_generator, handle

__all__ = ["vonmises_draw", "vonmises_fill", "vonmises_one", "vonmises_sample", "wrap"]


@njit(cache=True)
def vonmises_draw(rng, kappa):
    """One draw from vM(0, kappa), kappa >= 0, in [-pi, pi].

    Best & Fisher's envelope is a wrapped Cauchy with ``rho = (r - sqrt(2 r)) / (2 kappa)``,
    ``r = 1 + sqrt(1 + 4 kappa^2)``; with ``s = (1 + rho^2) / (2 rho) = 1 + delta`` a trial
    takes ``Z = cos(pi U)``, ``W = (1 + s Z) / (s + Z)`` and ``Y = kappa (s - W)``, accepts
    when ``Y (2 - Y) >= V`` or ``log(Y / V) + 1 - Y >= 0``, and returns ``+-arccos W``.
    Below, rho, 1 - rho, delta, Y and 1 - W are each written in a form free of cancellation
    (Z through t = tan(pi U / 2)).
    """
    rng = as_generator(rng)
    if kappa == 0.0:
        return math.pi * (2.0 * rng.random() - 1.0)
    q = math.sqrt(1.0 + 4.0 * kappa * kappa)
    r = 1.0 + q
    rho = 2.0 * kappa * math.sqrt(r) / ((q + 1.0) * (math.sqrt(r) + math.sqrt(2.0)))
    if rho < 0.5:
        one_minus_rho = 1.0 - rho
    else:  # 1 - rho = (sqrt(2 r) - 1 - 1 / (q + 2 kappa)) / (2 kappa)
        one_minus_rho = (math.sqrt(2.0 * r) - 1.0 - 1.0 / (q + 2.0 * kappa)) / (2.0 * kappa)
    delta = one_minus_rho * one_minus_rho / (2.0 * rho)  # s - 1
    while True:
        t = math.tan(0.5 * math.pi * rng.random())
        t2 = t * t
        # with t = tan(pi U / 2): (1 - Z) / 2 = t^2 / (1 + t^2), (1 + Z) / 2 = 1 / (1 + t^2)
        s_plus_z = delta + 2.0 / (1.0 + t2)
        Y = kappa * delta * (2.0 + delta) / s_plus_z
        V = rng.random()
        if Y * (2.0 - Y) - V >= 0.0 or math.log(Y / V) + 1.0 - Y >= 0.0:
            break
    one_minus_w = 2.0 * delta * t2 / ((1.0 + t2) * s_plus_z)
    theta = 2.0 * math.asin(min(1.0, math.sqrt(0.5 * one_minus_w)))
    return -theta if rng.random() < 0.5 else theta


@njit(cache=True)
def wrap(v):
    """An angle mapped to [-pi, pi)."""
    v = v + math.pi
    return v - 2.0 * math.pi * math.floor(v / (2.0 * math.pi)) - math.pi


@njit(cache=True)
def vonmises_one(rng, mu, kappa):
    """One draw from vM(mu, kappa) wrapped to [-pi, pi): :func:`vonmises_sample` of scalars
    (the same draw) without its array handling."""
    rng = as_generator(rng)
    return wrap(vonmises_draw(rng, kappa) + mu)


@njit(cache=True)
def vonmises_fill(rng, mu, kappa, out):
    """``out[n] = `` a draw from vM(mu[n], kappa[n]) wrapped to [-pi, pi), in index order
    (all three arrays flat and of one size)."""
    rng = as_generator(rng)
    for n in range(out.size):
        out[n] = vonmises_one(rng, mu[n], kappa[n])


def vonmises_sample(mu, kappa, rng, size=None) -> np.ndarray:
    """Draws from vM(mu, kappa) broadcast over ``mu``, ``kappa`` (and ``size``), in [-pi, pi)."""
    shape = np.broadcast_shapes(np.shape(mu), np.shape(kappa), () if size is None else
                                (size,) if np.ndim(size) == 0 else tuple(size))
    m = np.array(np.broadcast_to(np.asarray(mu, dtype=float), shape)).ravel()  # writable copies
    k = np.array(np.broadcast_to(np.asarray(kappa, dtype=float), shape)).ravel()
    out = np.empty(m.size)
    vonmises_fill(handle(rng), m, k, out)
    return out.reshape(shape)
