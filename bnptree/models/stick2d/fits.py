"""Deterministic rigid fits of stick parameters to their markers.

Used to start chains (``init="single"``) and, because they depend only on the data and on the
parts of the state a move leaves unchanged, to build split-merge launch states (docs/model.md
section 6).
"""

from __future__ import annotations

import numpy as np

from ...core import backend
from ...core import tree as _tree
from ...core.distributions import log_i0
from .base import joint_means
from .fit_kernels import fit_nodes_kernel
from .hyper import rates
from .kernels import COARSE, align_nodes
from .likelihood import observations
from .scan import theta_prior_terms_node, theta_T_marginal_terms, y_conditional_node
from .state import StickState, rotate, rotate_t, stick_lengths


def fit_sticks(model, data, parents, indicators, *, growth=None, x_missing=None,
               omega: float = 1.0, nu: float = 1.0, anchor=(0.0, 0.0)) -> StickState:
    """Fit every stick of the tree (parents, indicators) to its markers, in tree order.

    Per frame, a stick's angle is the principal axis of its markers (oriented away from its
    parent's distal end, and kept within pi/2 of the previous frame), its length six times
    the spread of the markers along the axis (y_1 ~ N(l/2, (l/6)^2) under the model), its
    joint the proximal end of that segment; y are the markers' mean local coordinates; the
    precisions are their conditional modes given the fit (prior means where data are few),
    with the scales ``omega`` and ``nu`` and the root at ``anchor`` (docs/model.md section 8).
    """
    h = model.hyper
    b = rates(h, StickState.scales(omega, nu))
    p, c = _tree.validate(parents, indicators)
    F = data.n_frames
    K1 = p.size
    X, M = data.filled, data.mask.astype(float)
    if x_missing is not None:
        X = np.where(data.mask[..., None], X, x_missing)
        M = np.ones_like(M)
    theta = np.zeros((K1, F))
    T = np.zeros((K1, F, 2))
    T[0] = np.asarray(anchor, dtype=float)
    s_yh = np.full(K1, np.nan)
    ends = np.zeros((K1, F, 2))
    ends[0] = T[0]
    prior_len = 6.0 / np.sqrt(h.a_syh / b.s_yh)
    for k in _tree.topological_order(p)[1:]:
        theta[k], T[k], s_yh[k], ends[k] = fit_geometry(X, M, np.flatnonzero(c == k),
                                                        ends[p[k]], prior_len)
    # local positions and precisions given the fit
    local = rotate_t(theta[c], X - T[c])
    n_obs = np.maximum(M.sum(axis=1), 1)
    y = np.einsum("if,ifd->id", M, local) / n_obs[:, None]
    res = X - T[c] - rotate(theta[c], y[:, None, :])
    s_x = np.full(K1, np.nan)
    s_yv = np.full(K1, np.nan)
    for k in range(1, K1):
        members = c == k
        sq = np.sum(M[members] * np.sum(res[members] ** 2, -1))
        s_x[k] = (h.a_sx + M[members].sum()) / (b.s_x + 0.5 * sq)
        s_yv[k] = (h.a_syv + 0.5 * members.sum()) / (b.s_yv + 0.5 * np.sum(y[members, 1] ** 2))
    L = stick_lengths(s_yh)
    ends_all = T + L[:, None, None] * np.stack([np.cos(theta), np.sin(theta)], -1)
    s_T = np.empty(K1)
    for k in range(K1):
        kids = np.flatnonzero(p == k)
        shape, rate = (h.a_0T, b.root_T) if k == 0 else (h.a_sT, b.s_T)
        sq = np.sum((T[kids] - ends_all[k]) ** 2)
        s_T[k] = (shape + kids.size * F) / (rate + 0.5 * sq)
    return StickState(parents=p, indicators=c, s_x=s_x, s_yh=s_yh, s_yv=s_yv, s_T=s_T, T=T,
                      theta=theta, y=y, growth=h.growth if growth is None else float(growth),
                      omega=float(omega), nu=float(nu), x_missing=x_missing)


def fit_geometry(X, M, members, parent_end, prior_len: float):
    """Rigid fit of one stick to its markers: ``(theta (F,), T (F, 2), s_yh, end (F, 2))``.

    Per frame the angle is the principal axis of the markers, oriented away from the parent's
    distal end (or, where the markers' centre sits on it, like the previous frame); the
    length is six times the spread along the axis (prior length for fewer than 3 markers).
    Its tolerances are relative to ``prior_len``, so a fit in other units is the same fit.
    """
    F = X.shape[1]
    w = M[members]  # (n, F)
    n_f = w.sum(axis=0)
    xs = X[members]
    mean = np.full((F, 2), np.nan)
    ok = n_f > 0
    mean[ok] = np.einsum("nf,nfd->fd", w, xs)[ok] / n_f[ok, None]
    mean = fill_frames(mean)
    d = xs - mean[None]
    cov = np.einsum("nf,nfd,nfe->fde", w, d, d)
    evals, evecs = np.linalg.eigh(cov)
    away = mean - parent_end
    axis = np.where((evals[:, 1] > 1e-12 * prior_len**2)[:, None], evecs[:, :, 1], away)
    axis[~np.any(axis != 0, axis=1)] = [1.0, 0.0]
    # orient each frame's axis away from the parent's distal end (the markers' centre lies
    # along the stick, beyond its joint); where the centre sits on the joint, keep the
    # previous frame's direction
    dist = np.linalg.norm(away, axis=1)
    ang = np.empty(F)
    for f in range(F):
        v = axis[f]
        if dist[f] > 1e-3 * prior_len or f == 0:
            ref = away[f]
        else:
            ref = np.array([np.cos(ang[f - 1]), np.sin(ang[f - 1])])
        if np.dot(v, ref) < 0:
            v = -v
        ang[f] = np.arctan2(v[1], v[0])
    e = np.stack([np.cos(ang), np.sin(ang)], -1)
    return (ang, *segment_along(d, w, members.size, mean, e, prior_len))


def segment_along(d, w, n_members: int, mean, e, prior_len: float):
    """A stick along the unit directions ``e`` (F, D) through the markers' centres ``mean``
    (F, D), given their offsets ``d`` (n, F, D) from them with weights ``w`` (n, F):
    ``(T, s_yh, end)`` with the length six times the spread along the axis (y_1 ~ N(l/2,
    (l/6)^2) under the model; ``prior_len`` for fewer than 3 markers or no spread)."""
    proj = np.einsum("nfd,fd->nf", d, e)
    total = w.sum()
    spread = np.sqrt(np.sum(w * proj**2) / total) if total > 0 else 0.0
    length = 6.0 * spread if n_members >= 3 and spread > 1e-6 * prior_len else prior_len
    T = mean - 0.5 * length * e
    return T, 36.0 / length**2, T + length * e


def fit_nodes(model, state, data, nodes) -> StickState:
    """Refit the geometry of ``nodes`` (given in parent-before-child order) to their current
    markers, given everything else; their other precisions are set to the prior means.

    Depends only on the data, the assignments and the other nodes' parameters, so it can
    build split-merge launch states (docs/model.md section 6). With the compiled backend it
    runs as :func:`.fit_kernels.fit_nodes_kernel` (the same arithmetic).
    """
    h, b = model.hyper, rates(model.hyper, state)
    X, M, _ = observations(model, state, data)
    prior_len = 6.0 / np.sqrt(h.a_syh / b.s_yh)
    changes = {f: np.array(getattr(state, f), dtype=float)
               for f in ("theta", "T", "s_yh", "s_x", "s_yv", "s_T")}
    if backend.compiled():
        fit_nodes_kernel(backend.frozen(X), backend.frozen(M),
                         *backend.ints(state.parents, state.indicators),
                         *(changes[f] for f in ("theta", "T", "s_yh", "s_x", "s_yv", "s_T")),
                         *backend.ints(nodes), float(prior_len), float(h.a_sx / b.s_x),
                         float(h.a_syv / b.s_yv), float(h.a_sT / b.s_T))
        return state.replace(**changes)
    for k in nodes:
        cur = state.replace(**changes)
        parent_end = joint_means(cur)[state.parents[k]]
        th, T, syh, _ = fit_geometry(X, M, np.flatnonzero(state.indicators == k), parent_end,
                                     prior_len)
        changes["theta"][k], changes["T"][k], changes["s_yh"][k] = th, T, syh
        changes["s_x"][k] = h.a_sx / b.s_x
        changes["s_yv"][k] = h.a_syv / b.s_yv
        changes["s_T"][k] = h.a_sT / b.s_T
    return state.replace(**changes)


ALIGN_HALF_WIDTH, ALIGN_POINTS = 0.5, 41
ALIGN_GRID = np.linspace(-ALIGN_HALF_WIDTH, ALIGN_HALF_WIDTH, ALIGN_POINTS)  # the turns d
ALIGN_GRID.flags.writeable = False


def align_rotations(model, state, data, nodes, half_width: float = ALIGN_HALF_WIDTH,
                    n_grid: int = ALIGN_POINTS) -> StickState:
    """Turn each of ``nodes`` (parents first) to its best common rotation: a launch
    refinement for split-merge (docs/model.md section 6).

    A stick's angles and its markers' local positions y have a near-symmetry: turning every
    y_i by -d and every theta_kf by +d leaves the data term unchanged, and only the priors
    (y about the stick's axis, theta about the parent's angle) pin d. The restricted scans
    move along it only slowly (theta given y, then y given theta), so a launch can be off
    by a tenth of a radian or more, which costs tens of nats in the reverse density. For
    each node this takes y at its conditional mean, and over turns d of a grid of ``n_grid``
    points in [-half_width, half_width] (every ``COARSE``-th point, then those within one
    coarse step of the best of them) scores the y prior of R(-d) y plus, for each frame,
    the log normaliser of theta's von Mises with T integrated out (the scan's theta
    proposal, :func:`~bnptree.models.stick_updates.theta_T_marginal_terms`, affine in y, so
    three evaluations give the whole grid); it sets theta to that von Mises' mean at the
    best d, y turned with it. Deterministic: it depends on nothing but the launch state and
    the data. With the compiled backend it runs as :func:`.kernels.align_nodes` (the same
    arithmetic).
    """
    state = state.replace(theta=np.array(state.theta, dtype=float),
                          y=np.array(state.y, dtype=float))
    X, M, Fi = observations(model, state, data)
    d = (ALIGN_GRID if (half_width, n_grid) == (ALIGN_HALF_WIDTH, ALIGN_POINTS)
         else np.linspace(-half_width, half_width, n_grid))
    if backend.compiled():
        h = model.hyper
        align_nodes(*(backend.frozen(v) for v in (X, M, Fi)),
                    *backend.ints(state.parents, state.indicators),
                    state.theta, *backend.fields(state, ("T", "s_x", "s_yh", "s_yv", "s_T")),
                    state.y, *backend.ints(nodes),
                    float(h.kappa_rho), float(h.kappa_nd), d)
        return state
    for k in nodes:
        k = int(k)
        members = np.flatnonzero(state.indicators == k)
        if members.size == 0:
            continue
        y0 = y_conditional_node(X, M, Fi, state, k, members)[0]
        # theta's (a, b) are affine in y, and R(-d) y = cos d y + sin d (y2, -y1): their
        # values at y, at (y2, -y1) and at 0 give them at any turn in O(F)
        basis = np.stack([y0, np.stack([y0[:, 1], -y0[:, 0]], 1), np.zeros_like(y0)])
        (ay, ap, a0), (by, bp, b0) = theta_T_marginal_terms(model, state, data, k, ys=basis)
        kids = np.flatnonzero(state.parents == k)
        a1, b1 = theta_prior_terms_node(model, state.theta, state.parents, k, kids)
        terms = (a0 + a1, ay - a0, ap - a0, b0 + b1, by - b0, bp - b0)
        scales = (3.0 / np.sqrt(state.s_yh[k]), state.s_yh[k], state.s_yv[k])
        # every COARSE-th turn, then the turns around the best of them; the best of those,
        # the first on ties (the whole grid's argmax where the score is unimodal on the
        # coarse grid's scale)
        coarse = np.union1d(np.arange(0, n_grid, COARSE), [n_grid - 1])
        gc = int(coarse[np.argmax(_turn_score(d[coarse], terms, y0, scales))])
        rows = np.union1d(coarse, np.arange(max(gc - COARSE + 1, 0),
                                            min(gc + COARSE, n_grid)))
        g = int(rows[np.argmax(_turn_score(d[rows], terms, y0, scales))])
        a, b, y1, y2 = _turned(d[[g]], terms, y0)
        state.theta[k] = np.arctan2(b[0], a[0])
        state.y[members] = np.stack([y1[0], y2[0]], 1)
    return state


def _turned(d, terms, y0):
    """theta's von Mises (a, b) (turns, F) and the turned local positions' two coordinates
    (turns, n) at the turns ``d``; ``terms`` are (a, b) at no turn and their changes along
    cos d and sin d (:func:`align_rotations`)."""
    a0, a_cos, a_sin, b0, b_cos, b_sin = terms
    cos, sin = np.cos(d)[:, None], np.sin(d)[:, None]
    return (a0 + cos * a_cos + sin * a_sin, b0 + cos * b_cos + sin * b_sin,
            cos * y0[:, 0] + sin * y0[:, 1], cos * y0[:, 1] - sin * y0[:, 0])


def _turn_score(d, terms, y0, scales):
    """The alignment score of each turn in ``d``: the von Mises log normalisers plus the
    turned positions' prior, ``scales = (l / 2, s_yh, s_yv)``."""
    half, s_yh, s_yv = scales
    a, b, y1, y2 = _turned(d, terms, y0)
    return (np.sum(log_i0(np.hypot(a, b)), axis=1) - 0.5 * s_yh * np.sum((y1 - half) ** 2, axis=1)
            - 0.5 * s_yv * np.sum(y2**2, axis=1))


def fill_frames(mean: np.ndarray) -> np.ndarray:
    """Fill frames with no observed member from the nearest frame that has one."""
    ok = ~np.isnan(mean[:, 0])
    if ok.all():
        return mean
    if not ok.any():
        return np.zeros_like(mean)
    idx = np.flatnonzero(ok)
    frames = np.arange(mean.shape[0])
    nearest = idx[np.abs(frames[:, None] - idx[None, :]).argmin(axis=1)]
    return mean[nearest]
