"""The 3-D split-merge parameter scan as one compiled kernel (docs/model.md section 10,
docs/performance.md): :func:`scan_nodes` makes the draws of :func:`.scan.param_scan`'s numpy
body in the same order, which stays as its test oracle."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...core.mask_patterns import mask_patterns
from ...core.mvn_kernels import mvn_draw, mvn_draw_lowrank
from ...core.rng_handle import as_generator
from ...core.special import vonmises_logpdf1
from ...core.vonmises import vonmises_one
from ..stick2d.kernels import gamma_step, log_length_step, stick_length
from .kernels import scan_rotations

__all__ = ["scan_nodes"]


@njit(cache=True)
def _roll_vm(P, Q):
    """``(mu, kappa)`` with ``sum_f tr((P_f Rx(psi))^T Q_f) = const + kappa cos(psi - mu)``
    (:func:`.scan.psi_of` for P the launch)."""
    c = 0.0
    s = 0.0
    for f in range(P.shape[0]):
        for b in range(3):
            c += P[f, b, 1] * Q[f, b, 1] + P[f, b, 2] * Q[f, b, 2]
            s += P[f, b, 2] * Q[f, b, 1] - P[f, b, 1] * Q[f, b, 2]
    return math.atan2(s, c), math.hypot(s, c)


@njit(cache=True)
def _roll(R, y, members, psi):
    """``R_f -> R_f Rx(psi)`` for every frame and ``y_i -> Rx(-psi) y_i`` for the members."""
    c, s = math.cos(psi), math.sin(psi)
    for f in range(R.shape[0]):
        for a in range(3):
            r1, r2 = R[f, a, 1], R[f, a, 2]
            R[f, a, 1] = c * r1 + s * r2
            R[f, a, 2] = c * r2 - s * r1
    for i in members:
        y1, y2 = y[i, 1], y[i, 2]
        y[i, 1] = c * y1 + s * y2
        y[i, 2] = c * y2 - s * y1


@njit(cache=True)
def _y_conditional(X, M, Fi, R, T, s_x, s_yh, s_yv, k, members, mean, sd):
    """y_i | x_i, phi for the members of k (:func:`.likelihood.y_conditional`): means and
    sds written into ``mean``, ``sd`` (n, 3)."""
    F = R.shape[1]
    sx = s_x[k]
    prior = (s_yh[k], s_yv[k], s_yv[k])
    m0 = 3.0 / math.sqrt(s_yh[k])
    for j in range(members.size):
        i = members[j]
        z = np.zeros(3)
        for f in range(F):
            m = M[i, f]
            if m == 0.0:
                continue
            for d in range(3):
                t = 0.0
                for a in range(3):
                    t += R[k, f, a, d] * (X[i, f, a] - T[k, f, a])
                z[d] += m * t
        for d in range(3):
            P = prior[d] + sx * Fi[i]
            mean[j, d] = ((prior[d] * m0 if d == 0 else 0.0) + sx * z[d]) / P
            sd[j, d] = 1.0 / math.sqrt(P)


@njit(cache=True)
def _rotation_terms(X, M, parents, R, T, s_x, s_yh, s_T, y, k, members, kids):
    """R_kf's matrix Fisher data and child terms with T_kf integrated out, y fixed
    (:func:`.conditionals.rotation_T_marginal_terms`), (F, 3, 3)."""
    F = R.shape[1]
    rho = parents[k]
    sx, sT, s_rho = s_x[k], s_T[k], s_T[rho]
    l_k, l_rho = stick_length(s_yh, k), stick_length(s_yh, rho)
    nk = kids.size
    A = np.zeros((F, 3, 3))
    B0 = np.empty(3)
    B1 = np.empty(3)
    Tsum = np.empty(3)
    for f in range(F):
        P = s_rho + nk * sT
        for a in range(3):
            Tsum[a] = 0.0
            for c in kids:
                Tsum[a] += T[c, f, a]
            B0[a] = s_rho * (T[rho, f, a] + l_rho * R[rho, f, a, 0]) + sT * Tsum[a]
            B1[a] = 0.0
        B1[0] = nk * sT * l_k
        for i in members:
            m = M[i, f]
            if m == 0.0:
                continue
            P += sx * m
            for a in range(3):
                B0[a] += sx * m * X[i, f, a]
                B1[a] += sx * m * y[i, a]
                for b in range(3):
                    A[f, a, b] += sx * m * X[i, f, a] * y[i, b]
        for a in range(3):
            for b in range(3):
                A[f, a, b] -= B0[a] * B1[b] / P
            A[f, a, 0] += sT * l_k * Tsum[a]
    return A


@njit(cache=True)
def _T_factors(X, M, Fi, parents, R, T, s_x, s_yh, s_yv, s_T, k, members, kids):
    """``(h, D, W)`` of T_k's y-marginal Gaussian over the frames' stacked coordinates (3F,),
    precision ``diag(D) - W W^T``, W with three columns per group of members that share a
    mask row (:func:`.conditionals.T_marginal_factors`)."""
    F = R.shape[1]
    rho = parents[k]
    l_k, l_rho = stick_length(s_yh, k), stick_length(s_yh, rho)
    s_rho, sT, sx = s_T[rho], s_T[k], s_x[k]
    nk = kids.size
    n = members.size
    D = np.empty(3 * F)
    h = np.empty(3 * F)
    for f in range(F):
        for a in range(3):
            row = 3 * f + a
            h[row] = s_rho * (T[rho, f, a] + l_rho * R[rho, f, a, 0])
            for c in kids:
                h[row] += sT * (T[c, f, a] - l_k * R[k, f, a, 0])
            D[row] = s_rho + nk * sT
    group, first = mask_patterns(M, members)
    q = np.zeros((first.size, 3))
    prior = (s_yh[k], s_yv[k], s_yv[k])
    half = 0.5 * l_k
    r = np.empty(3)
    cs = np.empty(3)
    for j in range(n):
        i = members[j]
        for d in range(3):  # s_x^2 C_nd
            cs[d] = sx * sx / (prior[d] + sx * Fi[i])
            q[group[j], d] += cs[d]
        u = np.zeros(3)
        for f in range(F):
            m = M[i, f]
            if m == 0.0:
                continue
            for a in range(3):
                r[a] = (X[i, f, a] - half * R[k, f, a, 0]) * m
                D[3 * f + a] += sx * m
                h[3 * f + a] += sx * r[a]
            for d in range(3):
                for a in range(3):
                    u[d] += R[k, f, a, d] * r[a]
        for f in range(F):
            m = M[i, f]
            if m == 0.0:
                continue
            for a in range(3):
                s = 0.0
                for d in range(3):
                    s += R[k, f, a, d] * cs[d] * u[d]
                h[3 * f + a] -= m * s
    W = np.zeros((3 * F, 3 * first.size))
    for p in range(first.size):
        for d in range(3):
            w = math.sqrt(q[p, d])
            for f in range(F):
                m = M[first[p], f]
                for a in range(3):
                    W[3 * f + a, 3 * p + d] = w * m * R[k, f, a, d]
    return h, D, W


@njit(cache=True)
def scan_nodes(X, M, Fi, parents, indicators, R, T, s_x, s_yh, s_yv, s_T, y, nodes,
               kappa_rho, kappa_nd, a_sx, a_syh, a_syv, a_sT, a_0T,
               b_sx, b_syh, b_syv, b_sT, b_0T, rng, has_target, t_R, t_T, t_s_x,
               t_s_yh, t_s_yv, t_s_T):
    """One parameter scan of ``nodes`` in order (:func:`.scan.param_scan`), changing the
    state arrays in place; returns log q. With ``has_target`` the ``t_*`` arrays are the
    target's values, taken instead of drawn (only the auxiliary rolls are drawn then)."""
    rng = as_generator(rng)
    F = R.shape[1]
    logq = 0.0
    for node in nodes:
        members = np.flatnonzero(indicators == node)
        kids = np.flatnonzero(parents == node)
        n, nk, rho = members.size, kids.size, parents[node]
        ym = np.empty((n, 3))
        ysd = np.empty((n, 3))
        launch = R[node].copy()
        psi, k_h = 0.0, 0.0
        if n:  # the auxiliary roll (docs/model.md section 10)
            B = kappa_rho * R[rho]
            for c in kids:
                B = B + kappa_rho * R[c]
            mu, k_q = _roll_vm(R[node], B)
            spread = 0.0
            for i in members:
                w = 0.0
                for f in range(F):
                    w += M[i, f]
                spread += w * (y[i, 1] ** 2 + y[i, 2] ** 2)
            k_h = k_q + s_x[node] * spread
            if has_target:
                psi = vonmises_one(rng, _roll_vm(R[node], t_R[node])[0], k_h)
            else:
                psi = vonmises_one(rng, mu, k_q)
            logq += vonmises_logpdf1(psi, mu, k_q)
            _roll(R[node], y, members, psi)
            _y_conditional(X, M, Fi, R, T, s_x, s_yh, s_yv, node, members, ym, ysd)
            for j in range(n):
                for d in range(3):
                    y[members[j], d] = ym[j, d]
        A0 = _rotation_terms(X, M, parents, R, T, s_x, s_yh, s_T, y, node, members, kids)
        logq += scan_rotations(R, A0, parents, node, kappa_rho, kappa_nd, rng, has_target,
                               t_R[node])
        if n:
            logq -= vonmises_logpdf1(psi, _roll_vm(launch, R[node])[0], k_h)
        # T given R, y integrated out (the frames coupled through the shared y)
        hT, D, W = _T_factors(X, M, Fi, parents, R, T, s_x, s_yh, s_yv, s_T, node, members,
                              kids)
        if W.shape[1] < W.shape[0]:  # rank below 3F: Woodbury
            Tk, lq = mvn_draw_lowrank(hT, D, W, rng, has_target, t_T[node].ravel())
        else:
            Lam = -np.dot(W, W.T.copy())
            for j in range(3 * F):
                Lam[j, j] += D[j]
            Tk, lq = mvn_draw(hT, Lam, rng, has_target, t_T[node].ravel())
        logq += lq
        for f in range(F):
            for a in range(3):
                T[node, f, a] = Tk[3 * f + a]
        # precisions: Gamma proposals with the expected statistics under y | x, phi
        _y_conditional(X, M, Fi, R, T, s_x, s_yh, s_yv, node, members, ym, ysd)
        ss_x = 0.0
        n_obs = 0.0
        ss_v = 0.0
        sy = 0.0
        syy = 0.0
        for j in range(n):
            i = members[j]
            var = ysd[j, 0] ** 2 + ysd[j, 1] ** 2 + ysd[j, 2] ** 2
            for f in range(F):
                m = M[i, f]
                if m == 0.0:
                    continue
                sq = 0.0
                for a in range(3):
                    e = X[i, f, a] - T[node, f, a]
                    for b in range(3):
                        e -= R[node, f, a, b] * ym[j, b]
                    sq += e * e
                ss_x += m * (sq + var)
            n_obs += Fi[i]
            ss_v += ym[j, 1] ** 2 + ysd[j, 1] ** 2 + ym[j, 2] ** 2 + ysd[j, 2] ** 2
            sy += ym[j, 0]
            syy += ym[j, 0] ** 2 + ysd[j, 0] ** 2
        s_x[node], lq = gamma_step(rng, has_target, t_s_x[node], a_sx + 1.5 * n_obs,
                                   b_sx + 0.5 * ss_x)
        logq += lq
        s_yv[node], lq = gamma_step(rng, has_target, t_s_yv[node], a_syv + n,
                                    b_syv + 0.5 * ss_v)
        logq += lq
        # s_yh (the length): Laplace in log s_yh with the expected y statistics
        A = 0.0
        for c in kids:
            for f in range(F):
                for a in range(3):
                    A += (T[c, f, a] - T[node, f, a]) * R[node, f, a, 0]
        s_yh[node], lq = log_length_step(rng, has_target, t_s_yh[node], a_syh + 0.5 * n,
                                         b_syh + 0.5 * syy, sy, s_T[node], A, float(nk * F),
                                         math.log(s_yh[node]))
        logq += lq
        # s_T from its exact conditional, given the length just drawn
        l_k = stick_length(s_yh, node)
        sq = 0.0
        for c in kids:
            for f in range(F):
                for a in range(3):
                    e = T[c, f, a] - T[node, f, a] - l_k * R[node, f, a, 0]
                    sq += e * e
        a_T, b_T = (a_0T, b_0T) if node == 0 else (a_sT, b_sT)
        s_T[node], lq = gamma_step(rng, has_target, t_s_T[node], a_T + 1.5 * nk * F,
                                   b_T + 0.5 * sq)
        logq += lq
    return logq
