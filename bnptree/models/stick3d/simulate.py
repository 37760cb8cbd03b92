"""Drawing (state, data) from the 3-D stick model's joint, redrawing data, and starting
states."""

from __future__ import annotations

import numpy as np

from ...core.markers import MarkerData
from ...core.rigidity import rigid_start
from ...engine.nodes import draw_nodes_in_tree_order
from ..stick2d.hyper import rates
from ..stick2d.simulate import (
    draw_anchor,
    draw_scales,
    draw_tree,
    initial_anchor,
    initial_scales,
)
from ..stick2d.tempering import frame_counts, tempered_noise, tempered_tree_weight
from .fits import fit_sticks
from .likelihood import require_3d, sample_latents
from .state import Stick3DState, stick_lengths

__all__ = ["init_state", "sample_data", "sample_prior"]


def sample_prior(model, n_markers: int, n_frames: int, rng: np.random.Generator, *,
                 tree=None, mask=None, scales=None,
                 anchor=None) -> tuple[Stick3DState, MarkerData]:
    """Draw (state, data) from the joint: tree, scales and anchor (when learned), node
    parameters in tree order, y, x (``tree=(parents, indicators)`` holds the tree fixed,
    ``scales=(omega, nu)`` the scales, ``anchor`` (3,) the root's position, ``mask`` (I, F)
    the gaps)."""
    h = model.hyper
    I, F = int(n_markers), int(n_frames)
    if I < 1 or F < 2:
        raise ValueError(f"need n_markers >= 1 and n_frames >= 2, got {I}, {F}")
    growth, parents, indicators = draw_tree(h, I, rng, tree)
    counts = frame_counts(model, I, F, mask)
    if h.likelihood_power != 1.0:  # the tempered prior's tree weights (by rejection)
        while tree is None and rng.random() >= tempered_tree_weight(h, indicators, counts, 3):
            growth, parents, indicators = draw_tree(h, I, rng, None)
    omega, nu = draw_scales(h, rng, scales)
    K = parents.size - 1
    nan = np.full(K + 1, np.nan)
    s_T = nan.copy()
    s_T[0] = rng.gamma(h.a_0T, 1.0 / rates(h, Stick3DState.scales(omega, nu)).root_T)
    R = np.broadcast_to(np.eye(3), (K + 1, F, 3, 3)).copy()
    T = np.zeros((K + 1, F, 3))
    T[0] = draw_anchor(h, rng, anchor, 3)
    state = Stick3DState(parents=parents, indicators=indicators, s_x=nan.copy(),
                         s_yh=nan.copy(), s_yv=nan.copy(), s_T=s_T, T=T,
                         R=R, y=np.zeros((I, 3)), growth=growth, omega=omega, nu=nu)
    state = draw_nodes_in_tree_order(model, state, rng)
    if h.likelihood_power != 1.0:
        state = tempered_noise(h, state, counts, 3, rng, scales is None)
    x = np.zeros((I, F, 3))
    if mask is not None:
        m = np.asarray(mask, dtype=bool)
        if m.shape != (I, F):
            raise ValueError(f"mask must have shape ({I}, {F}), got {m.shape}")
        x[~m] = np.nan
    return sample_data(model, state, rng, data=MarkerData(x), latents=True)


def sample_data(model, state, rng, data: MarkerData | None = None,
                latents: bool = True) -> tuple[Stick3DState, MarkerData]:
    """Redraw x given the rest, and y when ``latents`` (keeps ``data``'s mask and names)."""
    k = state.indicators
    I, F = k.size, state.T.shape[1]
    if latents:
        sd = np.column_stack([1.0 / np.sqrt(state.s_yh[k])]
                             + [1.0 / np.sqrt(state.s_yv[k])] * 2)
        mean = np.column_stack([0.5 * stick_lengths(state.s_yh)[k], np.zeros(I), np.zeros(I)])
        state = state.replace(y=mean + sd * rng.standard_normal((I, 3)))
    x = (np.einsum("ifab,ib->ifa", state.R[k], state.y) + state.T[k]
         + rng.standard_normal((I, F, 3)) / np.sqrt(state.s_x[k])[:, None, None])
    data = MarkerData(x, _checked=True) if data is None else data.with_positions(x)
    return state, data


def init_state(model, data: MarkerData, rng, how: str = "single") -> Stick3DState:
    """A starting state: ``"single"`` (one stick holding every marker, fitted to them),
    ``"rigid"`` (sticks fitted to groups of markers that keep their distances, as in 2-D) or
    ``"prior"`` (tree and parameters from the prior, y from its conditional), with the
    scales and anchor (when learned) from the data as in 2-D."""
    require_3d(data)
    omega, nu = initial_scales(model, data)
    anchor = initial_anchor(model, data)
    if how == "single":
        return fit_sticks(model, data, np.array([-1, 0]), np.ones(data.n_markers, dtype=np.int64),
                          omega=omega, nu=nu, anchor=anchor)
    if how == "rigid":
        return fit_sticks(model, data, *rigid_start(data, rng), omega=omega, nu=nu,
                          anchor=anchor)
    if how == "prior":
        state, _ = sample_prior(model, data.n_markers, data.n_frames, rng, scales=(omega, nu),
                                anchor=anchor)
        return sample_latents(model, state, data, np.arange(data.n_markers), rng)
    raise ValueError(f"unknown init {how!r}; use 'single', 'rigid' or 'prior'")
