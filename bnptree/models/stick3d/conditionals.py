"""Full conditionals of the 3-D stick parameters (docs/model.md sections 4 and 10): the
Gaussian T, the rotation's matrix Fisher proposal A and its correction g, the precisions'
Gammas (three coordinates per observation) and log s_yh."""

from __future__ import annotations

import numpy as np

from ..stick2d.conditionals import group_sum
from ..stick2d.hyper import rates
from ..stick2d.scan import T_marginal_factors_rotated
from .base import joint_means, log_c_pair
from .likelihood import observations
from .state import directions, stick_lengths

__all__ = ["T_conditional", "T_marginal_factors", "rotation_T_marginal_terms",
           "rotation_correction", "rotation_data_terms", "rotation_prior_terms",
           "s_T_conditional", "s_x_conditional", "s_yh_log_conditional", "s_yv_conditional"]


def _fitted(state):
    """R_kf y_i per marker (I, F, 3)."""
    return np.einsum("ifab,ib->ifa", state.R[state.indicators], state.y)


def T_conditional(model, state, data, nodes):
    """Mean (n, F, 3) and precision (n, F) of T_k | rest for ``nodes`` (no parent with its
    child): precision ``s_rho,T + n_kf s_x + |H_k| s_kT``, mean
    ``[s_rho,T (R L + T)_rho + s_x sum_i (x_if - R_kf y_i) + s_kT sum_c (T_cf - R_kf L_k)]
    / precision``."""
    X, M, _ = observations(model, state, data)
    p, c = state.parents, state.indicators
    K1 = p.size
    nodes = np.asarray(nodes, dtype=np.int64)
    RL = stick_lengths(state.s_yh)[:, None, None] * directions(state.R)
    n_kf = group_sum(c, M, K1)[nodes]
    data_sum = group_sum(c, M[..., None] * (X - _fitted(state)), K1)[nodes]
    hk = np.bincount(p[1:], minlength=K1).astype(float)[nodes][:, None]
    child_sum = group_sum(p[1:], state.T[1:], K1)[nodes]
    par = p[nodes]
    sp = state.s_T[par][:, None]
    sk = state.s_T[nodes][:, None]
    sx = state.s_x[nodes][:, None]
    prec = sp + n_kf * sx + hk * sk
    num = (sp[..., None] * (RL[par] + state.T[par]) + sx[..., None] * data_sum
           + sk[..., None] * (child_sum - hk[..., None] * RL[nodes]))
    return num / prec[..., None], prec


def T_marginal_factors(model, state, data, k: int):
    """``(h, D, W)``: the Gaussian of T_k (all frames jointly, (3F,)) given the rotations,
    the precisions, the parent and the children, with the local positions of k's markers
    integrated out, as precision ``diag(D) - W W^T`` (rank 3n) and ``h = precision @ mean``
    (docs/model.md section 10; the 2-D form of section 6 with 3 x 3 rotations)."""
    X, M, Fi = observations(model, state, data)
    l = stick_lengths(state.s_yh)[k]
    axis = directions(state.R[k])  # (F, 3)
    return T_marginal_factors_rotated(
        state, X, M, Fi, k, state.R[k], 0.5 * l * axis, joint_means(state)[state.parents[k]],
        l * axis, np.array([state.s_yh[k], state.s_yv[k], state.s_yv[k]]))


def rotation_data_terms(model, state, data) -> np.ndarray:
    """The parts of A that hold no rotation (K+1, F, 3, 3): ``s_x sum_i (x_if - T_kf) y_i^T
    + s_kT sum_c (T_cf - T_kf) L_k^T`` (zero for the root)."""
    X, M, _ = observations(model, state, data)
    p, c = state.parents, state.indicators
    K1 = p.size
    d = M[..., None] * (X - state.T[c])  # (I, F, 3)
    data_term = group_sum(c, np.einsum("ifa,ib->ifab", d, state.y), K1)
    hk = np.bincount(p[1:], minlength=K1).astype(float)
    child_T = group_sum(p[1:], state.T[1:], K1) - hk[:, None, None] * state.T
    A = state.s_x[:, None, None, None] * data_term
    A[..., 0] += (state.s_T * stick_lengths(state.s_yh))[:, None, None] * child_T
    A[0] = 0.0
    return A


def rotation_T_marginal_terms(model, state, data, k: int) -> np.ndarray:
    """The matrix Fisher parameter of R_kf's data and child terms with T_kf integrated out,
    y held fixed (F, 3, 3); the prior's neighbour terms are added by the caller.

    Every factor with T_kf (k's markers, its own prior about the parent's end, its children's
    joints) is Gaussian in T_kf with a precision ``P = s_x n_kf + s_rho,T + |H_k| s_kT`` that
    does not depend on R. With ``B0 = s_x sum_i x_if + s_rho,T e_rho,f + s_kT sum_c T_cf``
    and ``B1 = s_x sum_i y_i + |H_k| s_kT L_k`` (sums over the markers seen in frame f), the
    T-integral of ``exp(T . (B0 - R B1) - P |T|^2 / 2)`` is, since |R B1| = |B1|, a constant
    times ``exp(-B0^T R B1 / P)``, which leaves
    ``A = s_x sum_i x_if y_i^T + s_kT sum_c T_cf L_k^T - B0 B1^T / P``: a split-merge scan that
    draws R from it and then T given R draws the pair from its joint conditional given y
    (docs/model.md section 10)."""
    X, M, _ = observations(model, state, data)
    p = state.parents
    members = np.flatnonzero(state.indicators == k)
    kids = np.flatnonzero(p == k)
    rho = p[k]
    sx, sT, s_rho = state.s_x[k], state.s_T[k], state.s_T[rho]
    L = np.array([stick_lengths(state.s_yh)[k], 0.0, 0.0])
    end_rho = joint_means(state)[rho]  # (F, 3)
    m = M[members]  # (n, F)
    xs = X[members] * m[..., None]
    ys = state.y[members]
    P = sx * m.sum(axis=0) + s_rho + kids.size * sT  # (F,)
    B0 = sx * xs.sum(axis=0) + s_rho * end_rho + sT * state.T[kids].sum(axis=0)  # (F, 3)
    B1 = sx * (m.T @ ys) + kids.size * sT * L  # (F, 3)
    A = sx * np.einsum("nfa,nb->fab", xs, ys) - np.einsum("fa,fb->fab", B0, B1) / P[:, None,
                                                                                   None]
    A[..., 0] += sT * L[0] * state.T[kids].sum(axis=0)
    return A


def rotation_prior_terms(model, R, parents) -> np.ndarray:
    """The matrix Fisher neighbour parts of A for every (node, frame): ``kappa_rho R_rho,f
    + kappa_nd (R_k,f-1 + R_k,f+1) + kappa_rho sum_c R_cf``."""
    h = model.hyper
    K1 = R.shape[0]
    A = h.kappa_rho * (R[parents.clip(0)] + group_sum(parents[1:], R[1:], K1))
    A[:, 1:] += h.kappa_nd * R[:, :-1]
    A[:, :-1] += h.kappa_nd * R[:, 1:]
    return A


def rotation_correction(model, R, parents, rows=None, cols=None) -> np.ndarray:
    """g(R_kf) = -log c(kappa_nd R_kf + kappa_rho R_rho,f+1) [f < F] - sum_c log c(kappa_nd
    R_c,f-1 + kappa_rho R_kf) [f > 1], for the sites ``rows`` x ``cols`` (default: all),
    with the rotations as given."""
    h = model.hyper
    K1, F = R.shape[:2]
    rows = np.arange(K1) if rows is None else np.asarray(rows)
    cols = np.arange(F) if cols is None else np.asarray(cols)
    g = np.zeros((rows.size, cols.size))
    par = parents.clip(0)
    nxt = cols < F - 1
    if nxt.any():
        c1 = cols[nxt]
        g[:, nxt] -= log_c_pair(h.kappa_nd, h.kappa_rho, R[np.ix_(rows, c1)],
                                R[np.ix_(par[rows], c1 + 1)])
    prv = cols > 0
    if prv.any():
        c0 = cols[prv]
        for n, k in enumerate(rows):
            for kid in np.flatnonzero(parents == k):
                g[n, prv] -= log_c_pair(h.kappa_nd, h.kappa_rho, R[kid, c0 - 1], R[k, c0])
    g[rows == 0] = 0.0
    return g


def s_x_conditional(model, state, data):
    """Shape and rate (K+1,) of s_x,k: Gamma(a + 3/2 sum_i F_i, b + 1/2 sum |x - R y - T|^2)."""
    h = model.hyper
    X, M, Fi = observations(model, state, data)
    K1 = state.parents.size
    c = state.indicators
    res = X - _fitted(state) - state.T[c]
    # (tempered, docs/model.md section 8: the likelihood's count of observations times beta)
    shape = h.a_sx + h.likelihood_power * 1.5 * np.bincount(c, weights=Fi, minlength=K1)
    rate = rates(h, state).s_x + 0.5 * np.bincount(
        c, weights=np.sum(M * np.sum(res**2, -1), 1), minlength=K1)
    return shape, rate


def s_yv_conditional(model, state, data):
    """Shape and rate of s_yv,k | y: Gamma(a + n_k, b + 1/2 sum (y_i2^2 + y_i3^2))."""
    h = model.hyper
    K1 = state.parents.size
    c = state.indicators
    shape = h.a_syv + np.bincount(c, minlength=K1)
    rate = rates(h, state).s_yv + 0.5 * np.bincount(
        c, weights=state.y[:, 1] ** 2 + state.y[:, 2] ** 2, minlength=K1)
    return shape, rate


def s_T_conditional(model, state, data):
    """Shape and rate of s_T,k | children: Gamma(a + 3/2 |H_k| F, b + 1/2 sum |T_c - R L -
    T_k|^2); the root uses (a_0T, b_0T)."""
    h = model.hyper
    p = state.parents
    K1, F = state.T.shape[:2]
    kids = np.arange(1, K1)
    sq = np.sum((state.T[kids] - joint_means(state)[p[kids]]) ** 2, axis=(1, 2))
    n_children = np.bincount(p[kids], minlength=K1)
    r = rates(h, state)
    a = np.full(K1, h.a_sT)
    b = np.full(K1, r.s_T)
    a[0], b[0] = h.a_0T, r.root_T
    return a + 1.5 * n_children * F, b + 0.5 * np.bincount(p[kids], weights=sq, minlength=K1)


def s_yh_log_conditional(model, state, data, k):
    """log p(u = log s_yh,k | rest) up to a constant, as a function of u:
    ``a u - b e^u + n u / 2 - 1/2 sum_i (e^u y_i1^2 - 6 e^{u/2} y_i1 + 9)
    + s_kT (l A - l^2 B / 2)`` with l = 6 e^{-u/2}, A = sum_c sum_f (T_cf - T_kf) . e_kf
    (e the stick's direction) and B = |H_k| F."""
    h = model.hyper
    b_syh = rates(h, state).s_yh
    y1 = state.y[state.indicators == k, 0]
    n, sy, syy = float(y1.size), float(y1.sum()), float(np.dot(y1, y1))
    kids = np.flatnonzero(state.parents == k)
    e = directions(state.R[k])
    A = float(np.sum((state.T[kids] - state.T[k]) * e)) if kids.size else 0.0
    B = float(kids.size * state.T.shape[1])
    sT = float(state.s_T[k])

    def logf(u):
        eu = np.exp(u)
        l = 6.0 * np.exp(-0.5 * u)
        return float(h.a_syh * u - b_syh * eu + 0.5 * n * u
                     - 0.5 * (eu * syy - 6.0 * np.exp(0.5 * u) * sy + 9.0 * n)
                     + sT * (l * A - 0.5 * l * l * B))

    return logf
