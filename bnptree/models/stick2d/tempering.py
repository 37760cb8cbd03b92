"""Tempered stick models (docs/model.md section 8, "Tempered models"), for both the 2-D and
the 3-D model: the factor prod_k s_x,k^(-c_k) that the likelihood carries, and forward draws
of the tempered prior (proper for small data only)."""

from __future__ import annotations

import numpy as np
from scipy.special import digamma, gammaln

__all__ = ["frame_counts", "log_factor", "tempered_noise", "tempered_tree_weight", "tilts"]


def log_factor(hyper, Fi, s_x, n_dims: int):
    """-(1 - beta) D / 2 F_i log s_x for markers' frame counts ``Fi`` and the noise precisions
    ``s_x`` they are scored against (broadcast); 0 at beta = 1."""
    beta = hyper.likelihood_power
    if beta == 1.0:
        return 0.0
    return -(1.0 - beta) * 0.5 * n_dims * Fi * np.log(s_x)


def frame_counts(model, n_markers: int, n_frames: int, mask) -> np.ndarray:
    """Each marker's number of frames in the likelihood (every frame in ``impute`` mode)."""
    if mask is None or getattr(model, "missing", "marginalize") == "impute":
        return np.full(n_markers, float(n_frames))
    return np.asarray(mask, dtype=bool).sum(axis=1).astype(float)


def tilts(hyper, indicators, counts, n_dims: int) -> np.ndarray:
    """c_k = (1 - beta) D / 2 sum_{i in k} F_i per node; a ValueError where the tempered
    prior is improper (C = sum_k c_k >= a_sx)."""
    w = (1.0 - hyper.likelihood_power) * 0.5 * n_dims
    total = w * float(np.sum(counts))
    if total >= hyper.a_sx:
        raise ValueError(f"a tempered model's prior is proper only for data with (1 - beta) D "
                         f"/ 2 x (observations per coordinate) < a_sx; here {total:.3g} >= "
                         f"{hyper.a_sx:.3g} (forward draws are for small data only)")
    return w * np.bincount(indicators, weights=counts, minlength=int(indicators.max()) + 1)


def tempered_tree_weight(hyper, indicators, counts, n_dims: int) -> float:
    """The acceptance probability of a prior tree under a tempered model's prior:
    prod_k Gamma(a - c_k) / Gamma(a), normalised by its largest value over trees (every
    observation on one node): exp(sum_k g(c_k) - g(C)), g(c) = log Gamma(a - c) -
    log Gamma(a) + c psi(a), which is convex with g(0) = 0, so the ratio is at most 1."""
    a = hyper.a_sx
    c = tilts(hyper, indicators, counts, n_dims)

    def g(v):
        return gammaln(a - v) - gammaln(a) + v * digamma(a)

    return float(np.exp(np.sum(g(c)) - g(np.sum(c))))


def tempered_noise(hyper, state, counts, n_dims: int, rng, draw_nu: bool):
    """A tempered model's prior draws of nu (when learned and not given: Gamma(a_w + C, b_w))
    and of s_x,k ~ Gamma(a_sx - c_k, b_sx nu / beta), replacing the untempered ones."""
    c = tilts(hyper, state.indicators, counts, n_dims)
    c = np.concatenate([c, np.zeros(state.parents.size - c.size)])
    nu = state.nu
    if draw_nu and hyper.learns_scale:
        a, b = hyper.scale_prior
        nu = float(rng.gamma(a + np.sum(c), 1.0 / b))
    rate = hyper.b_sx * nu / hyper.likelihood_power
    s_x = np.array(state.s_x)
    s_x[1:] = rng.gamma(hyper.a_sx - c[1:], 1.0 / rate)
    return state.replace(s_x=s_x, nu=nu)
