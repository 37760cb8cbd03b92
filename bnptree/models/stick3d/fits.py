"""Deterministic rigid fits of 3-D sticks to their markers (docs/model.md section 10): chain
starts and split-merge launch states, from the data and the parts of the state a move
leaves unchanged."""

from __future__ import annotations

import numpy as np

from ...core import tree as _tree
from ..stick2d.fits import fill_frames, segment_along
from ..stick2d.hyper import rates
from .base import joint_means
from .likelihood import observations
from .state import Stick3DState, stick_lengths

__all__ = ["fit_geometry", "fit_nodes", "fit_sticks", "frame_with_axis", "kabsch",
           "kabsch_frames", "roll_about_x"]


def kabsch(P, Q, w=None) -> np.ndarray:
    """The rotation R minimising ``sum_n w_n |Q_n - R P_n|^2`` for centred point sets P, Q
    (n, 3) (Kabsch 1976; det R = +1)."""
    w = np.ones(P.shape[0]) if w is None else np.asarray(w, dtype=float)
    U, _, Vt = np.linalg.svd((P * w[:, None]).T @ Q)
    d = 1.0 if np.linalg.det(Vt.T @ U.T) >= 0 else -1.0
    return Vt.T @ np.diag([1.0, 1.0, d]) @ U.T


def kabsch_frames(P, Q, both):
    """:func:`kabsch` of a reference configuration P (n, 3) onto every frame of Q (n, F, 3),
    each frame with the markers ``both`` (n, F) marks, centred on their means, in one
    batched SVD: ``(good (F,), rotations (n_good, 3, 3))`` for the frames with three or
    more such markers."""
    w = both.astype(float)
    cnt = w.sum(axis=0)
    good = cnt >= 3
    w, Q = w[:, good], Q[:, good]
    n = cnt[good]
    cP = np.einsum("nf,nd->fd", w, P) / n[:, None]
    cQ = np.einsum("nf,nfd->fd", w, Q) / n[:, None]
    H = np.einsum("nf,nfa,nfb->fab", w, P[:, None, :] - cP[None], Q - cQ[None])
    U, _, Vt = np.linalg.svd(H)
    V, Ut = np.swapaxes(Vt, -1, -2), np.swapaxes(U, -1, -2)
    d = np.where(np.linalg.det(V @ Ut) >= 0, 1.0, -1.0)
    return good, (V * np.stack([np.ones_like(d), np.ones_like(d), d], -1)[:, None, :]) @ Ut


def frame_with_axis(e) -> np.ndarray:
    """A rotation whose first column is the unit vector ``e`` (the others completed from the
    coordinate axis least aligned with it)."""
    e = np.asarray(e, dtype=float)
    ref = np.eye(3)[int(np.argmin(np.abs(e)))]
    b = np.cross(e, ref)
    b /= np.linalg.norm(b)
    return np.column_stack([e, b, np.cross(e, b)])


def fit_geometry(X, M, members, parent_end, prior_len: float):
    """Rigid fit of one stick: ``(R (F, 3, 3), T (F, 3), s_yh, end (F, 3))``.

    The stick's axes are the principal axes of its markers in the frame where most are seen
    (the first pointing away from the parent's end), carried to every other frame by the
    Kabsch rotation of the markers seen in both (the previous frame's where fewer than three
    are); with fewer than three markers, the axis points from the parent's end to the
    markers' centre. The length is six times the spread along the axis (the prior length
    for fewer than three markers); tolerances are relative to ``prior_len``.
    """
    F = X.shape[1]
    w = M[members]
    n_f = w.sum(axis=0)
    xs = X[members]
    mean = np.full((F, 3), np.nan)
    ok = n_f > 0
    mean[ok] = np.einsum("nf,nfd->fd", w, xs)[ok] / n_f[ok, None]
    mean = fill_frames(mean)
    away = mean - parent_end
    R = np.empty((F, 3, 3))
    seen = w > 0
    if members.size >= 3:
        ref = int(np.argmax(n_f))
        obs = seen[:, ref]
        c_ref = xs[obs, ref].mean(axis=0)
        P = np.linalg.svd(xs[obs, ref] - c_ref)[2].T if obs.sum() > 1 else np.eye(3)
        if np.dot(P[:, 0], away[ref]) < 0:
            P[:, :2] = -P[:, :2]
        if np.linalg.det(P) < 0:
            P[:, 2] = -P[:, 2]
        good, K = kabsch_frames(xs[:, ref], xs, seen & obs[:, None])
        R[good] = K @ P
        for f in np.flatnonzero(~good):
            R[f] = R[f - 1] if f else P
    else:
        for f in range(F):
            d = np.linalg.norm(away[f])
            e = away[f] / d if d > 1e-9 * prior_len else (R[f - 1][:, 0] if f else np.eye(3)[0])
            R[f] = frame_with_axis(e)
    return (R, *segment_along(xs - mean[None], w, members.size, mean, R[..., :, 0], prior_len))


def fit_sticks(model, data, parents, indicators, *, omega: float = 1.0, nu: float = 1.0,
               anchor=(0.0, 0.0, 0.0)) -> Stick3DState:
    """Fit every stick of the tree (parents, indicators) to its markers, in tree order; y
    are the markers' mean local coordinates, the precisions their conditional modes given
    the fit, with the scales ``omega`` and ``nu`` and the root at ``anchor``."""
    h = model.hyper
    b = rates(h, Stick3DState.scales(omega, nu))
    p, c = _tree.validate(parents, indicators)
    F, K1 = data.n_frames, p.size
    X, M = data.filled, data.mask.astype(float)
    R = np.broadcast_to(np.eye(3), (K1, F, 3, 3)).copy()
    T = np.zeros((K1, F, 3))
    T[0] = np.asarray(anchor, dtype=float)
    s_yh = np.full(K1, np.nan)
    ends = np.zeros((K1, F, 3))
    ends[0] = T[0]
    prior_len = 6.0 / np.sqrt(h.a_syh / b.s_yh)
    for k in _tree.topological_order(p)[1:]:
        R[k], T[k], s_yh[k], ends[k] = fit_geometry(X, M, np.flatnonzero(c == k), ends[p[k]],
                                                    prior_len)
    local = np.einsum("ifad,ifa->ifd", R[c], X - T[c])
    y = np.einsum("if,ifd->id", M, local) / np.maximum(M.sum(axis=1), 1)[:, None]
    res = X - T[c] - np.einsum("ifab,ib->ifa", R[c], y)
    s_x = np.full(K1, np.nan)
    s_yv = np.full(K1, np.nan)
    for k in range(1, K1):
        m = c == k
        sq = np.sum(M[m] * np.sum(res[m] ** 2, -1))
        s_x[k] = (h.a_sx + 1.5 * M[m].sum()) / (b.s_x + 0.5 * sq)
        s_yv[k] = (h.a_syv + m.sum()) / (b.s_yv + 0.5 * np.sum(y[m, 1:] ** 2))
    ends_all = T + stick_lengths(s_yh)[:, None, None] * R[..., :, 0]
    s_T = np.empty(K1)
    for k in range(K1):
        kids = np.flatnonzero(p == k)
        shape, rate = (h.a_0T, b.root_T) if k == 0 else (h.a_sT, b.s_T)
        s_T[k] = (shape + 1.5 * kids.size * F) / (rate + 0.5 * np.sum((T[kids] - ends_all[k]) ** 2))
    return Stick3DState(parents=p, indicators=c, s_x=s_x, s_yh=s_yh, s_yv=s_yv, s_T=s_T, T=T,
                        R=R, y=y, growth=h.growth, omega=float(omega), nu=float(nu))


def fit_nodes(model, state, data, nodes) -> Stick3DState:
    """Refit the geometry of ``nodes`` (parents first) to their current markers given
    everything else; their other precisions at the prior means."""
    h, b = model.hyper, rates(model.hyper, state)
    X, M, _ = observations(model, state, data)
    prior_len = 6.0 / np.sqrt(h.a_syh / b.s_yh)
    changes = {f: np.array(getattr(state, f)) for f in ("R", "T", "s_yh", "s_x", "s_yv", "s_T")}
    for k in nodes:
        parent_end = joint_means(state.replace(**changes))[state.parents[k]]
        R, T, syh, _ = fit_geometry(X, M, np.flatnonzero(state.indicators == k), parent_end,
                                    prior_len)
        changes["R"][k], changes["T"][k], changes["s_yh"][k] = R, T, syh
        changes["s_x"][k] = h.a_sx / b.s_x
        changes["s_yv"][k] = h.a_syv / b.s_yv
        changes["s_T"][k] = h.a_sT / b.s_T
    return state.replace(**changes)


def roll_about_x(psi: float) -> np.ndarray:
    """The rotation by ``psi`` about the local x axis (a stick's own axis)."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
