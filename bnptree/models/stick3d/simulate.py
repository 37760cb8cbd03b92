"""Drawing (state, data) from the 3-D stick model's joint, redrawing data, and starting
states."""

from __future__ import annotations

import numpy as np

from ...core import tree as _tree
from ...core.markers import MarkerData
from ...core.prior import TreePrior
from ...engine.nodes import draw_nodes_in_tree_order
from ..stick2d.hyper import rates
from .likelihood import require_3d, sample_latents
from .state import Stick3DState, stick_lengths

__all__ = ["init_state", "kabsch", "sample_data", "sample_prior"]


def sample_prior(model, n_markers: int, n_frames: int, rng: np.random.Generator, *,
                 tree=None, mask=None) -> tuple[Stick3DState, MarkerData]:
    """Draw (state, data) from the joint: tree, node parameters in tree order, y, x
    (``tree=(parents, indicators)`` holds the tree fixed, ``mask`` (I, F) the gaps)."""
    h = model.hyper
    I, F = int(n_markers), int(n_frames)
    if I < 1 or F < 2:
        raise ValueError(f"need n_markers >= 1 and n_frames >= 2, got {I}, {F}")
    if h.growth_prior is not None and tree is None:
        growth = float(rng.gamma(h.growth_prior[0], 1.0 / h.growth_prior[1]))
    else:
        growth = h.growth
    if tree is None:
        parents, indicators = TreePrior(growth).sample(I, rng)
    else:
        parents, indicators = _tree.validate(*tree)
        if indicators.size != I:
            raise ValueError(f"tree has {indicators.size} data, expected {I}")
    K = parents.size - 1
    nan = np.full(K + 1, np.nan)
    s_T = nan.copy()
    s_T[0] = rng.gamma(h.a_0T, 1.0 / rates(h, Stick3DState).root_T)
    R = np.broadcast_to(np.eye(3), (K + 1, F, 3, 3)).copy()
    state = Stick3DState(parents=parents, indicators=indicators, s_x=nan.copy(),
                         s_yh=nan.copy(), s_yv=nan.copy(), s_T=s_T, T=np.zeros((K + 1, F, 3)),
                         R=R, y=np.zeros((I, 3)), growth=growth)
    state = draw_nodes_in_tree_order(model, state, rng)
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


def kabsch(P, Q, w=None) -> np.ndarray:
    """The rotation R minimising ``sum_n w_n |Q_n - R P_n|^2`` for centred point sets P, Q
    (n, 3) (Kabsch 1976; det R = +1)."""
    w = np.ones(P.shape[0]) if w is None else np.asarray(w, dtype=float)
    H = (P * w[:, None]).T @ Q
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
    return Vt.T @ np.diag([1.0, 1.0, d]) @ U.T


def _single_stick(model, data: MarkerData) -> Stick3DState:
    """One stick holding every marker: its axes the principal axes of the markers in the
    frame where most are seen, each frame's rotation the Kabsch fit to that frame (the
    previous frame's where fewer than three markers are shared), y the markers' positions
    in those axes shifted to start at 0 along the stick, T the least-squares joint."""
    h = model.hyper
    x, mask = data.positions, data.mask
    I, F = mask.shape
    ref = int(np.argmax(mask.sum(axis=0)))
    obs = mask[:, ref]
    c_ref = x[obs, ref].mean(axis=0)
    V = np.linalg.svd(x[obs, ref] - c_ref)[2] if obs.sum() > 1 else np.eye(3)
    P = V.T if np.linalg.det(V.T) > 0 else V.T @ np.diag([1.0, 1.0, -1.0])
    R = np.empty((F, 3, 3))
    for f in range(F):
        both = mask[:, f] & obs
        if both.sum() >= 3:
            R[f] = kabsch(x[both, ref] - x[both, ref].mean(axis=0),
                          x[both, f] - x[both, f].mean(axis=0)) @ P
        else:
            R[f] = R[f - 1] if f else P
    first = np.where(obs, ref, np.argmax(mask, axis=1))
    local = np.empty((I, 3))
    for i in range(I):
        f = first[i]
        o = mask[:, f] & obs if (mask[:, f] & obs).any() else mask[:, f]
        local[i] = R[f].T @ (x[i, f] - x[o, f].mean(axis=0))
    y = local - np.array([local[:, 0].min(), 0.0, 0.0])
    length = max(2.0 * float(y[:, 0].mean()), 1e-6 * (1.0 + float(np.abs(x[mask]).max())))
    fitted = np.einsum("fab,ib->ifa", R, y)
    T = np.array([np.mean(x[mask[:, f], f] - fitted[mask[:, f], f], axis=0)
                  if mask[:, f].any() else np.zeros(3) for f in range(F)])
    res = np.where(mask[..., None], x - fitted - T, 0.0)
    var_x = float(np.sum(res**2) / max(1, 3 * mask.sum()))
    var_v = float(np.mean(y[:, 1:] ** 2))
    s_x = 1.0 / var_x if var_x > 1e-12 else h.a_sx / h.b_sx
    s_yv = 1.0 / var_v if var_v > 1e-12 else h.a_syv / h.b_syv
    nan = np.array([np.nan])
    return Stick3DState(parents=np.array([-1, 0]), indicators=np.ones(I, dtype=np.int64),
                        s_x=np.concatenate([nan, [s_x]]),
                        s_yh=np.concatenate([nan, [36.0 / length**2]]),
                        s_yv=np.concatenate([nan, [s_yv]]),
                        s_T=np.array([h.a_0T / h.b_0T, h.a_sT / h.b_sT]),
                        T=np.stack([np.zeros((F, 3)), T]),
                        R=np.stack([np.broadcast_to(np.eye(3), (F, 3, 3)), R]), y=y,
                        growth=h.growth)


def init_state(model, data: MarkerData, rng, how: str = "single") -> Stick3DState:
    """A starting state: ``"single"`` (one stick holding every marker, fitted to them) or
    ``"prior"`` (tree and parameters from the prior, y from its conditional)."""
    require_3d(data)
    if how == "single":
        return _single_stick(model, data)
    if how == "prior":
        state, _ = sample_prior(model, data.n_markers, data.n_frames, rng)
        return sample_latents(model, state, data, np.arange(data.n_markers), rng)
    raise ValueError(f"unknown init {how!r}; use 'single' or 'prior'")
