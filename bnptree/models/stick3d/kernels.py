"""Compiled kernels of the 3-D stick model (docs/performance.md): the rotation chain of the
base distribution, the rotation update and the log joint's data and base terms. Each takes
arrays, scalars and the chain's Generator and makes the same draws in the same order as the
numpy code it replaces (:func:`.base.sample_rotation_chain`, :func:`.updates.update_R`, the
rotations of :func:`.scan.param_scan`, :func:`.likelihood.log_lik_data`,
:func:`.base.log_base`, :func:`.likelihood.woodbury_log_lik`), which stays as its test
oracle."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...core.matrix_fisher import (
    mf_draw,
    mf_draw_logpdf,
    mf_draw_pair,
    mf_draw_scaled,
    mf_log_normaliser_pair,
    pair_series1,
)
from ...core.rng_handle import as_generator
from ...core.special import LOG_2PI, gamma_logpdf1
from ..stick2d.kernels import stick_length

__all__ = ["log_base_nodes", "log_lik_markers", "rotation_chain", "rotation_update",
           "scan_rotations", "woodbury_paired", "woodbury_rows", "woodbury_table"]


@njit(cache=True)
def rotation_chain(R_parent, kappa_rho, kappa_nd, rng):
    """R_k1 ~ MF(kappa_rho R_rho,1), R_kf ~ MF(kappa_nd R_k,f-1 + kappa_rho R_rho,f) for B
    nodes (B, F, 3, 3): frames outer, nodes inner."""
    rng = as_generator(rng)
    B, F = R_parent.shape[0], R_parent.shape[1]
    R = np.empty((B, F, 3, 3))
    for f in range(F):
        for b in range(B):
            if f == 0:
                R[b, f] = mf_draw_scaled(rng, kappa_rho, np.ascontiguousarray(R_parent[b, 0]))
            else:
                R[b, f] = mf_draw_pair(rng, kappa_nd, np.ascontiguousarray(R[b, f - 1]),
                                       kappa_rho, np.ascontiguousarray(R_parent[b, f]))
    return R


@njit(cache=True)
def _cos(P, Q):
    """cos of the angle between two rotations."""
    t = 0.0
    for a in range(3):
        for b in range(3):
            t += P[a, b] * Q[a, b]
    return 0.5 * (t - 1.0)


@njit(cache=True)
def _g(R, parents, k, f, kappa_rho, kappa_nd, series, lo, hi, coef):
    """g(R_kf) (docs/model.md section 10) with the rotations in R, the pair normaliser as
    in :func:`_log_c_pair`."""
    K1, F = R.shape[0], R.shape[1]
    g = 0.0
    if f < F - 1:
        g -= _log_c_pair(kappa_nd, kappa_rho, _cos(R[k, f], R[parents[k], f + 1]), series,
                         lo, hi, coef)
    if f > 0:
        for c in range(1, K1):
            if parents[c] == k:
                g -= _log_c_pair(kappa_nd, kappa_rho, _cos(R[c, f - 1], R[k, f]), series, lo,
                                 hi, coef)
    return g


@njit(cache=True)
def rotation_update(R, A0, parents, depth, kappa_rho, kappa_nd, rng, series, lo, hi, coef):
    """The rotation update in place on R (K+1, F, 3, 3): for each block (depth parity 1
    then 0, frame parity 0 then 1), every site's proposal from MF(prior terms + A0) in
    row-major order, then one uniform per site; returns (proposed, accepted). g's pair
    normalisers as in :func:`_log_c_pair` (the table of
    :func:`~bnptree.core.matrix_fisher.pair_table`, as the log joint evaluates them)."""
    rng = as_generator(rng)
    K1, F = R.shape[0], R.shape[1]
    n_prop = 0
    n_acc = 0
    for dpar in (1, 0):
        rows = [k for k in range(1, K1) if depth[k] % 2 == dpar]
        if len(rows) == 0:
            continue
        for fpar in (0, 1):
            cols = [f for f in range(F) if f % 2 == fpar]
            n = len(rows) * len(cols)
            prop = np.empty((n, 3, 3))
            g_old = np.empty(n)
            j = 0
            for k in rows:
                for f in cols:
                    A = A0[k, f] + kappa_rho * R[parents[k], f]
                    if f > 0:
                        A = A + kappa_nd * R[k, f - 1]
                    if f < F - 1:
                        A = A + kappa_nd * R[k, f + 1]
                    for c in range(1, K1):
                        if parents[c] == k:
                            A = A + kappa_rho * R[c, f]
                    prop[j] = mf_draw(rng, np.ascontiguousarray(A))
                    j += 1
            j = 0
            for k in rows:
                for f in cols:
                    g_old[j] = _g(R, parents, k, f, kappa_rho, kappa_nd, series, lo, hi,
                                       coef)
                    j += 1
            old = np.empty((n, 3, 3))
            j = 0
            for k in rows:
                for f in cols:
                    old[j] = R[k, f]
                    R[k, f] = prop[j]
                    j += 1
            g_new = np.empty(n)
            j = 0
            for k in rows:
                for f in cols:
                    g_new[j] = _g(R, parents, k, f, kappa_rho, kappa_nd, series, lo, hi,
                                       coef)
                    j += 1
            j = 0
            for k in rows:
                for f in cols:
                    n_prop += 1
                    if math.log(rng.random()) < g_new[j] - g_old[j]:
                        n_acc += 1
                    else:
                        R[k, f] = old[j]
                    j += 1
    return n_prop, n_acc


@njit(cache=True)
def scan_rotations(R, A0, parents, node, kappa_rho, kappa_nd, rng, has_target, R_target):
    """The split-merge scan's rotations of ``node`` in place on R: even then odd frames,
    each from MF(prior terms + A0[f]) (or set to ``R_target[f]`` when ``has_target``);
    returns the log density of the values taken."""
    rng = as_generator(rng)
    K1, F = R.shape[0], R.shape[1]
    logq = 0.0
    for fpar in (0, 1):
        prior = np.zeros((F, 3, 3))
        for f in range(fpar, F, 2):
            A = A0[f] + kappa_rho * R[parents[node], f]
            if f > 0:
                A = A + kappa_nd * R[node, f - 1]
            if f < F - 1:
                A = A + kappa_nd * R[node, f + 1]
            for c in range(1, K1):
                if parents[c] == node:
                    A = A + kappa_rho * R[c, f]
            prior[f] = A
        for f in range(fpar, F, 2):
            new, lq = mf_draw_logpdf(rng, np.ascontiguousarray(prior[f]), has_target,
                                     np.ascontiguousarray(R_target[f]))
            logq += lq
            R[node, f] = new
    return logq


@njit(cache=True)
def log_lik_markers(X, M, Fi, indicators, R, T, s_x, s_yh, s_yv, y):
    """Per marker log p(y_i | phi) + log p(x_i | y_i, phi) (:func:`.likelihood.log_lik_data`)."""
    I, F = M.shape
    out = np.empty(I)
    for i in range(I):
        k = indicators[i]
        half = 3.0 / math.sqrt(s_yh[k])
        ly = (0.5 * math.log(s_yh[k]) + math.log(s_yv[k]) - 1.5 * LOG_2PI
              - 0.5 * s_yh[k] * (y[i, 0] - half) ** 2
              - 0.5 * s_yv[k] * (y[i, 1] ** 2 + y[i, 2] ** 2))
        sq = 0.0
        for f in range(F):
            m = M[i, f]
            if m == 0.0:
                continue
            for a in range(3):
                e = X[i, f, a] - T[k, f, a]
                for b in range(3):
                    e -= R[k, f, a, b] * y[i, b]
                sq += m * e * e
        out[i] = ly + 1.5 * Fi[i] * (math.log(s_x[k]) - LOG_2PI) - 0.5 * s_x[k] * sq
    return out


@njit(cache=True)
def _log_c_pair(kappa_nd, kappa_rho, cos_w, series, lo, hi, coef):
    """log c(kappa_nd P + kappa_rho Q) at the angle of P and Q: the Chebyshev series when
    ``series`` (:func:`~bnptree.core.matrix_fisher.pair_table`), else the quadrature."""
    if not series:
        return mf_log_normaliser_pair(kappa_nd, kappa_rho, cos_w)
    if coef.size == 1:
        return coef[0]
    return pair_series1(cos_w, kappa_nd, kappa_rho, lo, hi, coef)


@njit(cache=True)
def log_base_nodes(parents, R, T, s_x, s_yh, s_yv, s_T, nodes, a_sx, a_syh, a_syv, a_sT,
                   b_sx, b_syh, b_syv, b_sT, kappa_rho, kappa_nd, log_c_first, series, lo, hi,
                   coef):
    """log G(phi_k | phi_parent) for ``nodes`` (:func:`.base.log_base`): the precisions'
    Gammas, the joints around the parent's end and the matrix Fisher rotation chain;
    ``log_c_first`` is log c(kappa_rho I), the pair normaliser's table as in
    :func:`_log_c_pair`."""
    F = R.shape[1]
    out = np.empty(nodes.size)
    for n in range(nodes.size):
        k = nodes[n]
        p = parents[k]
        lp = (gamma_logpdf1(s_x[k], a_sx, b_sx) + gamma_logpdf1(s_yh[k], a_syh, b_syh)
              + gamma_logpdf1(s_yv[k], a_syv, b_syv) + gamma_logpdf1(s_T[k], a_sT, b_sT))
        L_p = stick_length(s_yh, p)
        sq = 0.0
        for f in range(F):
            for a in range(3):
                d = T[k, f, a] - T[p, f, a] - L_p * R[p, f, a, 0]
                sq += d * d
        sT = s_T[p]
        lp += 1.5 * F * (math.log(sT) - LOG_2PI) - 0.5 * sT * sq
        t = 0.0
        for a in range(3):
            for b in range(3):
                t += R[p, 0, a, b] * R[k, 0, a, b]
        lp += kappa_rho * t - log_c_first
        for f in range(1, F):
            t_prev = 0.0
            t_par = 0.0
            cross = 0.0
            for a in range(3):
                for b in range(3):
                    t_prev += R[k, f - 1, a, b] * R[k, f, a, b]
                    t_par += R[p, f, a, b] * R[k, f, a, b]
                    cross += R[k, f - 1, a, b] * R[p, f, a, b]
            lp += (kappa_nd * t_prev + kappa_rho * t_par
                   - _log_c_pair(kappa_nd, kappa_rho, 0.5 * (cross - 1.0), series, lo, hi,
                                 coef))
        out[n] = lp
    return out


@njit(cache=True)
def _woodbury_marker(X, M, Fi, i, sx, syh, syv, T, R):
    """docs/model.md section 10's marginal log likelihood of marker i under one parameter
    set (joints T (F, 3), rotations R (F, 3, 3)): the frame sums ``sum_f m |x - c|^2``
    (c = R m + T the stick's centre) and ``u = sum_f R^T (x - m T) - F_i m``, combined."""
    half = 3.0 / math.sqrt(syh)
    sumsq = 0.0
    u0 = 0.0
    u1 = 0.0
    u2 = 0.0
    for f in range(M.shape[1]):
        m = M[i, f]
        if m == 0.0:
            continue
        t0 = X[i, f, 0] - m * T[f, 0]
        t1 = X[i, f, 1] - m * T[f, 1]
        t2 = X[i, f, 2] - m * T[f, 2]
        d0 = X[i, f, 0] - half * R[f, 0, 0] - T[f, 0]
        d1 = X[i, f, 1] - half * R[f, 1, 0] - T[f, 1]
        d2 = X[i, f, 2] - half * R[f, 2, 0] - T[f, 2]
        sumsq += m * (d0 * d0 + d1 * d1 + d2 * d2)
        u0 += R[f, 0, 0] * t0 + R[f, 1, 0] * t1 + R[f, 2, 0] * t2
        u1 += R[f, 0, 1] * t0 + R[f, 1, 1] * t1 + R[f, 2, 1] * t2
        u2 += R[f, 0, 2] * t0 + R[f, 1, 2] * t1 + R[f, 2, 2] * t2
    u0 -= Fi[i] * half
    sxF = sx * Fi[i]
    return (1.5 * Fi[i] * (math.log(sx) - LOG_2PI)
            - 0.5 * (math.log1p(sxF / syh) + 2.0 * math.log1p(sxF / syv))
            - 0.5 * sx * sumsq
            + 0.5 * sx * sx * (u0 * u0 / (syh + sxF) + (u1 * u1 + u2 * u2) / (syv + sxF)))


@njit(cache=True)
def woodbury_table(X, M, Fi, s_x, s_yh, s_yv, T, R):
    """The marginal log likelihood of every marker (rows of X) under every node-parameter
    set (B of them): (I, B) (:func:`.likelihood.woodbury_log_lik`)."""
    I = M.shape[0]
    B = s_x.size
    out = np.empty((I, B))
    for b in range(B):
        for i in range(I):
            out[i, b] = _woodbury_marker(X, M, Fi, i, s_x[b], s_yh[b], s_yv[b], T[b], R[b])
    return out


@njit(cache=True)
def woodbury_rows(X, M, Fi, rows, s_x, s_yh, s_yv, T, R, nodes):
    """:func:`woodbury_table` of the markers ``rows`` against the state's ``nodes`` (no
    copies): (rows, nodes)."""
    out = np.empty((rows.size, nodes.size))
    for m in range(nodes.size):
        b = nodes[m]
        for n in range(rows.size):
            out[n, m] = _woodbury_marker(X, M, Fi, rows[n], s_x[b], s_yh[b], s_yv[b], T[b],
                                         R[b])
    return out


@njit(cache=True)
def woodbury_paired(X, M, Fi, s_x, s_yh, s_yv, T, R):
    """As :func:`woodbury_table` with parameters (I, B, ...): marker i against its own B."""
    I, B = s_x.shape
    out = np.empty((I, B))
    for i in range(I):
        for b in range(B):
            out[i, b] = _woodbury_marker(X, M, Fi, i, s_x[i, b], s_yh[i, b], s_yv[i, b],
                                         T[i, b], R[i, b])
    return out
