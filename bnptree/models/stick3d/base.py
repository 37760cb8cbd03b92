"""The base distribution G(phi_k | phi_parent) of a 3-D stick and the prior of a state
(docs/model.md sections 1-2 and 10): Gamma precisions, Gaussian joints, and a matrix Fisher
chain of rotations."""

from __future__ import annotations

import numpy as np

from ...core.distributions import LOG_2PI, gamma_logpdf
from ...core.matrix_fisher import matrix_fisher_sample, mf_log_normaliser_many
from ...core.prior import TreePrior
from ...core.special import gamma_logpdf1
from ...engine.nodes import NodeArrays
from ..stick2d.hyper import rates
from .state import directions, stick_lengths

__all__ = ["joint_means", "log_base", "log_prior", "rotation_log_prior", "sample_base",
           "sample_rotation_chain"]


def joint_means(state) -> np.ndarray:
    """``R_kf L_k + T_kf`` for every node (K+1, F, 3): where children attach."""
    return state.T + stick_lengths(state.s_yh)[:, None, None] * directions(state.R)


def sample_rotation_chain(model, R_parent, rng) -> np.ndarray:
    """R_k1 ~ MF(kappa_rho R_rho,1), then R_kf ~ MF(kappa_nd R_k,f-1 + kappa_rho R_rho,f)
    frame by frame, for B nodes (frames outer, nodes inner)."""
    h = model.hyper
    B, F = R_parent.shape[:2]
    R = np.empty((B, F, 3, 3))
    R[:, 0] = matrix_fisher_sample(h.kappa_rho * R_parent[:, 0], rng)
    for f in range(1, F):
        R[:, f] = matrix_fisher_sample(h.kappa_nd * R[:, f - 1] + h.kappa_rho * R_parent[:, f],
                                       rng)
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


def _log_c(F) -> np.ndarray:
    """log c of each 3 x 3 parameter in F (..., 3, 3)."""
    flat = np.ascontiguousarray(F, dtype=float).reshape(-1, 3, 3)
    return mf_log_normaliser_many(flat).reshape(F.shape[:-2])


def rotation_log_prior(model, R, R_parent) -> np.ndarray:
    """log G(R_k | R_parent) per node (B,), the chain's normalised factors."""
    h = model.hyper
    first = h.kappa_rho * R_parent[:, 0]
    lp = np.einsum("bij,bij->b", first, R[:, 0]) - _log_c(first)
    if R.shape[1] > 1:
        A = h.kappa_nd * R[:, :-1] + h.kappa_rho * R_parent[:, 1:]
        lp = lp + np.sum(np.einsum("bfij,bfij->bf", A, R[:, 1:]) - _log_c(A), axis=1)
    return lp


def log_base(model, state, nodes=None) -> np.ndarray:
    """log G(phi_k | phi_parent) for ``nodes`` (default: all non-root nodes)."""
    h, b = model.hyper, rates(model.hyper, state)
    nodes = np.arange(1, state.parents.size) if nodes is None else np.atleast_1d(nodes)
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
    """log p(tree, lambda, phi): the tree prior, lambda's prior, the root's s_T and every
    node's base density."""
    h = model.hyper
    lp = TreePrior(state.growth).log_prob(state.parents, state.indicators)
    if h.growth_prior is not None:
        lp += gamma_logpdf1(float(state.growth), *map(float, h.growth_prior))
    lp += gamma_logpdf1(float(state.s_T[0]), float(h.a_0T), float(rates(h, state).root_T))
    return lp + float(np.sum(log_base(model, state)))
