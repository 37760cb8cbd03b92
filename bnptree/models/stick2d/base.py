"""The base distribution G(phi_k | phi_parent) of a stick and the prior of a whole state
(docs/model.md sections 1-2)."""

from __future__ import annotations

import numpy as np

from ...core import backend
from ...core.distributions import LOG_2PI, gamma_logpdf, log_i0, normal_logpdf, vonmises_sample
from ...core.prior import TreePrior
from ...core.special import gamma_logpdf1
from ...engine.nodes import NodeArrays
from .hyper import rates
from .kernels import base_draws, log_base_nodes, theta_chain
from .state import stick_lengths

__all__ = [
    "joint_means",
    "log_base",
    "log_prior",
    "sample_base",
    "scale_anchor_log_prior",
    "sample_theta_chain",
    "theta_log_prior",
]


# -- node geometry --------------------------------------------------------------------
def joint_means(state) -> np.ndarray:
    """``R(theta_kf) L_k + T_kf`` for every node (K+1, F, 2): where children attach (the
    root's is its position ``T_0``, the anchor: its length is 0)."""
    L = stick_lengths(state.s_yh)
    return state.T + L[:, None, None] * np.stack(
        [np.cos(state.theta), np.sin(state.theta)], axis=-1)


# -- base distribution G(phi_k | phi_parent) (docs/model.md section 2) -----------------------
def sample_base(model, state, parents, rng) -> NodeArrays:
    """Draw one child's parameters under each node in ``parents`` (eqs. 3-5; the compiled
    backend in one call of :func:`.kernels.base_draws`, the same draws)."""
    h, b = model.hyper, rates(model.hyper, state)
    parents = np.atleast_1d(np.asarray(parents, dtype=np.int64))
    if backend.compiled():
        s_x, s_yh, s_yv, s_T, T, theta = base_draws(
            *backend.fields(state, ("theta", "T", "s_yh", "s_T")), *backend.ints(parents),
            float(h.a_sx), float(h.a_syh), float(h.a_syv), float(h.a_sT), 1.0 / b.s_x,
            1.0 / b.s_yh, 1.0 / b.s_yv, 1.0 / b.s_T, float(h.kappa_rho), float(h.kappa_nd),
            backend.generator(rng))
        return {"s_x": s_x, "s_yh": s_yh, "s_yv": s_yv, "s_T": s_T, "T": T, "theta": theta}
    B = parents.size
    F = state.theta.shape[1]
    out = {
        "s_x": rng.gamma(h.a_sx, 1.0 / b.s_x, B),
        "s_yh": rng.gamma(h.a_syh, 1.0 / b.s_yh, B),
        "s_yv": rng.gamma(h.a_syv, 1.0 / b.s_yv, B),
        "s_T": rng.gamma(h.a_sT, 1.0 / b.s_T, B),
    }
    ends = joint_means(state)[parents]
    sd = 1.0 / np.sqrt(state.s_T[parents])
    out["T"] = ends + sd[:, None, None] * rng.standard_normal((B, F, 2))
    out["theta"] = sample_theta_chain(model, state.theta, rng, rows=parents)
    return out


def sample_theta_chain(model, theta_parent, rng, rows=None) -> np.ndarray:
    """theta_k1 ~ vM(theta_rho1, kappa_rho), then frame by frame the normalised product
    of eq. (5) (docs/model.md section 2), for B nodes whose parents' angles are the rows of
    ``theta_parent`` (or ``theta_parent[rows]``): the compiled :func:`.kernels.theta_chain`,
    or under the numpy backend its oracle, vectorised over the nodes (the same draws:
    frames outer, nodes inner)."""
    h = model.hyper
    theta_parent = np.ascontiguousarray(theta_parent, dtype=float)
    rows = (np.arange(theta_parent.shape[0]) if rows is None
            else np.ascontiguousarray(rows, dtype=np.int64))
    if backend.compiled():
        return theta_chain(theta_parent, rows, float(h.kappa_rho), float(h.kappa_nd),
                           backend.generator(rng))
    theta_parent = theta_parent[rows]
    B, F = theta_parent.shape
    th = np.empty((B, F))
    th[:, 0] = vonmises_sample(theta_parent[:, 0], h.kappa_rho, rng)
    cos_p, sin_p = h.kappa_rho * np.cos(theta_parent), h.kappa_rho * np.sin(theta_parent)
    for f in range(1, F):
        c = h.kappa_nd * np.cos(th[:, f - 1]) + cos_p[:, f]
        s = h.kappa_nd * np.sin(th[:, f - 1]) + sin_p[:, f]
        th[:, f] = vonmises_sample(np.arctan2(s, c), np.hypot(c, s), rng)
    return th


def theta_log_prior(model, theta, theta_parent) -> np.ndarray:
    """log G(theta_k | theta_parent) per node (eqs. 4-5, normalised; docs/model.md section 2)."""
    h = model.hyper
    lp = h.kappa_rho * np.cos(theta[:, 0] - theta_parent[:, 0]) - LOG_2PI - log_i0(
        h.kappa_rho)
    prev, par, cur = theta[:, :-1], theta_parent[:, 1:], theta[:, 1:]
    c = h.kappa_nd * np.cos(prev) + h.kappa_rho * np.cos(par)
    s = h.kappa_nd * np.sin(prev) + h.kappa_rho * np.sin(par)
    lp = lp + np.sum(h.kappa_nd * np.cos(cur - prev) + h.kappa_rho * np.cos(cur - par)
                     - LOG_2PI - log_i0(np.hypot(c, s)), axis=1)
    return lp


def log_base(model, state, nodes=None) -> np.ndarray:
    """log G(phi_k | phi_parent) for ``nodes`` (default: all non-root nodes)."""
    h, b = model.hyper, rates(model.hyper, state)
    nodes = np.arange(1, state.parents.size) if nodes is None else np.atleast_1d(nodes)
    if backend.compiled():
        parents, nodes = backend.ints(state.parents, nodes)
        return log_base_nodes(
            parents, *backend.fields(state, ("theta", "T", "s_x", "s_yh", "s_yv", "s_T")),
            nodes, float(h.a_sx), float(h.a_syh),
            float(h.a_syv), float(h.a_sT), float(b.s_x), float(b.s_yh), float(b.s_yv),
            float(b.s_T), float(h.kappa_rho), float(h.kappa_nd))
    par = state.parents[nodes]
    lp = (gamma_logpdf(state.s_x[nodes], h.a_sx, b.s_x)
          + gamma_logpdf(state.s_yh[nodes], h.a_syh, b.s_yh)
          + gamma_logpdf(state.s_yv[nodes], h.a_syv, b.s_yv)
          + gamma_logpdf(state.s_T[nodes], h.a_sT, b.s_T))
    ends = joint_means(state)[par]
    sT = state.s_T[par]
    F = state.T.shape[1]
    sq = np.sum((state.T[nodes] - ends) ** 2, axis=(1, 2))
    lp = lp + F * (np.log(sT) - LOG_2PI) - 0.5 * sT * sq
    return lp + theta_log_prior(model, state.theta[nodes], state.theta[par])


# -- density --------------------------------------------------------------------------
def scale_anchor_log_prior(h, state, lp: float = 0.0) -> float:
    """``lp`` plus the log priors of the scales omega and nu and of the anchor T_0, each
    when learned (docs/model.md section 8; any D)."""
    if h.learns_scale:
        a, b = map(float, h.scale_prior)
        lp += gamma_logpdf1(float(state.omega), a, b) + gamma_logpdf1(float(state.nu), a, b)
    if h.learns_anchor:
        lp += float(np.sum(normal_logpdf(state.T[0, 0], 0.0, h.anchor_sd ** -2)))
    return lp


def log_prior(model, state) -> float:
    """log p(tree, lambda, scales, phi): the tree prior, the priors of lambda and of the scales
    omega and nu and of the anchor (when learned), the root's s_T and the base density of
    every node (docs/model.md sections 1, 2 and 8)."""
    h = model.hyper
    lp = TreePrior(state.growth).log_prob(state.parents, state.indicators)
    if h.growth_prior is not None:
        lp += gamma_logpdf1(float(state.growth), *map(float, h.growth_prior))
    lp = scale_anchor_log_prior(h, state, lp)
    lp += gamma_logpdf1(float(state.s_T[0]), float(h.a_0T), float(rates(h, state).root_T))
    return lp + float(log_base(model, state).sum())
