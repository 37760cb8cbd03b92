"""The 3-D data model: the y-integrated likelihood and y's conditional (docs/model.md
sections 3-4 and 10, with D = 3).

With ``z_f = R_f^T (x_f - T_f)`` the residual ``|x_f - R_f y - T_f|`` is ``|z_f - y|``, so
each of y's three coordinates is integrated out on its own:

    log p(x_i | phi) = 3/2 F_i log(s_x / 2 pi) - 1/2 sum_d log(1 + s_x F_i / p_d)
                       - s_x / 2 sum_f |x_f - R_f m - T_f|^2
                       + s_x^2 / 2 sum_d u_d^2 / (p_d + s_x F_i),

``p = (s_yh, s_yv, s_yv)``, ``m = (l / 2, 0, 0)``, ``u_d = sum_f (z_f - m)_d`` over the
observed frames.
"""

from __future__ import annotations

import numpy as np

from ...core import backend
from ...core.distributions import LOG_2PI
from ...core.markers import MarkerData
from ...engine.nodes import NodeArrays
from ..stick2d.likelihood import log_lik_own
from ..stick2d.tempering import log_factor
from .kernels import log_lik_markers, woodbury_paired, woodbury_table
from .state import stick_lengths

__all__ = ["log_lik_data", "log_lik_own", "log_lik_table", "observations", "require_3d",
           "sample_latents", "woodbury_log_lik", "y_conditional"]


def require_3d(data) -> None:
    """A ValueError unless ``data`` are 3-D MarkerData."""
    if not isinstance(data, MarkerData):
        raise ValueError(f"data must be MarkerData, got {type(data)!r}")
    if data.n_dims != 3:
        raise ValueError(f"the 3-D stick-figure model needs 3-D marker data, got D = "
                         f"{data.n_dims} (readers keep 3-D with view='3d')")


def observations(model, state, data: MarkerData):
    """``(X, M, F_i)``: positions with zeros where unobserved, the mask (float), counts."""
    require_3d(data)
    if data.n_markers != state.indicators.size or data.n_frames != state.T.shape[1]:
        raise ValueError(f"data are {data.n_markers} markers x {data.n_frames} frames but the "
                         f"state has {state.indicators.size} x {state.T.shape[1]}")
    return data.filled, data.mask_float, data.n_observed_float


def _combine(Fi, s_x, s_yh, s_yv, sumsq, u):
    sxF = s_x * Fi
    return (1.5 * Fi * (np.log(s_x) - LOG_2PI)
            - 0.5 * (np.log1p(sxF / s_yh) + 2.0 * np.log1p(sxF / s_yv))
            - 0.5 * s_x * sumsq
            + 0.5 * s_x**2 * (u[0] ** 2 / (s_yh + sxF)
                              + (u[1] ** 2 + u[2] ** 2) / (s_yv + sxF)))


def woodbury_log_lik(X, M, Fi, params: NodeArrays, paired: bool = False) -> np.ndarray:
    """The marginal log likelihood (module docstring) of markers X (n, F, 3) under B node
    parameter sets: (n, B); with ``paired`` the params have leading shape (n, B) and
    marker n is scored against its own. The compiled backend runs
    :func:`.kernels.woodbury_table` and :func:`.kernels.woodbury_paired`."""
    s_x, s_yh, s_yv, T, R = (np.asarray(params[f], dtype=float)
                             for f in ("s_x", "s_yh", "s_yv", "T", "R"))
    if backend.compiled():
        kernel = woodbury_paired if paired else woodbury_table
        return kernel(*(backend.frozen(v) for v in (X, M, Fi)),
                      *(np.ascontiguousarray(v) for v in (s_x, s_yh, s_yv, T, R)))
    half = 3.0 / np.sqrt(s_yh)  # l / 2
    centre = half[..., None, None] * R[..., :, 0] + T  # R m + T, (B, F, 3) or (n, B, F, 3)
    RtT = np.einsum("...fad,...fa->...fd", R, T)
    sx2 = np.sum(M * np.sum(X**2, axis=-1), axis=1)[:, None]
    if paired:
        sumsq = (sx2 - 2.0 * np.einsum("nfa,nbfa->nb", X, centre)
                 + np.einsum("nf,nbf->nb", M, np.sum(centre**2, axis=-1)))
        z = np.einsum("nfa,nbfad->dnb", X, R) - np.einsum("nf,nbfd->dnb", M, RtT)
        Fi_b, sx, syh, syv = Fi[:, None], s_x, s_yh, s_yv
    else:
        sumsq = (sx2 - 2.0 * np.einsum("nfa,bfa->nb", X, centre)
                 + M @ np.sum(centre**2, axis=-1).T)
        z = np.einsum("nfa,bfad->dnb", X, R) - np.einsum("nf,bfd->dnb", M, RtT)
        Fi_b, sx, syh, syv = Fi[:, None], s_x[None, :], s_yh[None, :], s_yv[None, :]
    u = z.copy()
    u[0] -= Fi_b * (half if paired else half[None, :])
    return _combine(Fi_b, sx, syh, syv, sumsq, u)


def log_lik_table(model, state, data, params: NodeArrays | None = None, markers=None,
                  paired: bool = False) -> np.ndarray:
    """log p(x_i | phi) with y_i integrated out for markers x node-parameter sets (default:
    every marker against the state's nodes 1..K)."""
    X, M, Fi = observations(model, state, data)
    if markers is not None:
        X, M, Fi = X[markers], M[markers], Fi[markers]
    if params is None:
        params = {f: getattr(state, f)[1:] for f in model.node_fields}
    table = woodbury_log_lik(X, M, Fi, params, paired)
    if model.hyper.likelihood_power != 1.0:  # tempered (docs/model.md section 8)
        s_x = np.asarray(params["s_x"], dtype=float)
        table = table + log_factor(model.hyper, Fi[:, None], s_x if paired else s_x[None, :], 3)
    return table


def log_lik_data(model, state, data: MarkerData) -> np.ndarray:
    """Per-marker log p(y_i | phi) + log p(x_i | y_i, phi) (the compiled backend runs
    :func:`.kernels.log_lik_markers`)."""
    X, M, Fi = observations(model, state, data)
    if backend.compiled():
        out = log_lik_markers(*(backend.frozen(v) for v in (X, M, Fi)),
                              *backend.ints(state.indicators),
                              *backend.fields(state, ("R", "T", "s_x", "s_yh", "s_yv", "y")))
        return out + log_factor(model.hyper, Fi, state.s_x[state.indicators], 3)
    k = state.indicators
    L = stick_lengths(state.s_yh)
    y = state.y
    ly = (0.5 * np.log(state.s_yh[k]) + np.log(state.s_yv[k]) - 1.5 * LOG_2PI
          - 0.5 * state.s_yh[k] * (y[:, 0] - 0.5 * L[k]) ** 2
          - 0.5 * state.s_yv[k] * (y[:, 1] ** 2 + y[:, 2] ** 2))
    res = X - np.einsum("ifab,ib->ifa", state.R[k], y) - state.T[k]
    sq = np.sum(M * np.sum(res**2, axis=-1), axis=1)
    lx = 1.5 * Fi * (np.log(state.s_x[k]) - LOG_2PI) - 0.5 * state.s_x[k] * sq
    return ly + lx + log_factor(model.hyper, Fi, state.s_x[k], 3)


def y_conditional(X, M, Fi, s_x, s_yh, s_yv, T, R):
    """Mean and sd (n, 3) of y_i | x_i, phi, with the node arguments gathered per marker:
    precision ``p_d + s_x F_i``, mean ``(p_d m_d + s_x sum_f z_fd) / precision``."""
    prec_d = np.column_stack([s_yh, s_yv, s_yv])
    P = prec_d + (s_x * Fi)[:, None]
    z = np.einsum("nf,nfad,nfa->nd", M, R, X - T)
    prior_mean = np.column_stack([3.0 / np.sqrt(s_yh), np.zeros_like(s_yh),
                                  np.zeros_like(s_yh)])
    return (prec_d * prior_mean + s_x[:, None] * z) / P, 1.0 / np.sqrt(P)


def sample_latents(model, state, data, markers, rng):
    """Draw y_i from its Gaussian conditional for ``markers``."""
    X, M, Fi = observations(model, state, data)
    markers = np.atleast_1d(np.asarray(markers, dtype=np.int64))
    k = state.indicators[markers]
    mean, sd = y_conditional(X[markers], M[markers], Fi[markers], state.s_x[k],
                             state.s_yh[k], state.s_yv[k], state.T[k], state.R[k])
    y = np.array(state.y)
    y[markers] = mean + sd * rng.standard_normal(mean.shape)
    return state.replace(y=y)
