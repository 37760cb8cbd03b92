"""Drawing (state, data) from the stick model's joint, redrawing data, and starting states."""

from __future__ import annotations

import numpy as np

from ...core import tree as _tree
from ...core.markers import MarkerData
from ...core.prior import TreePrior
from ...core.rigidity import rigid_start
from ...engine.nodes import draw_nodes_in_tree_order
from .fits import fit_sticks
from .hyper import rates
from .likelihood import initial_imputation, require_2d, sample_latents
from .state import StickState, rotate, stick_lengths
from .tempering import frame_counts, tempered_noise, tempered_tree_weight

__all__ = ["draw_anchor", "draw_scales", "draw_tree", "init_state", "initial_anchor",
           "initial_scales", "sample_data", "sample_prior"]


# -- simulation -----------------------------------------------------------------------
def sample_prior(model, n_markers: int, n_frames: int, rng: np.random.Generator, *,
                 tree=None, mask=None, scales=None,
                 anchor=None) -> tuple[StickState, MarkerData]:
    """Draw (state, data) from the joint: tree, scales, the anchor (when learned), node
    parameters in tree order, y, x.

    ``tree=(parents, indicators)`` holds the tree fixed, ``scales=(omega, nu)`` the scales and
    ``anchor`` (2,) the root's position (the prior is then conditional on them); ``mask``
    (I, F) marks which entries are observed (default: all).
    """
    h = model.hyper
    I, F = int(n_markers), int(n_frames)
    if I < 1 or F < 2:
        raise ValueError(f"need n_markers >= 1 and n_frames >= 2, got {I}, {F}")
    growth, parents, indicators = draw_tree(h, I, rng, tree)
    counts = frame_counts(model, I, F, mask)
    if h.likelihood_power != 1.0:  # the tempered prior's tree weights (by rejection)
        while tree is None and rng.random() >= tempered_tree_weight(h, indicators, counts, 2):
            growth, parents, indicators = draw_tree(h, I, rng, None)
    omega, nu = draw_scales(h, rng, scales)
    K = parents.size - 1
    nan = np.full(K + 1, np.nan)
    s_T = nan.copy()
    s_T[0] = rng.gamma(h.a_0T, 1.0 / rates(h, StickState.scales(omega, nu)).root_T)
    T = np.zeros((K + 1, F, 2))
    T[0] = draw_anchor(h, rng, anchor, 2)
    state = StickState(parents=parents, indicators=indicators, s_x=nan.copy(),
                       s_yh=nan.copy(), s_yv=nan.copy(), s_T=s_T,
                       T=T, theta=np.zeros((K + 1, F)),
                       y=np.zeros((I, 2)), growth=growth, omega=omega, nu=nu)
    state = draw_nodes_in_tree_order(model, state, rng)
    if h.likelihood_power != 1.0:
        state = tempered_noise(h, state, counts, 2, rng, scales is None)
    if mask is None:
        data = MarkerData(np.zeros((I, F, 2)), _checked=True)
    else:
        m = np.asarray(mask, dtype=bool)
        if m.shape != (I, F):
            raise ValueError(f"mask must have shape ({I}, {F}), got {m.shape}")
        x = np.zeros((I, F, 2))
        x[~m] = np.nan
        data = MarkerData(x)
    return sample_data(model, state, rng, data=data, latents=True)


def draw_scales(hyper, rng, scales=None) -> tuple[float, float]:
    """``(omega, nu)``: the given ``scales``, else from their prior when learned, else 1."""
    if scales is not None:
        omega, nu = (float(v) for v in scales)
    elif hyper.learns_scale:
        a, b = hyper.scale_prior
        omega, nu = (float(v) for v in rng.gamma(a, 1.0 / b, 2))
    else:
        omega = nu = 1.0
    return omega, nu


def draw_anchor(hyper, rng, anchor, n_dims: int) -> np.ndarray:
    """The root's position (n_dims,): the given ``anchor``, else from its N(0, anchor_sd^2 I)
    prior when learned, else the origin."""
    if anchor is not None:
        return np.asarray(anchor, dtype=float)
    if hyper.learns_anchor:
        return hyper.anchor_sd * rng.standard_normal(n_dims)
    return np.zeros(n_dims)


def draw_tree(hyper, n_markers: int, rng, tree=None):
    """``(growth, parents, indicators)``: lambda from its prior (when it has one and the
    tree is not given) and the tree from the tree prior, or the given ``tree``, checked."""
    if hyper.growth_prior is not None and tree is None:
        growth = float(rng.gamma(hyper.growth_prior[0], 1.0 / hyper.growth_prior[1]))
    else:
        growth = hyper.growth
    if tree is None:
        parents, indicators = TreePrior(growth).sample(n_markers, rng)
    else:
        parents, indicators = _tree.validate(*tree)
        if indicators.size != n_markers:
            raise ValueError(f"tree has {indicators.size} data, expected {n_markers}")
    return growth, parents, indicators


def sample_data(model, state, rng, data: MarkerData | None = None,
                latents: bool = True) -> tuple[StickState, MarkerData]:
    """Redraw x given the rest, and the latents (y, imputed entries) when ``latents``.

    Keeps ``data``'s mask, names and units (default: every entry observed).
    """
    k = state.indicators
    I, F = k.size, state.T.shape[1]
    if latents:
        sd = np.column_stack([1.0 / np.sqrt(state.s_yh[k]), 1.0 / np.sqrt(state.s_yv[k])])
        mean = np.column_stack([0.5 * stick_lengths(state.s_yh)[k], np.zeros(I)])
        state = state.replace(y=mean + sd * rng.standard_normal((I, 2)))
    x = (rotate(state.theta[k], state.y[:, None, :]) + state.T[k]
         + rng.standard_normal((I, F, 2)) / np.sqrt(state.s_x[k])[:, None, None])
    if data is None:
        data = MarkerData(x, _checked=True)
    else:
        data = data.with_positions(x)
    if model.missing == "impute" and data.has_missing:
        # the imputed entries are latents: redrawn with y, kept otherwise
        if latents or state.x_missing is None:
            state = state.replace(x_missing=np.where(data.mask[..., None], 0.0, x))
    elif state.x_missing is not None:
        state = state.replace(x_missing=None)
    return state, data


def initial_scales(model, data: MarkerData) -> tuple[float, float]:
    """Starting scales from the data: omega = nu = the mean squared distance of the markers
    from each frame's centre (1 when the scales are fixed). Deterministic, and scales with
    the data's units, so a chain on data in other units is the same chain rescaled."""
    if not model.hyper.learns_scale:
        return 1.0, 1.0
    x = data.positions[:, data.mask.any(axis=0)]  # frames with a marker seen
    r2 = float(np.nanmean(np.sum((x - np.nanmean(x, axis=0)) ** 2, axis=-1)))
    r2 = r2 if r2 > 0 else 1.0
    return r2, r2


def initial_anchor(model, data: MarkerData) -> np.ndarray:
    """The root's starting position when the anchor is learned: the mean position of the
    marker that moves least (the smallest variance over its observed frames), a point the
    figure turns about if it has one; else the origin. It moves with the data, so a chain
    on translated, turned or rescaled data is the same chain transformed."""
    if not model.hyper.learns_anchor:
        return np.zeros(data.n_dims)
    x = data.positions
    spread = np.nansum(np.nanvar(x, axis=1), axis=-1)
    return np.nanmean(x[int(np.argmin(spread))], axis=0)


def init_state(model, data: MarkerData, rng, how: str = "single") -> StickState:
    """A starting state: ``"single"`` (one stick holding every marker, fitted to them),
    ``"rigid"`` (sticks under the root fitted to groups of markers that keep their
    distances, :func:`bnptree.core.rigidity.rigid_start`, their number drawn from ``rng``)
    or ``"prior"`` (tree and parameters from the prior, y from its conditional), with the
    scales from :func:`initial_scales` and the anchor from :func:`initial_anchor`."""
    require_2d(data)
    x_missing = initial_imputation(model, data)
    omega, nu = initial_scales(model, data)
    anchor = initial_anchor(model, data)
    if how == "single":
        I = data.n_markers
        return fit_sticks(model, data, np.array([-1, 0]), np.ones(I, dtype=np.int64),
                          x_missing=x_missing, omega=omega, nu=nu, anchor=anchor)
    if how == "rigid":
        return fit_sticks(model, data, *rigid_start(data, rng), x_missing=x_missing,
                          omega=omega, nu=nu, anchor=anchor)
    if how == "prior":
        state, _ = sample_prior(model, data.n_markers, data.n_frames, rng,
                                scales=(omega, nu), anchor=anchor)
        state = state.replace(x_missing=x_missing)
        return sample_latents(model, state, data, np.arange(data.n_markers), rng)
    raise ValueError(f"unknown init {how!r}; use 'single', 'rigid' or 'prior'")
