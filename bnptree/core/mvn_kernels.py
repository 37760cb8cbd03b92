"""Compiled Gaussian draws in canonical form, N(Lam^{-1} h, Lam^{-1}), with their log
densities: a dense precision by one Cholesky factorisation, and a precision
``diag(D) - W W^T`` with fewer columns in W than rows by the Woodbury identity. They take
their standard normals from the caller's Generator in the order of their numpy oracles
(:func:`bnptree.models.stick2d.scan.mvn_draw_logpdf` and ``mvn_draw_logpdf_lowrank``)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .rng_handle import as_generator
from .special import LOG_2PI

__all__ = ["lower_solve", "mvn_draw", "mvn_draw_lowrank"]


@njit(cache=True)
def lower_solve(L, b, transpose):
    """``L x = b`` (or ``L^T x = b``) for lower-triangular L."""
    n = b.size
    x = np.empty(n)
    if not transpose:
        for i in range(n):
            s = b[i]
            for j in range(i):
                s -= L[i, j] * x[j]
            x[i] = s / L[i, i]
    else:
        for i in range(n - 1, -1, -1):
            s = b[i]
            for j in range(i + 1, n):
                s -= L[j, i] * x[j]
            x[i] = s / L[i, i]
    return x


@njit(cache=True)
def mvn_draw_lowrank(h, D, W, rng, has_target, value):
    """Draw from N(Lam^{-1} h, Lam^{-1}), ``Lam = diag(D) - W W^T`` of low rank, in
    O(rows cols^2) (Woodbury)."""
    rng = as_generator(rng)
    n, r = W.shape
    sd = 1.0 / np.sqrt(D)
    V = W * sd.reshape(n, 1)
    Q = np.eye(r) - np.dot(V.T.copy(), V)
    LQ = np.linalg.cholesky(Q)
    g = np.dot(V.T.copy(), h * sd)
    t = lower_solve(LQ, lower_solve(LQ, g, False), True)
    mean = sd * (h * sd + np.dot(V, t))
    if has_target:
        v = value.copy()
    else:
        z1 = np.empty(n)
        for i in range(n):
            z1[i] = rng.standard_normal()
        z2 = np.empty(r)
        for i in range(r):
            z2[i] = rng.standard_normal()
        v = mean + sd * (z1 + np.dot(V, lower_solve(LQ, z2, True)))
    res = v - mean
    Wr = np.dot(W.T.copy(), res)
    quad = np.sum(D * res * res) - np.sum(Wr * Wr)
    logdet = np.sum(np.log(D))
    for i in range(r):
        logdet += 2.0 * math.log(LQ[i, i])
    return v, 0.5 * logdet - 0.5 * n * LOG_2PI - 0.5 * quad


@njit(cache=True)
def mvn_draw(h, Lam, rng, has_target, value):
    """Draw from N(Lam^{-1} h, Lam^{-1}) (or take ``value``); ``(draw, log density)``. One
    Cholesky factorisation Lam = L L^T and triangular solves."""
    rng = as_generator(rng)
    n = h.size
    L = np.linalg.cholesky(Lam)  # LAPACK: at F in the hundreds this is the scan's cost
    mean = lower_solve(L, lower_solve(L, h, False), True)
    if has_target:
        v = value.copy()
    else:
        z = np.empty(n)
        for i in range(n):
            z[i] = rng.standard_normal()
        v = lower_solve(L, z, True) + mean
    quad = 0.0
    logdet = 0.0
    for i in range(n):  # |L^T (v - mean)|^2
        s = 0.0
        for j in range(i, n):
            s += L[j, i] * (v[j] - mean[j])
        quad += s * s
        logdet += math.log(L[i, i])
    return v, logdet - 0.5 * n * LOG_2PI - 0.5 * quad
