"""Full conditionals of the stick parameters (docs/model.md section 4): Gaussian T, the
angle's von Mises proposal and its I0 correction, the precisions' Gammas, and log s_yh."""

from __future__ import annotations

import math

import numpy as np

from ...core import backend
from ...core.distributions import log_i0
from .base import joint_means
from .hyper import rates
from .likelihood import observations
from .state import rotate, stick_lengths
from .update_kernels import T_conditional_nodes, joint_node_sums, residual_node_sums

__all__ = [
    "T_conditional",
    "group_sum",
    "s_T_conditional",
    "s_x_conditional",
    "s_yh_laplace",
    "s_yh_log_conditional",
    "s_yh_terms",
    "s_yv_conditional",
    "theta_correction",
    "theta_prior_terms",
    "theta_proposal_terms",
]


def group_sum(labels, values, n_groups: int) -> np.ndarray:
    """Sum rows of ``values`` (first axis = items) into ``n_groups`` groups by ``labels``."""
    values = np.asarray(values, dtype=float)
    flat = values.reshape(values.shape[0], -1)
    out = np.zeros((n_groups, flat.shape[1]))
    if flat.shape[0]:
        onehot = np.zeros((n_groups, flat.shape[0]))
        onehot[labels, np.arange(flat.shape[0])] = 1.0
        out = onehot @ flat
    return out.reshape((n_groups,) + values.shape[1:])


def _residuals(model, state, data):
    """X, M, F_i and the per-marker residual x_if - R(theta_kf) y_i - T_kf."""
    X, M, Fi = observations(model, state, data)
    k = state.indicators
    res = X - rotate(state.theta[k], state.y[:, None, :]) - state.T[k]
    return X, M, Fi, res


def T_conditional(model, state, data, nodes):
    """Mean (n, F, 2) and precision (n, F) of T_k | rest for ``nodes`` (docs/model.md section 4).

    ``nodes`` must not contain a parent and its child (their conditionals are coupled).
    Precision ``s_rho,T + n_kf s_x + |H_k| s_kT``; mean
    ``[s_rho,T (R L + T)_rho + s_x sum_i (x_if - R_kf y_i) + s_kT sum_c (T_cf - R_kf L_k)] / prec``.
    The compiled backend runs :func:`.update_kernels.T_conditional_nodes`.
    """
    X, M, Fi = observations(model, state, data)
    p, c = state.parents, state.indicators
    K1 = p.size
    nodes = np.asarray(nodes, dtype=np.int64)
    if backend.compiled():
        return T_conditional_nodes(
            backend.frozen(X), backend.frozen(M), *backend.ints(p, c),
            *backend.fields(state, ("theta", "T", "s_x", "s_yh", "s_T", "y")),
            *backend.ints(nodes))
    L = stick_lengths(state.s_yh)
    RL = L[:, None, None] * np.stack([np.cos(state.theta), np.sin(state.theta)], axis=-1)
    n_kf = group_sum(c, M, K1)[nodes]  # (n, F)
    data_sum = group_sum(c, M[..., None] * (X - rotate(state.theta[c], state.y[:, None, :])),
                         K1)[nodes]  # (n, F, 2)
    n_children = np.bincount(p[1:], minlength=K1).astype(float)[nodes]
    child_sum = group_sum(p[1:], state.T[1:], K1)[nodes]
    par = p[nodes]
    parent_mean = RL[par] + state.T[par]
    sp = state.s_T[par][:, None]
    sk = state.s_T[nodes][:, None]
    hk = n_children[:, None]
    sx = state.s_x[nodes][:, None]
    prec = sp + n_kf * sx + hk * sk
    num = (sp[..., None] * parent_mean + sx[..., None] * data_sum
           + sk[..., None] * (child_sum - hk[..., None] * RL[nodes]))
    return num / prec[..., None], prec


def theta_proposal_terms(model, state, data):
    """The parts of eq. (20)-(21) that do not involve any angle: data and child joints."""
    X, M, Fi = observations(model, state, data)
    p, c = state.parents, state.indicators
    K1 = p.size
    d = M[..., None] * (X - state.T[c])
    y1, y2 = state.y[:, 0][:, None], state.y[:, 1][:, None]
    qa = group_sum(c, y1 * d[..., 0] + y2 * d[..., 1], K1)
    qb = group_sum(c, y1 * d[..., 1] - y2 * d[..., 0], K1)
    n_children = np.bincount(p[1:], minlength=K1).astype(float)
    child_T = group_sum(p[1:], state.T[1:], K1) - n_children[:, None, None] * state.T
    L = stick_lengths(state.s_yh)
    a0 = state.s_x[:, None] * qa + (state.s_T * L)[:, None] * child_T[..., 0]
    b0 = state.s_x[:, None] * qb + (state.s_T * L)[:, None] * child_T[..., 1]
    a0[0] = b0[0] = 0.0
    return a0, b0


def theta_prior_terms(model, theta, parents):
    """The von Mises neighbour parts of eq. (20)-(21) for every (node, frame)."""
    h = model.hyper
    K1, F = theta.shape
    cos, sin = np.cos(theta), np.sin(theta)
    par = parents.clip(0)
    a = h.kappa_rho * (cos[par] + group_sum(parents[1:], cos[1:], K1))
    b = h.kappa_rho * (sin[par] + group_sum(parents[1:], sin[1:], K1))
    a[:, 1:] += h.kappa_nd * cos[:, :-1]
    a[:, :-1] += h.kappa_nd * cos[:, 1:]
    b[:, 1:] += h.kappa_nd * sin[:, :-1]
    b[:, :-1] += h.kappa_nd * sin[:, 1:]
    return a, b


def theta_correction(model, theta, parents):
    """g(theta_kf) of docs/model.md section 4 at every (node, frame), using ``theta`` as given.

    ``g = -log I0(r_k,f+1) [f < F] - sum_c log I0(r_cf) [f > 1]`` with
    ``r_k,f+1 = |kappa_nd e^{i theta_kf} + kappa_rho e^{i theta_rho,f+1}|`` and
    ``r_cf = |kappa_nd e^{i theta_c,f-1} + kappa_rho e^{i theta_kf}|``.
    """
    h = model.hyper
    K1, F = theta.shape
    par = parents.clip(0)
    g = np.zeros((K1, F))
    # own next frame: r_{k,f+1}(theta_kf)
    r_next = np.hypot(h.kappa_nd * np.cos(theta[:, :-1]) + h.kappa_rho * np.cos(theta[par, 1:]),
                      h.kappa_nd * np.sin(theta[:, :-1]) + h.kappa_rho * np.sin(theta[par, 1:]))
    g[:, :-1] -= log_i0(r_next)
    # children at frame f > 1: r_cf(theta_kf), summed into the parent k
    kids = np.arange(1, K1)
    tk = theta[parents[kids], 1:]
    r_child = np.hypot(h.kappa_nd * np.cos(theta[kids, :-1]) + h.kappa_rho * np.cos(tk),
                       h.kappa_nd * np.sin(theta[kids, :-1]) + h.kappa_rho * np.sin(tk))
    g[:, 1:] -= group_sum(parents[kids], log_i0(r_child), K1)
    g[0] = 0.0
    return g


def s_x_conditional(model, state, data):
    """Shape and rate (K+1,) of s_x,k | rest: Gamma(a + sum_i F_i, b + 1/2 sum |x - R y - T|^2)."""
    h = model.hyper
    K1 = state.parents.size
    c = state.indicators
    if backend.compiled():
        X, M, Fi = observations(model, state, data)
        sq = residual_node_sums(backend.frozen(X), backend.frozen(M), *backend.ints(c),
                                *backend.fields(state, ("theta", "T", "y")), K1)
    else:
        X, M, Fi, res = _residuals(model, state, data)
        sq = np.bincount(c, weights=np.sum(M * np.sum(res**2, -1), 1), minlength=K1)
    # (tempered, docs/model.md section 8: the likelihood's count of observations times beta)
    shape = h.a_sx + h.likelihood_power * np.bincount(c, weights=Fi, minlength=K1)
    return shape, rates(h, state).s_x + 0.5 * sq


def s_yv_conditional(model, state, data):
    """Shape and rate of s_yv,k | y: Gamma(a + n_k/2, b + 1/2 sum y_i2^2)."""
    h = model.hyper
    K1 = state.parents.size
    c = state.indicators
    shape = h.a_syv + 0.5 * np.bincount(c, minlength=K1)
    rate = rates(h, state).s_yv + 0.5 * np.bincount(c, weights=state.y[:, 1] ** 2,
                                                    minlength=K1)
    return shape, rate


def s_T_conditional(model, state, data):
    """Shape and rate of s_T,k | children: Gamma(a + |H_k| F, b + 1/2 sum |T_c - R L - T_k|^2).

    The root (k = 0) uses (a_0T, b_0T), with L = 0 and T = 0.
    """
    h = model.hyper
    p = state.parents
    K1, F = state.theta.shape
    kids = np.arange(1, K1)
    if backend.compiled():
        sums = joint_node_sums(*backend.ints(p), *backend.fields(state, ("theta", "T", "s_yh")))
    else:
        ends = joint_means(state)
        sq = np.sum((state.T[kids] - ends[p[kids]]) ** 2, axis=(1, 2))
        sums = np.bincount(p[kids], weights=sq, minlength=K1)
    n_children = np.bincount(p[kids], minlength=K1)
    r = rates(h, state)
    a = np.full(K1, h.a_sT)
    b = np.full(K1, r.s_T)
    a[0], b[0] = h.a_0T, r.root_T
    return a + n_children * F, b + 0.5 * sums


def anchor_conditional(model, state):
    """Mean (2,) and precision of the anchor T_0 | the root's children's joints (docs/model.md
    section 8): ``prec = 1 / anchor_sd^2 + s_0T |H_0| F``,
    ``mean = s_0T sum_{c in H_0} sum_f T_cf / prec``."""
    kids = np.flatnonzero(state.parents == 0)
    F = state.T.shape[1]
    s0 = float(state.s_T[0])
    prec = model.hyper.anchor_sd ** -2 + s0 * kids.size * F
    return s0 * np.sum(state.T[kids], axis=(0, 1)) / prec, float(prec)


def scales_conditional(model, state):
    """Shape and rate of omega and of nu given the precisions (docs/model.md section 8):
    ``omega ~ Gamma(a0 + K (a_syh + a_syv + a_sT) + a_0T, b0 + sum_k (b_syh s_yh + b_syv s_yv
    + b_sT s_T) + b_0T s_0T)`` and ``nu ~ Gamma(a0 + K a_sx, b0 + b_sx sum_k s_x)``, with
    (a0, b0) the scale prior. Returns ``(shape_omega, rate_omega, shape_nu, rate_nu)``."""
    h = model.hyper
    a0, b0 = h.scale_prior
    K = state.parents.size - 1
    sticks = slice(1, None)
    shape_omega = a0 + K * (h.a_syh + h.a_syv + h.a_sT) + h.a_0T
    rate_omega = (b0 + h.b_syh * np.sum(state.s_yh[sticks]) + h.b_syv * np.sum(state.s_yv[sticks])
                  + h.b_sT * np.sum(state.s_T[sticks]) + h.b_0T * state.s_T[0])
    shape_nu = a0 + K * h.a_sx
    rate_nu = b0 + h.b_sx / h.likelihood_power * np.sum(state.s_x[sticks])
    return float(shape_omega), float(rate_omega), float(shape_nu), float(rate_nu)


def s_yh_terms(state, k, sy, syy):
    """What u = log s_yh,k's conditional depends on besides the hyperparameters:
    ``(n, sy, syy, A, B, s_kT)`` with n the node's marker count, sy and syy the sums of
    y_i1 and y_i1^2 over them, A = sum_c sum_f (T_cf - T_kf) . e_kf over its children c
    (e the stick's direction) and B = (number of children) x F."""
    n = float(np.count_nonzero(state.indicators == k))
    kids = np.flatnonzero(state.parents == k)
    e = np.stack([np.cos(state.theta[k]), np.sin(state.theta[k])], axis=-1)
    A = float(np.sum((state.T[kids] - state.T[k]) * e)) if kids.size else 0.0
    B = float(kids.size * state.theta.shape[1])
    return n, float(sy), float(syy), A, B, float(state.s_T[k])


def s_yh_log_conditional(model, state, data, k):
    """log p(u = log s_yh,k | rest) up to a constant (docs/model.md section 4), as a function of u.

    ``a u - b e^u + sum_i log N(y_i1 | 3 e^{-u/2}, e^{-u})
    + sum_c sum_f log N(T_cf | R_kf [6 e^{-u/2}, 0] + T_kf, I / s_kT)``.
    """
    h = model.hyper
    b_syh = rates(h, state).s_yh
    y1 = state.y[state.indicators == k, 0]
    n, sy, syy, A, B, sT = s_yh_terms(state, k, y1.sum(), np.dot(y1, y1))

    def logf(u):
        eu = np.exp(u)
        l = 6.0 * np.exp(-0.5 * u)
        return float(h.a_syh * u - b_syh * eu + 0.5 * n * u
                     - 0.5 * (eu * syy - 6.0 * np.exp(0.5 * u) * sy + 9.0 * n)
                     + sT * (l * A - 0.5 * l * l * B))

    return logf


def s_yh_laplace(model, state, terms, u0: float, max_iter: int = 50):
    """The Laplace approximation ``(mode, sd)`` of u = log s_yh's conditional
    (:func:`s_yh_log_conditional`) from its :func:`s_yh_terms`, found by Newton's method
    from u0.

    Written out, ``log p(u) = c u - C e^u + 3 sy e^{u/2} + 6 s_T A e^{-u/2} - 18 s_T B e^{-u}``
    (+ const) with c = a_syh + n/2 and C = b_syh omega + syy/2 (``state`` gives omega): the
    length l = 6 e^{-u/2} enters
    both the markers' mean position along the stick and the children's joints. Where the
    curvature is not negative, Newton steps are replaced by half-unit steps uphill. The
    split-merge scan proposes u from this Gaussian (docs/model.md section 6): unlike a Gamma in
    s_yh with the current length held fixed, it moves the length to where the markers and
    the children's joints put it.
    """
    h = model.hyper
    n, sy, syy, A, B, sT = terms
    c, C = h.a_syh + 0.5 * n, rates(h, state).s_yh + 0.5 * syy

    def derivatives(u):
        eu, eh, emh, em = math.exp(u), math.exp(0.5 * u), math.exp(-0.5 * u), math.exp(-u)
        grad = c - C * eu + 1.5 * sy * eh - 3.0 * sT * A * emh + 18.0 * sT * B * em
        curv = -C * eu + 0.75 * sy * eh + 1.5 * sT * A * emh - 18.0 * sT * B * em
        return grad, curv

    u = float(u0)
    for _ in range(max_iter):
        grad, curv = derivatives(u)
        step = math.copysign(0.5, grad) if curv >= 0 else max(-1.0, min(1.0, -grad / curv))
        u += step
        if abs(step) < 1e-9:
            break
    curv = derivatives(u)[1]
    return u, (1.0 / math.sqrt(-curv) if curv < 0 else 1.0)
