"""The base distribution G(phi_k | phi_parent) of a 3-D stick and the prior of a state
(docs/model.md sections 1-2 and 10): Gamma precisions, Gaussian joints, and a matrix Fisher
chain of rotations."""

from __future__ import annotations

import numpy as np

from ...core import backend
from ...core.distributions import LOG_2PI, gamma_logpdf
from ...core.matrix_fisher import (
    mf_draw_pair,
    mf_draw_scaled,
    mf_log_normaliser_pair,
    pair_log_normaliser,
    pair_table,
)
from ...core.prior import TreePrior
from ...core.special import gamma_logpdf1
from ...engine.nodes import NodeArrays
from ..stick2d.base import scale_anchor_log_prior
from ..stick2d.hyper import rates
from .kernels import log_base_nodes, rotation_chain
from .state import directions, stick_lengths

__all__ = ["cos_angle", "joint_means", "log_base", "log_c_pair", "log_prior",
           "rotation_log_prior", "sample_base", "sample_rotation_chain"]


def joint_means(state) -> np.ndarray:
    """``R_kf L_k + T_kf`` for every node (K+1, F, 3): where children attach."""
    return state.T + stick_lengths(state.s_yh)[:, None, None] * directions(state.R)


def sample_rotation_chain(model, R_parent, rng) -> np.ndarray:
    """R_k1 ~ MF(kappa_rho R_rho,1), then R_kf ~ MF(kappa_nd R_k,f-1 + kappa_rho R_rho,f)
    frame by frame, for B nodes (frames outer, nodes inner; the compiled backend runs
    :func:`.kernels.rotation_chain`, the same draws)."""
    h = model.hyper
    if backend.compiled():
        return rotation_chain(np.ascontiguousarray(R_parent, dtype=float), float(h.kappa_rho),
                              float(h.kappa_nd), backend.generator(rng))
    B, F = R_parent.shape[:2]
    R = np.empty((B, F, 3, 3))
    Rp = np.ascontiguousarray(R_parent, dtype=float)
    g = backend.generator(rng)
    for f in range(F):
        for b in range(B):
            R[b, f] = (mf_draw_scaled(g, h.kappa_rho, Rp[b, 0]) if f == 0 else
                       mf_draw_pair(g, h.kappa_nd, np.ascontiguousarray(R[b, f - 1]),
                                    h.kappa_rho, Rp[b, f]))
    return R


def sample_base(model, state, parents, rng) -> NodeArrays:
    """Draw one child's parameters under each node in ``parents``."""
    h, b = model.hyper, rates(model.hyper, state)
    parents = np.atleast_1d(np.asarray(parents, dtype=np.int64))
    B = parents.size
    F = state.T.shape[1]
    out = {
        "s_x": rng.gamma(h.a_sx, 1.0 / b.s_x, B),
        "s_yh": rng.gamma(h.a_syh, 1.0 / b.s_yh, B),
        "s_yv": rng.gamma(h.a_syv, 1.0 / b.s_yv, B),
        "s_T": rng.gamma(h.a_sT, 1.0 / b.s_T, B),
    }
    sd = 1.0 / np.sqrt(state.s_T[parents])
    out["T"] = joint_means(state)[parents] + sd[:, None, None] * rng.standard_normal((B, F, 3))
    out["R"] = sample_rotation_chain(model, state.R[parents], rng)
    return out


def cos_angle(P, Q) -> np.ndarray:
    """cos of the angle between rotations (..., 3, 3): ``(tr(P^T Q) - 1) / 2``."""
    return 0.5 * (np.einsum("...ab,...ab->...", P, Q) - 1.0)


def log_c_pair(k1: float, k2: float, P, Q) -> np.ndarray:
    """log c(k1 P + k2 Q) for rotations P, Q (..., 3, 3), by their angle alone
    (:func:`~bnptree.core.matrix_fisher.pair_log_normaliser`)."""
    return pair_log_normaliser(float(k1), float(k2), cos_angle(P, Q))


def rotation_log_prior(model, R, R_parent) -> np.ndarray:
    """log G(R_k | R_parent) per node (B,), the chain's normalised factors:
    ``tr(A_f^T R_f) - log c(A_f)`` with ``A_1 = kappa_rho R_rho,1`` and
    ``A_f = kappa_nd R_f-1 + kappa_rho R_rho,f``."""
    h = model.hyper
    first = h.kappa_rho * R_parent[:, 0]
    lp = (np.einsum("bij,bij->b", first, R[:, 0])
          - float(mf_log_normaliser_pair(0.0, h.kappa_rho, 1.0)))
    if R.shape[1] > 1:
        A = h.kappa_nd * R[:, :-1] + h.kappa_rho * R_parent[:, 1:]
        lp = lp + np.sum(np.einsum("bfij,bfij->bf", A, R[:, 1:])
                         - log_c_pair(h.kappa_nd, h.kappa_rho, R[:, :-1], R_parent[:, 1:]),
                         axis=1)
    return lp


def pair_series_args(h) -> tuple:
    """``(series, lo, hi, coef)`` of the pair normaliser's Chebyshev table for the
    hyperparameters ``h`` (:func:`~bnptree.core.matrix_fisher.pair_table`), as the compiled
    kernels take it; ``series`` False where only the quadrature is accurate enough."""
    table = pair_table(h.kappa_nd, h.kappa_rho)
    lo, hi, coef = (0.0, 1.0, np.zeros(1)) if table is None else table
    return table is not None, float(lo), float(hi), np.ascontiguousarray(coef, dtype=float)


def log_base(model, state, nodes=None) -> np.ndarray:
    """log G(phi_k | phi_parent) for ``nodes`` (default: all non-root nodes)."""
    h, b = model.hyper, rates(model.hyper, state)
    nodes = np.arange(1, state.parents.size) if nodes is None else np.atleast_1d(nodes)
    if backend.compiled():
        return log_base_nodes(
            *backend.ints(state.parents), *backend.fields(state, (
                "R", "T", "s_x", "s_yh", "s_yv", "s_T")), *backend.ints(nodes),
            float(h.a_sx), float(h.a_syh), float(h.a_syv), float(h.a_sT), float(b.s_x),
            float(b.s_yh), float(b.s_yv), float(b.s_T), float(h.kappa_rho), float(h.kappa_nd),
            float(mf_log_normaliser_pair(0.0, h.kappa_rho, 1.0)), *pair_series_args(h))
    par = state.parents[nodes]
    lp = (gamma_logpdf(state.s_x[nodes], h.a_sx, b.s_x)
          + gamma_logpdf(state.s_yh[nodes], h.a_syh, b.s_yh)
          + gamma_logpdf(state.s_yv[nodes], h.a_syv, b.s_yv)
          + gamma_logpdf(state.s_T[nodes], h.a_sT, b.s_T))
    sT = state.s_T[par]
    F = state.T.shape[1]
    sq = np.sum((state.T[nodes] - joint_means(state)[par]) ** 2, axis=(1, 2))
    lp = lp + 1.5 * F * (np.log(sT) - LOG_2PI) - 0.5 * sT * sq
    return lp + rotation_log_prior(model, state.R[nodes], state.R[par])


def log_prior(model, state) -> float:
    """log p(tree, lambda, scales, phi): the tree prior, the priors of lambda and of the
    scales and anchor (when learned), the root's s_T and every node's base density."""
    h = model.hyper
    lp = TreePrior(state.growth).log_prob(state.parents, state.indicators)
    if h.growth_prior is not None:
        lp += gamma_logpdf1(float(state.growth), *map(float, h.growth_prior))
    lp = scale_anchor_log_prior(h, state, lp)
    lp += gamma_logpdf1(float(state.s_T[0]), float(h.a_0T), float(rates(h, state).root_T))
    return lp + float(log_base(model, state).sum())
