"""The compiled rigid fit of :func:`.fits.fit_nodes` (numba; the numpy function stays as its
test oracle): per node, per frame the principal axis of its markers oriented away from the
parent's distal end, the length six times their spread along it, the joint at the
segment's proximal end (docs/model.md section 6, launch states)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["fit_nodes_kernel"]


@njit(cache=True)
def _principal_axis(a, b, c):
    """The largest eigenvalue of [[a, b], [b, c]] and a unit eigenvector of it."""
    half = 0.5 * (a - c)
    lam = 0.5 * (a + c) + math.sqrt(half * half + b * b)
    # of the two (equivalent) eigenvector formulas, the one with the larger norm
    u1, u2 = lam - c, b
    v1, v2 = b, lam - a
    n_u, n_v = u1 * u1 + u2 * u2, v1 * v1 + v2 * v2
    if n_u >= n_v:
        if n_u == 0.0:
            return lam, 1.0, 0.0
        r = math.sqrt(n_u)
        return lam, u1 / r, u2 / r
    r = math.sqrt(n_v)
    return lam, v1 / r, v2 / r


@njit(cache=True)
def _fit_geometry(X, M, members, parent_end, prior_len, theta_k, T_k):
    """:func:`.fits.fit_geometry` for one node into ``theta_k`` (F,) and ``T_k`` (F, 2);
    returns its s_yh."""
    F = X.shape[1]
    n = members.size
    mean = np.empty((F, 2))
    ok = np.zeros(F, dtype=np.bool_)
    for f in range(F):
        w_sum, m1, m2 = 0.0, 0.0, 0.0
        for j in range(n):
            i = members[j]
            w = M[i, f]
            w_sum += w
            m1 += w * X[i, f, 0]
            m2 += w * X[i, f, 1]
        if w_sum > 0:
            ok[f] = True
            mean[f, 0], mean[f, 1] = m1 / w_sum, m2 / w_sum
    # frames with no observed member: the nearest frame that has one (the earlier on ties);
    # no frame observed: the origin (plain loops: they compile in a fraction of the time)
    n_ok = 0
    for f in range(F):
        n_ok += ok[f]
    if n_ok < F:
        filled = np.zeros((F, 2))
        if n_ok > 0:
            for f in range(F):
                best, best_d = f, 0
                if not ok[f]:
                    best, best_d = -1, F + 1
                    for g in range(F):
                        if ok[g] and abs(f - g) < best_d:
                            best, best_d = g, abs(f - g)
                filled[f, 0], filled[f, 1] = mean[best, 0], mean[best, 1]
        mean = filled
    tiny_var = 1e-12 * prior_len * prior_len
    ang = np.empty(F)
    e = np.empty((F, 2))
    for f in range(F):
        c11, c12, c22 = 0.0, 0.0, 0.0
        for j in range(n):
            i = members[j]
            w = M[i, f]
            d1, d2 = X[i, f, 0] - mean[f, 0], X[i, f, 1] - mean[f, 1]
            c11 += w * d1 * d1
            c12 += w * d1 * d2
            c22 += w * d2 * d2
        lam, v1, v2 = _principal_axis(c11, c12, c22)
        away1, away2 = mean[f, 0] - parent_end[f, 0], mean[f, 1] - parent_end[f, 1]
        if not lam > tiny_var:
            v1, v2 = away1, away2
        if v1 == 0.0 and v2 == 0.0:
            v1, v2 = 1.0, 0.0
        if math.hypot(away1, away2) > 1e-3 * prior_len or f == 0:
            r1, r2 = away1, away2
        else:
            r1, r2 = math.cos(ang[f - 1]), math.sin(ang[f - 1])
        if v1 * r1 + v2 * r2 < 0:
            v1, v2 = -v1, -v2
        ang[f] = math.atan2(v2, v1)
        e[f, 0], e[f, 1] = math.cos(ang[f]), math.sin(ang[f])
    # the length: six times the spread along the axis
    total, sq = 0.0, 0.0
    for f in range(F):
        for j in range(n):
            i = members[j]
            w = M[i, f]
            total += w
            p = (X[i, f, 0] - mean[f, 0]) * e[f, 0] + (X[i, f, 1] - mean[f, 1]) * e[f, 1]
            sq += w * p * p
    spread = math.sqrt(sq / total) if total > 0 else 0.0
    length = 6.0 * spread if n >= 3 and spread > 1e-6 * prior_len else prior_len
    for f in range(F):
        theta_k[f] = ang[f]
        T_k[f, 0] = mean[f, 0] - 0.5 * length * e[f, 0]
        T_k[f, 1] = mean[f, 1] - 0.5 * length * e[f, 1]
    return 36.0 / (length * length)


@njit(cache=True)
def fit_nodes_kernel(X, M, parents, indicators, theta, T, s_yh, s_x, s_yv, s_T, nodes,
                     prior_len, s_x_mean, s_yv_mean, s_T_mean):
    """:func:`.fits.fit_nodes` on the state arrays (changed in place), ``nodes`` parents
    first: each node's rigid fit given its parent's current distal end, its other
    precisions at the prior means."""
    F = theta.shape[1]
    parent_end = np.empty((F, 2))
    for node in nodes:
        p = parents[node]
        length = 6.0 / math.sqrt(s_yh[p]) if p > 0 else 0.0
        for f in range(F):
            parent_end[f, 0] = T[p, f, 0] + length * math.cos(theta[p, f])
            parent_end[f, 1] = T[p, f, 1] + length * math.sin(theta[p, f])
        n = 0
        for i in range(indicators.size):
            n += indicators[i] == node
        members = np.empty(n, dtype=np.int64)
        n = 0
        for i in range(indicators.size):
            if indicators[i] == node:
                members[n] = i
                n += 1
        s_yh[node] = _fit_geometry(X, M, members, parent_end, prior_len, theta[node],
                                   T[node])
        s_x[node] = s_x_mean
        s_yv[node] = s_yv_mean
        s_T[node] = s_T_mean
