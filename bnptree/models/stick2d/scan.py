"""Parameter scans with densities for split-merge launches and final scans (docs/model.md
section 6): theta with T integrated out, T with y integrated out, Gamma and Laplace
proposals for the precisions."""

from __future__ import annotations

import math

import numpy as np

from ...core import backend
from ...core.distributions import gamma_logpdf, normal_logpdf, vonmises_logpdf, vonmises_sample
from ...core.mask_patterns import mask_patterns_numpy
from .conditionals import s_T_conditional, s_yh_laplace, s_yh_terms
from .conditioning import positive_definite
from .hyper import rates
from .kernels import scan_nodes
from .likelihood import observations, y_conditional
from .state import rotate, stick_lengths

__all__ = [
    "T_marginal_canonical",
    "T_marginal_conditional",
    "T_marginal_factors",
    "T_marginal_factors_rotated",
    "mvn_draw_logpdf",
    "mvn_draw_logpdf_lowrank",
    "SCANNED",
    "param_scan",
    "scanned_copy",
    "theta_T_marginal_terms",
    "theta_prior_terms_node",
    "y_conditional_node",
]


def T_marginal_conditional(model, state, data, k: int):
    """Mean (F, 2) and precision (2F, 2F) of T_k given everything but y_k (see
    :func:`T_marginal_canonical`)."""
    h, Lam = T_marginal_canonical(model, state, data, k)
    F = state.theta.shape[1]
    return np.linalg.solve(Lam, h).reshape(F, 2), Lam


def T_marginal_canonical(model, state, data, k: int):
    """The Gaussian of T_k (all frames jointly) given theta, the precisions, the parent and
    the children, with the local positions y of k's markers integrated out.

    Each marker contributes ``P^T (R D R^T + I/s_x)^{-1} P`` (the Woodbury form of docs/model.md
    section 3), which couples the frames through the shared y_i. Returns the canonical form:
    the precision matrix Lam (2F, 2F) over the frames' stacked (x, y) coordinates and
    h = Lam @ mean (2F,); Lam = diag(D) - W W^T from :func:`T_marginal_factors`.
    """
    h, D, W = T_marginal_factors(model, state, data, k)
    return h, np.diag(D) - W @ W.T


def T_marginal_factors(model, state, data, k: int):
    """``(h, D, W)`` with T_k's y-marginal precision ``Lam = diag(D) - W W^T`` (see
    :func:`T_marginal_canonical`; the 2-D case of :func:`T_marginal_factors_rotated`)."""
    X, M, Fi = observations(model, state, data)
    L = stick_lengths(state.s_yh)
    RL = L[:, None, None] * np.stack([np.cos(state.theta), np.sin(state.theta)], axis=-1)
    rho = state.parents[k]
    cos, sin = np.cos(state.theta[k]), np.sin(state.theta[k])
    R = np.stack([np.stack([cos, -sin], -1), np.stack([sin, cos], -1)], -2)  # (F, 2, 2)
    return T_marginal_factors_rotated(
        state, X, M, Fi, k, R, rotate(state.theta[k], np.array([0.5 * L[k], 0.0])),
        RL[rho] + state.T[rho], RL[k], np.array([state.s_yh[k], state.s_yv[k]]))


def T_marginal_factors_rotated(state, X, M, Fi, k: int, R, R_half, end_rho, RL_k, prec_y):
    """``(h, D, W)`` with T_k's y-marginal precision ``Lam = diag(D) - W W^T`` over the
    frames' stacked coordinates (F D,), for a stick with rotations R (F, D, D), the mean
    ``R_f [l/2, 0..]`` of its markers (F, D), its parent's end (F, D), ``R_f L_k`` (F, D) and
    the local positions' precisions ``prec_y`` (D,): D holds the parent, children and data
    terms of each frame, and marker n's coordinate d contributes the column
    ``s_x sqrt(C_nd) m_nf R_f[a, d]`` at row (f, a), ``C_nd = 1 / (p_d + s_x F_n)``. Markers
    with the same mask row m_n have proportional columns, so W holds one column per group of
    them (:func:`~bnptree.core.mask_patterns.mask_patterns_numpy`) and coordinate,
    ``sqrt(sum_n s_x^2 C_nd) m_pf R_f[a, d]``: the same W W^T at rank D times the number of
    groups (D with every marker observed in every frame), so the Woodbury identity solves in
    O(F groups^2)."""
    p = state.parents
    F, Dm = R.shape[0], R.shape[1]
    s_rho = state.s_T[p[k]]
    D = np.full(Dm * F, s_rho)
    h = (s_rho * end_rho).ravel()
    kids = np.flatnonzero(p == k)
    if kids.size:
        D += kids.size * state.s_T[k]
        h += state.s_T[k] * (state.T[kids] - RL_k).sum(axis=0).ravel()
    members = np.flatnonzero(state.indicators == k)
    W = np.zeros((Dm * F, 0))
    if members.size:
        sx = state.s_x[k]
        m = M[members]  # (n, F)
        D += sx * np.repeat(m.sum(axis=0), Dm)
        C = 1.0 / (prec_y[None, :] + sx * Fi[members][:, None])  # (n, D)
        r = (X[members] - R_half) * m[..., None]
        u = np.einsum("fad,nfa->nd", R, r)  # Q_n^T r_n
        h += (sx * r.sum(axis=0)
              - np.einsum("nf,fad,nd->fa", m, R, sx * sx * C * u)).ravel()
        group, first = mask_patterns_numpy(M, members)
        q = np.zeros((first.size, Dm))
        np.add.at(q, group, sx * sx * C)
        # W[(f, a), (p, d)] = sqrt(q_pd) m_pf R_f[a, d]
        W = (np.sqrt(q)[None, None, :, :] * M[first].T[:, None, :, None]
             * R[:, :, None, :]).reshape(Dm * F, Dm * first.size)
    return h, D, W


def theta_T_marginal_terms(model, state, data, k: int, ys=None):
    """The (a, b) of the von Mises in theta_kf with T_kf integrated out, y held fixed.

    Given y, every factor that involves T_kf (the node's data, its own prior around the
    parent's end, its children's joints) is Gaussian in T_kf with a precision P that does
    not depend on theta, and integrating T_kf out leaves ``a cos theta + b sin theta``: a
    von Mises likelihood per frame. With T and theta strongly correlated (a stick turns
    about its joint), this is the proposal that keeps split-merge's reverse densities
    reasonable (docs/model.md section 6). Returns two (F,) arrays; the prior's neighbour terms
    (:func:`theta_prior_terms`) are added by the caller. ``ys`` (..., n_k, 2) evaluates them
    for other local positions of k's markers than ``state.y`` (a batch: (..., F) arrays).
    """
    X, M, _ = observations(model, state, data)
    p = state.parents
    L = stick_lengths(state.s_yh)
    Lk = np.array([L[k], 0.0])
    rho = p[k]
    end_rho = rotate(state.theta[rho], np.array([L[rho], 0.0])) + state.T[rho]  # (F, 2)
    members = np.flatnonzero(state.indicators == k)
    kids = np.flatnonzero(p == k)
    sx, sT = state.s_x[k], state.s_T[k]
    m = M[members].astype(float)  # (n, F)
    xs = X[members] * m[..., None]
    ys = state.y[members] if ys is None else np.asarray(ys, dtype=float)  # (..., n, 2)
    n_f = m.sum(axis=0)
    P = sx * n_f + state.s_T[rho] + kids.size * sT  # (F,)
    A0 = sx * xs.sum(axis=0) + state.s_T[rho] * end_rho + sT * state.T[kids].sum(axis=0)
    B = sx * np.einsum("nf,...nd->...fd", m, ys) + kids.size * sT * Lk  # (..., F, 2), local

    def dot(u, v):
        return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1]

    def cross(u, v):
        return u[..., 1] * v[..., 0] - u[..., 0] * v[..., 1]

    Tc = state.T[kids]  # (h, F, 2)
    yb = ys[..., :, None, :]  # (..., n, 1, 2) against xs (n, F, 2)
    a = (sx * dot(xs, yb).sum(axis=-2) + sT * dot(Tc, Lk).sum(axis=0) - dot(A0, B) / P)
    b = (sx * cross(xs, yb).sum(axis=-2) + sT * cross(Tc, Lk).sum(axis=0) - cross(A0, B) / P)
    return a, b


def mvn_draw_logpdf(h, Lam, rng, value=None, n_dims: int = 2):
    """Draw from N(Lam^{-1} h, Lam^{-1}) (or take ``value``, (F, n_dims)) and return (value
    as (F, n_dims), log density), with one Cholesky factorisation (LAPACK directly: at the arm's
    size the wrappers' overhead exceeds the arithmetic)."""
    from scipy.linalg.lapack import dpotrf, dtrtrs

    U, info = dpotrf(Lam, lower=0)  # Lam = U^T U
    if info != 0:
        raise np.linalg.LinAlgError("T's precision is not positive definite")
    w, _ = dtrtrs(U, h, lower=0, trans=1)  # U^T w = h
    flat, _ = dtrtrs(U, w, lower=0)  # the mean
    if value is None:
        v = flat + dtrtrs(U, rng.standard_normal(flat.size), lower=0)[0]
    else:
        v = np.asarray(value, dtype=float).ravel()
    w = U @ (v - flat)
    logpdf = (np.sum(np.log(np.diag(U))) - 0.5 * flat.size * np.log(2 * np.pi)
              - 0.5 * float(w @ w))
    return v.reshape(-1, n_dims), float(logpdf)


def mvn_draw_logpdf_lowrank(h, D, W, rng, value=None, n_dims: int = 2):
    """As :func:`mvn_draw_logpdf` for ``Lam = diag(D) - W W^T`` with W of rank below its
    rows, in O(rows x cols^2): with ``V = D^{-1/2} W`` and ``Q = I - V^T V = L_Q L_Q^T``,
    ``Lam^{-1} = D^{-1/2} (I + V Q^{-1} V^T) D^{-1/2}`` (Woodbury), a draw is
    ``mean + D^{-1/2} (z1 + V L_Q^{-T} z2)`` (z1 then z2 from ``rng``), and
    ``log det Lam = sum log D + log det Q``."""
    from scipy.linalg.lapack import dpotrf, dtrtrs

    sd = 1.0 / np.sqrt(D)
    V = W * sd[:, None]
    Q = np.eye(W.shape[1]) - V.T @ V
    LQ, info = dpotrf(Q, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError("T's precision is not positive definite")
    g = V.T @ (h * sd)  # W^T D^{-1} h
    t = dtrtrs(LQ, dtrtrs(LQ, g, lower=1)[0], lower=1, trans=1)[0]  # Q^{-1} g
    mean = sd * (h * sd + V @ t)
    if value is None:
        z1 = rng.standard_normal(D.size)
        z2 = rng.standard_normal(W.shape[1])
        v = mean + sd * (z1 + V @ dtrtrs(LQ, z2, lower=1, trans=1)[0])
    else:
        v = np.asarray(value, dtype=float).ravel()
    r = v - mean
    quad = float(np.sum(D * r * r) - np.sum((W.T @ r) ** 2))
    logdet = float(np.sum(np.log(D)) + 2.0 * np.sum(np.log(np.diag(LQ))))
    return v.reshape(-1, n_dims), 0.5 * logdet - 0.5 * D.size * np.log(2 * np.pi) - 0.5 * quad


def param_scan(model, state, data, nodes, markers, rng, *, target=None):
    """One scan over the parameters of ``nodes`` with y integrated out, returning
    ``(state, log q)``: the log density of the values it produced (docs/model.md section 6).

    For each node in the given order: theta from eq. (19) with T integrated out
    (:func:`theta_T_marginal_terms`, every y_i at its conditional mean; odd, then even
    frames); T from its y-marginal Gaussian (:func:`T_marginal_conditional`); s_x and s_yv
    from Gamma proposals with the expected sufficient statistics under y's conditional;
    log s_yh from the Laplace approximation of its conditional with those statistics
    (:func:`s_yh_laplace`); then s_T from its exact Gamma conditional, given the length just
    drawn. These are proposals with known densities (the
    split-merge acceptance ratio corrects them). With ``target``, nothing is drawn: the scan
    moves to the target's values and returns their density. ``markers`` is unused (y is
    integrated out); the split-merge move redraws the latents after an accepted proposal.
    """
    state = scanned_copy(state)
    X, M, Fi = observations(model, state, data)
    with positive_definite(state):
        if not backend.compiled():
            return _param_scan_numpy(model, state, data, X, M, Fi, nodes, rng, target)
        h, r = model.hyper, rates(model.hyper, state)
        t = state if target is None else target
        logq = scan_nodes(
            backend.frozen(X), backend.frozen(M), backend.frozen(Fi),
            *backend.ints(state.parents, state.indicators), state.theta, state.T, state.s_x,
            state.s_yh, state.s_yv, state.s_T, state.y, *backend.ints(nodes), h.kappa_rho,
            h.kappa_nd, h.a_sx,
            h.a_syh, h.a_syv, h.a_sT, h.a_0T, r.s_x, r.s_yh, r.s_yv, r.s_T, r.root_T,
            backend.generator(rng),
            target is not None,
            *backend.fields(t, ("theta", "T", "s_x", "s_yh", "s_yv", "s_T")))
    return state, float(logq)


def _param_scan_numpy(model, state, data, X, M, Fi, nodes, rng, target):
    """The numpy body of :func:`param_scan` (the oracle of :func:`.kernels.scan_nodes`)."""
    h = model.hyper
    prior_rate = rates(h, state)  # the scans leave the scales unchanged
    logq = 0.0
    F = state.theta.shape[1]
    for node in nodes:
        node = int(node)
        members = np.flatnonzero(state.indicators == node)
        kids = np.flatnonzero(state.parents == node)
        # theta with T integrated out, y at its conditional mean under the current values
        if members.size:
            state.y[members] = y_conditional_node(X, M, Fi, state, node, members)[0]
        a0, b0 = theta_T_marginal_terms(model, state, data, node)
        for fpar in (0, 1):
            cols = np.arange(fpar, F, 2)
            a1, b1 = theta_prior_terms_node(model, state.theta, state.parents, node, kids)
            a = a0[cols] + a1[cols]
            b = b0[cols] + b1[cols]
            mu, kap = np.arctan2(b, a), np.hypot(a, b)
            th_new = (target.theta[node, cols] if target is not None
                      else vonmises_sample(mu, kap, rng))
            logq += float(np.sum(vonmises_logpdf(th_new, mu, kap)))
            state.theta[node, cols] = th_new
        # T given theta (y integrated out)
        hT, D, W = T_marginal_factors(model, state, data, node)
        value = None if target is None else target.T[node]
        if W.shape[1] < W.shape[0]:  # rank below 2F: Woodbury
            Tk, lq = mvn_draw_logpdf_lowrank(hT, D, W, rng, value)
        else:
            Tk, lq = mvn_draw_logpdf(hT, np.diag(D) - W @ W.T, rng, value)
        logq += lq
        state.T[node] = Tk
        # precisions: Gamma proposals with expected statistics under y | x, phi
        ym, ysd = y_conditional_node(X, M, Fi, state, node, members)
        res = X[members] - rotate(state.theta[node], ym[:, None, :]) - state.T[node]
        ss_x = np.sum(M[members] * (np.sum(res**2, -1) + np.sum(ysd**2, -1)[:, None]))
        shapes_rates = {
            "s_x": (h.a_sx + Fi[members].sum(), prior_rate.s_x + 0.5 * ss_x),
            "s_yv": (h.a_syv + 0.5 * members.size,
                     prior_rate.s_yv + 0.5 * np.sum(ym[:, 1] ** 2 + ysd[:, 1] ** 2)),
        }
        for field in ("s_x", "s_yv"):
            shape, rate = shapes_rates[field]
            v = (getattr(target, field)[node] if target is not None
                 else rng.gamma(shape, 1.0 / rate))
            logq += float(gamma_logpdf(v, shape, rate))
            getattr(state, field)[node] = v
        # s_yh (the length): Laplace in log s_yh with the expected y statistics
        terms = s_yh_terms(state, node, ym[:, 0].sum(),
                            np.sum(ym[:, 0] ** 2 + ysd[:, 0] ** 2))
        mode, sd = s_yh_laplace(model, state, terms, math.log(state.s_yh[node]))
        u = (math.log(target.s_yh[node]) if target is not None
             else mode + sd * rng.standard_normal())
        logq += float(normal_logpdf(u, mode, sd**-2)) - u  # density of s_yh = e^u
        state.s_yh[node] = math.exp(u)
        # s_T from its exact conditional, given the length just drawn
        shape_T, rate_T = s_T_conditional(model, state, data)
        v = target.s_T[node] if target is not None else rng.gamma(shape_T[node],
                                                                  1.0 / rate_T[node])
        logq += float(gamma_logpdf(v, shape_T[node], rate_T[node]))
        state.s_T[node] = v
    return state, logq


SCANNED = ("theta", "T", "s_x", "s_yv", "s_T", "s_yh", "y")  # what a scan changes


def scanned_copy(state, fields=SCANNED):
    """``state`` with its own copy of every field a parameter scan changes in place."""
    return state.replace(**{f: np.array(getattr(state, f), dtype=float) for f in fields})


def y_conditional_node(X, M, Fi, state, node, members):
    """:func:`y_conditional` for the markers ``members`` of ``node``."""
    k = np.full(members.size, node)
    return y_conditional(X[members], M[members], Fi[members], state.s_x[k], state.s_yh[k],
                         state.s_yv[k], state.T[k], state.theta[k])


def theta_prior_terms_node(model, theta, parents, node, kids):
    """Row ``node`` of :func:`theta_prior_terms` (its parent, children and neighbours)."""
    h = model.hyper
    cos, sin = np.cos(theta[node]), np.sin(theta[node])
    rho = parents[node]
    a = h.kappa_rho * (np.cos(theta[rho]) + np.cos(theta[kids]).sum(axis=0))
    b = h.kappa_rho * (np.sin(theta[rho]) + np.sin(theta[kids]).sum(axis=0))
    a[1:] += h.kappa_nd * cos[:-1]
    a[:-1] += h.kappa_nd * cos[1:]
    b[1:] += h.kappa_nd * sin[:-1]
    b[:-1] += h.kappa_nd * sin[1:]
    return a, b
