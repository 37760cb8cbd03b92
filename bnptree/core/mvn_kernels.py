"""Compiled Gaussian draws in canonical form, N(Lam^{-1} h, Lam^{-1}), with their log
densities, written with plain loops (no LAPACK call, so they compile in a fraction of the
time): a dense precision by one Cholesky factorisation, and a precision
``diag(D) - W W^T`` with fewer columns in W than rows by the Woodbury identity. The draws
take their standard normals from the caller's Generator in the order of the numpy oracles
(:func:`bnptree.models.stick2d.scan.mvn_draw_logpdf` and ``mvn_draw_logpdf_lowrank``)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .special import LOG_2PI

__all__ = ["cholesky_lower", "lower_solve", "mvn_draw", "mvn_draw_lowrank"]


@njit(cache=True)
def cholesky_lower(A):
    """The lower-triangular L with ``A = L L^T``; raises if A is not positive definite."""
    n = A.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            raise np.linalg.LinAlgError("the precision is not positive definite")
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
    return L


@njit(cache=True)
def lower_solve(L, b, transpose):
    """``L x = b`` (or ``L^T x = b`` with ``transpose``) for lower-triangular L."""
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
def mvn_draw(h, Lam, rng, has_target, value):
    """A draw from N(Lam^{-1} h, Lam^{-1}) (or ``value`` when ``has_target``) and its log
    density: ``Lam = L L^T``, mean from two triangular solves, draw ``mean + L^{-T} z``."""
    n = h.size
    L = cholesky_lower(Lam)
    mean = lower_solve(L, lower_solve(L, h, False), True)
    if has_target:
        v = value.copy()
    else:
        z = np.empty(n)
        for i in range(n):
            z[i] = rng.standard_normal()
        v = mean + lower_solve(L, z, True)
    quad = 0.0
    logdet = 0.0
    for i in range(n):  # |L^T (v - mean)|^2
        s = 0.0
        for j in range(i, n):
            s += L[j, i] * (v[j] - mean[j])
        quad += s * s
        logdet += math.log(L[i, i])
    return v, logdet - 0.5 * n * LOG_2PI - 0.5 * quad


@njit(cache=True)
def mvn_draw_lowrank(h, D, W, rng, has_target, value):
    """As :func:`mvn_draw` for ``Lam = diag(D) - W W^T``, W (n, r) with r < n, in
    O(n r^2): with ``V = D^{-1/2} W`` and ``Q = I - V^T V = L_Q L_Q^T``,
    ``Lam^{-1} = D^{-1/2} (I + V Q^{-1} V^T) D^{-1/2}``, a draw is
    ``mean + D^{-1/2} (z1 + V L_Q^{-T} z2)`` (z1 then z2 from ``rng``), and
    ``log det Lam = sum log D + log det Q``."""
    n, r = W.shape
    sd = np.empty(n)
    for i in range(n):
        sd[i] = 1.0 / math.sqrt(D[i])
    V = np.empty((n, r))
    for i in range(n):
        for a in range(r):
            V[i, a] = W[i, a] * sd[i]
    Q = np.zeros((r, r))
    for a in range(r):
        for b in range(a + 1):
            s = 0.0
            for i in range(n):
                s += V[i, a] * V[i, b]
            Q[a, b] = -s
            Q[b, a] = -s
        Q[a, a] += 1.0
    LQ = cholesky_lower(Q)
    hs = h * sd
    g = np.zeros(r)
    for a in range(r):
        for i in range(n):
            g[a] += V[i, a] * hs[i]
    t = lower_solve(LQ, lower_solve(LQ, g, False), True)
    mean = np.empty(n)
    for i in range(n):
        s = hs[i]
        for a in range(r):
            s += V[i, a] * t[a]
        mean[i] = sd[i] * s
    if has_target:
        v = value.copy()
    else:
        z1 = np.empty(n)
        for i in range(n):
            z1[i] = rng.standard_normal()
        z2 = np.empty(r)
        for a in range(r):
            z2[a] = rng.standard_normal()
        e = lower_solve(LQ, z2, True)
        v = np.empty(n)
        for i in range(n):
            s = z1[i]
            for a in range(r):
                s += V[i, a] * e[a]
            v[i] = mean[i] + sd[i] * s
    quad = 0.0
    logdet = 0.0
    for i in range(n):
        d = v[i] - mean[i]
        quad += D[i] * d * d
        logdet += math.log(D[i])
    for a in range(r):
        s = 0.0
        for i in range(n):
            s += W[i, a] * (v[i] - mean[i])
        quad -= s * s
        logdet += 2.0 * math.log(LQ[a, a])
    return v, 0.5 * logdet - 0.5 * n * LOG_2PI - 0.5 * quad
