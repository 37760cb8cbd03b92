"""The data model: observations with gaps, the y-integrated (Woodbury) likelihood, and
y's conditional (docs/model.md sections 3-4)."""

from __future__ import annotations

import numpy as np

from ...core import backend
from ...core.distributions import LOG_2PI
from ...core.markers import MarkerData
from ...engine.moves.indicators import tables_per_block
from ...engine.nodes import NodeArrays
from .kernels import log_lik_markers, woodbury_blocks, woodbury_paired, woodbury_table
from .state import rotate, rotate_t, stick_lengths
from .tempering import log_factor
from .update_kernels import y_conditional_markers

__all__ = [
    "initial_imputation",
    "log_lik_blocks",
    "log_lik_data",
    "log_lik_own",
    "log_lik_table",
    "observations",
    "woodbury_log_lik",
    "woodbury_log_lik_paired",
    "y_conditional",
]


# -- observations ---------------------------------------------------------------------
def observations(model, state, data: MarkerData):
    """``(X, M, F_i)``: positions with zeros where unobserved, the mask (float), counts.

    In ``impute`` mode the imputed values fill the gaps and every entry counts.
    """
    _check_data(state, data)
    if model.missing == "impute" and data.has_missing:
        if state.x_missing is None:
            raise ValueError("missing='impute' needs state.x_missing (see initial_imputation)")
        X = np.where(data.mask[..., None], data.filled, state.x_missing)
        M = np.ones(data.mask.shape)
        return X, M, M.sum(axis=1)
    return data.filled, data.mask_float, data.n_observed_float


def initial_imputation(model, data: MarkerData) -> np.ndarray | None:
    """Unobserved entries filled from the same marker's nearest observed frame (paper)."""
    if model.missing != "impute" or not data.has_missing:
        return None
    F = data.n_frames
    out = np.zeros(data.positions.shape)
    frames = np.arange(F)
    for i in range(data.n_markers):
        obs = np.flatnonzero(data.mask[i])
        nearest = obs[np.abs(frames[:, None] - obs[None, :]).argmin(axis=1)]
        miss = ~data.mask[i]
        out[i, miss] = data.positions[i, nearest[miss]]
    return out


def require_2d(data) -> None:
    """A ValueError unless ``data`` are 2-D MarkerData."""
    if not isinstance(data, MarkerData):
        raise ValueError(f"data must be MarkerData, got {type(data)!r}")
    if data.n_dims != 2:
        raise ValueError(f"the 2-D stick-figure model needs 2-D marker data, got D = "
                         f"{data.n_dims}; project the recording to a plane first (a reader's "
                         f"view or plane option)")


def _check_data(state, data) -> None:
    require_2d(data)
    if data.n_markers != state.indicators.size or data.n_frames != state.T.shape[1]:
        raise ValueError(f"data are {data.n_markers} markers x {data.n_frames} frames but the "
                         f"state has {state.indicators.size} x {state.T.shape[1]}")


# -- likelihood (docs/model.md section 3, paper eq. 13) --------------------------------------
def log_lik_table(model, state, data, params: NodeArrays | None = None,
                  markers=None, paired: bool = False) -> np.ndarray:
    """log p(x_i | phi) with y_i integrated out (Woodbury form, O(F)), for all pairs.

    Returns an (n_markers, n_nodes) array for the given node parameter sets (default: the
    state's nodes 1..K, columns 0..K-1) and markers (default: all). With ``paired``,
    params have leading shape (n_markers, B) and marker n is scored against its own B.
    """
    X, M, Fi = observations(model, state, data)
    if markers is not None:
        X, M, Fi = X[markers], M[markers], Fi[markers]
    if params is None:
        params = {f: getattr(state, f)[1:] for f in model.node_fields}
    if paired:
        table = woodbury_log_lik_paired(X, M, Fi, params)
    else:
        table = woodbury_log_lik(X, M, Fi, params)
    if model.hyper.likelihood_power != 1.0:  # tempered: (s_x)^(-(1 - beta) D / 2) each
        s_x = np.asarray(params["s_x"], dtype=float)
        table = table + log_factor(model.hyper, Fi[:, None], s_x if paired else s_x[None, :], 2)
    return table


def log_lik_blocks(model, state, data, params: NodeArrays, order, ends, *,
                   fused: bool = True) -> np.ndarray:
    """:func:`log_lik_table` of block after block, stacked: the markers
    ``order[ends[b]:ends[b + 1]]`` against the ``b``-th of the equal slices of ``params``
    (the Gibbs sweep's auxiliaries, one pool per block). One compiled call on the compiled
    backend when ``fused``; otherwise the blocks are scored one by one through
    ``model.log_lik_table`` (the oracle, and what a model class that replaces it gets)."""
    order, ends = np.asarray(order), np.asarray(ends)
    if not (fused and backend.compiled()):
        return tables_per_block(model, state, data, params, order, ends)
    n_blocks = ends.size - 1
    width = np.shape(params["s_x"])[0] // n_blocks
    X, M, Fi = observations(model, state, data)
    s_x, s_yh, s_yv, T, th = _unpack(params)
    args = _contiguous(X, M, Fi, s_x, s_yh, s_yv, T, th)
    table = woodbury_blocks(*args[:3], *backend.ints(order, ends), *args[3:])
    if model.hyper.likelihood_power != 1.0:  # tempered, as in log_lik_table
        block = np.repeat(np.arange(n_blocks), np.diff(ends))
        table = table + log_factor(model.hyper, Fi[order][:, None],
                                   s_x.reshape(n_blocks, width)[block], 2)
    return table


def log_lik_own(model, state, data) -> np.ndarray:
    """log p(x_i | phi_{c_i}) with y integrated out, for every marker (I,)."""
    c = state.indicators
    params = {f: getattr(state, f)[c][:, None] for f in model.node_fields}
    return model.log_lik_table(state, data, params, paired=True)[:, 0]


def log_lik_data(model, state, data: MarkerData) -> np.ndarray:
    """Per-marker log p(y_i | phi) + log p(x_i | y_i, phi) (observed or imputed entries)."""
    X, M, Fi = observations(model, state, data)
    if backend.compiled():
        out = log_lik_markers(*_contiguous(X, M, Fi), *backend.ints(state.indicators),
                              *backend.fields(state, ("theta", "T", "s_x", "s_yh", "s_yv",
                                                      "y")))
        return _tempered(model, state, Fi, out)
    k = state.indicators
    L = stick_lengths(state.s_yh)
    ly = (0.5 * (np.log(state.s_yh[k]) + np.log(state.s_yv[k])) - LOG_2PI
          - 0.5 * state.s_yh[k] * (state.y[:, 0] - 0.5 * L[k]) ** 2
          - 0.5 * state.s_yv[k] * state.y[:, 1] ** 2)
    res = X - rotate(state.theta[k], state.y[:, None, :]) - state.T[k]
    sq = np.sum(M * np.sum(res**2, axis=-1), axis=1)
    lx = Fi * (np.log(state.s_x[k]) - LOG_2PI) - 0.5 * state.s_x[k] * sq
    return _tempered(model, state, Fi, ly + lx)


def _tempered(model, state, Fi, per_marker):
    """Per-marker log likelihoods with a tempered model's factor (docs/model.md section 8)."""
    return per_marker + log_factor(model.hyper, Fi, state.s_x[state.indicators], 2)


def y_conditional(X, M, Fi, s_x, s_yh, s_yv, T, theta):
    """Mean and sd of y_i | x_i, phi (docs/model.md section 4), vectorised over markers.

    All node arguments are already gathered per marker (first axis = markers).
    """
    prec_d = np.column_stack([s_yh, s_yv])
    P = prec_d + (s_x * Fi)[:, None]
    w = np.sum(M[..., None] * rotate_t(theta, X - T), axis=1)
    prior_mean = np.column_stack([3.0 / np.sqrt(s_yh), np.zeros_like(s_yh)])
    mean = (prec_d * prior_mean + s_x[:, None] * w) / P
    return mean, 1.0 / np.sqrt(P)


def _unpack(params: NodeArrays):
    return tuple(np.asarray(params[f], dtype=float) for f in ("s_x", "s_yh", "s_yv", "T", "theta"))


def _contiguous(X, M, Fi, *params):
    return (*(backend.frozen(a) for a in (X, M, Fi)),
            *(np.ascontiguousarray(a, dtype=float) for a in params))


def _woodbury_combine(Fi, s_x, s_yh, s_yv, sumsq, u1, u2):
    """The closed form of docs/model.md section 3 from the frame sums (all broadcast to (n, B))."""
    sxF = s_x * Fi
    return (Fi * (np.log(s_x) - LOG_2PI)
            - 0.5 * (np.log1p(sxF / s_yh) + np.log1p(sxF / s_yv))
            - 0.5 * s_x * sumsq
            + 0.5 * s_x**2 * (u1**2 / (s_yh + sxF) + u2**2 / (s_yv + sxF)))


def woodbury_log_lik(X, M, Fi, params: NodeArrays) -> np.ndarray:
    """docs/model.md section 3's marginal log likelihood for all (marker, node) pairs.

    X (I, F, 2) with zeros where unobserved, M (I, F) mask, Fi (I,) observed counts; params
    hold B node-parameter sets. Every sum over frames is a matrix product, so the cost is
    O(I B F). The compiled backend runs it as :func:`.kernels.woodbury_table`.
    """
    s_x, s_yh, s_yv, T, th = _unpack(params)
    if backend.compiled():
        return woodbury_table(*_contiguous(X, M, Fi, s_x, s_yh, s_yv, T, th))
    half = 3.0 / np.sqrt(s_yh)  # l / 2
    cos, sin = np.cos(th), np.sin(th)
    c1 = half[:, None] * cos + T[..., 0]  # centre R L/2 + T, (B, F)
    c2 = half[:, None] * sin + T[..., 1]
    X1, X2 = X[..., 0], X[..., 1]
    sumsq = (np.sum(M * (X1**2 + X2**2), axis=1)[:, None]
             - 2.0 * (X1 @ c1.T + X2 @ c2.T) + M @ (c1**2 + c2**2).T)
    rtT1 = cos * T[..., 0] + sin * T[..., 1]
    rtT2 = -sin * T[..., 0] + cos * T[..., 1]
    u1 = X1 @ cos.T + X2 @ sin.T - Fi[:, None] * half[None, :] - M @ rtT1.T
    u2 = -X1 @ sin.T + X2 @ cos.T - M @ rtT2.T
    return _woodbury_combine(Fi[:, None], s_x[None, :], s_yh[None, :], s_yv[None, :],
                             sumsq, u1, u2)


def woodbury_log_lik_paired(X, M, Fi, params: NodeArrays) -> np.ndarray:
    """As :func:`woodbury_log_lik`, but marker n is scored only against ``params[n]``:
    params have leading shape (n, B) and the result is (n, B)
    (:func:`.kernels.woodbury_paired` under the compiled backend)."""
    s_x, s_yh, s_yv, T, th = _unpack(params)
    if backend.compiled():
        return woodbury_paired(*_contiguous(X, M, Fi, s_x, s_yh, s_yv, T, th))
    half = 3.0 / np.sqrt(s_yh)
    cos, sin = np.cos(th), np.sin(th)
    c1 = half[..., None] * cos + T[..., 0]  # (n, B, F)
    c2 = half[..., None] * sin + T[..., 1]
    X1, X2 = X[..., 0], X[..., 1]

    def fsum(a, b):  # sum over frames of a (n, F) times b (n, B, F)
        return np.einsum("nf,nbf->nb", a, b)

    sumsq = (np.sum(M * (X1**2 + X2**2), axis=1)[:, None]
             - 2.0 * (fsum(X1, c1) + fsum(X2, c2)) + fsum(M, c1**2 + c2**2))
    rtT1 = cos * T[..., 0] + sin * T[..., 1]
    rtT2 = -sin * T[..., 0] + cos * T[..., 1]
    u1 = fsum(X1, cos) + fsum(X2, sin) - Fi[:, None] * half - fsum(M, rtT1)
    u2 = -fsum(X1, sin) + fsum(X2, cos) - fsum(M, rtT2)
    return _woodbury_combine(Fi[:, None], s_x, s_yh, s_yv, sumsq, u1, u2)


def sample_latents(model, state, data, markers, rng):
    """Draw y_i from its Gaussian conditional for ``markers`` (docs/model.md section 4)."""
    X, M, Fi = observations(model, state, data)
    markers = np.atleast_1d(np.asarray(markers, dtype=np.int64))
    if backend.compiled():  # (the same draws: the kernel gives y's mean and sd only)
        mean, sd = y_conditional_markers(
            *_contiguous(X, M, Fi), *backend.ints(state.indicators),
            *backend.fields(state, ("theta", "T", "s_x", "s_yh", "s_yv")),
            *backend.ints(markers))
    else:
        k = state.indicators[markers]
        mean, sd = y_conditional(X[markers], M[markers], Fi[markers], state.s_x[k],
                                 state.s_yh[k], state.s_yv[k], state.T[k], state.theta[k])
    y = np.array(state.y)
    y[markers] = mean + sd * rng.standard_normal(mean.shape)
    return state.replace(y=y)
