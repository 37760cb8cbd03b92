"""Parameter updates of the stick model (docs/model.md section 4): each takes
``(model, state, data, rng)`` and returns ``(state, n_proposed, n_accepted)``; none modifies
its input arrays.

Nodes are updated in blocks that are conditionally independent given the rest, so each
block is one vectorised draw: translations by depth parity (a node's T couples only to its
parent's and children's), angles by depth parity x frame parity (with the I0 correction,
theta_kf also couples to theta_rho,f+1 and theta_c,f-1, which still have the other depth
parity)."""

from __future__ import annotations

import numpy as np

from ...core import backend
from ...core import tree as _tree
from ...core.distributions import vonmises_sample
from ...core.prior import TreePrior
from .conditionals import (
    T_conditional,
    anchor_conditional,
    s_T_conditional,
    s_x_conditional,
    s_yv_conditional,
    scales_conditional,
    theta_correction,
    theta_prior_terms,
    theta_proposal_terms,
)
from .hyper import rates
from .kernels import rotations
from .likelihood import observations
from .state import rotate
from .update_kernels import (
    joint_precision_step,
    noise_step,
    translations_step,
    vertical_step,
)

__all__ = [
    "gamma_update",
    "parity_blocks",
    "update_anchor",
    "s_yh_elements",
    "s_yh_get",
    "s_yh_set",
    "update_T",
    "update_growth",
    "update_missing",
    "update_s_T",
    "update_s_x",
    "update_s_yv",
    "update_theta",
    "update_y",
]


def update_y(model, state, data, rng):
    """y_i | x_i, phi for every marker: Gaussian (docs/model.md section 4; the model's
    ``sample_latents``)."""
    I = state.indicators.size
    return model.sample_latents(state, data, np.arange(I), rng), I, I


def update_T(model, state, data, rng, conditional=T_conditional):
    """T_k | rest for all frames, in two vectorised half-sweeps by depth parity
    (``conditional(model, state, data, nodes) -> (mean, precision)``; the 3-D model passes
    its own)."""
    p = state.parents
    K1 = p.size
    depth = _tree.depths(p)
    if backend.compiled() and conditional is T_conditional:
        X, M, _ = observations(model, state, data)
        T = np.array(state.T, dtype=float)
        translations_step(backend.frozen(X), backend.frozen(M),
                          *backend.ints(p, state.indicators, depth),
                          *backend.fields(state, ("theta",)), T,
                          *backend.fields(state, ("s_x", "s_yh", "s_T", "y")),
                          backend.generator(rng))
        n = (K1 - 1) * T.shape[1]
        return state.replace(T=T), n, n
    for parity in (1, 0):
        nodes = np.flatnonzero((depth % 2 == parity) & (np.arange(K1) > 0))
        if nodes.size == 0:
            continue
        mean, prec = conditional(model, state, data, nodes)
        T = np.array(state.T)
        T[nodes] = mean + rng.standard_normal(mean.shape) / np.sqrt(prec)[..., None]
        state = state.replace(T=T)
    n = (K1 - 1) * state.T.shape[1]
    return state, n, n


def parity_blocks(depth, n_frames: int):
    """The sites of the angle or rotation updates in conditionally independent blocks:
    ``(rows, cols)`` for non-root nodes of depth parity 1 then 0 (parities without nodes
    left out), each with the frames of parity 0 then 1."""
    depth = np.asarray(depth)
    frames = np.arange(n_frames)
    for dpar in (1, 0):
        rows = np.flatnonzero((depth % 2 == dpar) & (np.arange(depth.size) > 0))
        if rows.size == 0:
            continue
        for fpar in (0, 1):
            yield rows, frames[frames % 2 == fpar]


def update_theta(model, state, data, rng, log_correction=None):
    """theta_kf: eq. (19) as an independence proposal, MH-corrected by g (docs/model.md
    section 4).

    Four vectorised quarter-sweeps (depth parity x frame parity) whose sites are
    conditionally independent. ``log_correction(model, theta, parents)`` is g at every
    (node, frame), by default the exact
    :func:`~bnptree.models.stick2d.conditionals.theta_correction`, which the compiled
    backend runs as :func:`.kernels.rotations`.
    """
    p = state.parents
    K1, F = state.theta.shape
    if K1 == 1:
        return state, 0, 0
    if log_correction is None:
        if backend.compiled():
            X, M, _ = observations(model, state, data)
            theta = np.array(state.theta, dtype=float)
            h = model.hyper
            n_prop, n_acc = rotations(
                backend.frozen(X), backend.frozen(M),
                *backend.ints(p, state.indicators, _tree.depths(p)),
                theta, *backend.fields(state, ("T", "s_x", "s_yh", "s_T", "y")),
                float(h.kappa_rho), float(h.kappa_nd), backend.generator(rng))
            return state.replace(theta=theta), int(n_prop), int(n_acc)
        log_correction = theta_correction
    depth = _tree.depths(p)
    a0, b0 = theta_proposal_terms(model, state, data)
    theta = np.array(state.theta)
    n_prop = n_acc = 0
    for rows, cols in parity_blocks(depth, F):
        a, b = theta_prior_terms(model, theta, p)
        a = (a + a0)[np.ix_(rows, cols)]
        b = (b + b0)[np.ix_(rows, cols)]
        prop = vonmises_sample(np.arctan2(b, a), np.hypot(a, b), rng)
        n_prop += prop.size
        g_old = log_correction(model, theta, p)[np.ix_(rows, cols)]
        cand = np.array(theta)
        cand[np.ix_(rows, cols)] = prop
        g_new = log_correction(model, cand, p)[np.ix_(rows, cols)]
        accept = np.log(rng.random(prop.shape)) < g_new - g_old
        n_acc += int(accept.sum())
        block = theta[np.ix_(rows, cols)]
        theta[np.ix_(rows, cols)] = np.where(accept, prop, block)
    return state.replace(theta=theta), n_prop, n_acc


def gamma_update(field, conditional, root: bool):
    def update(model, state, data, rng):
        shape, rate = conditional(model, state, data)
        s = np.array(getattr(state, field))
        start = 0 if root else 1
        s[start:] = rng.gamma(shape[start:], 1.0 / rate[start:])
        n = s.size - start
        return state.replace(**{field: s}), n, n

    update.__name__ = f"update_{field}"
    update.__doc__ = f"Draw {field} from its Gamma full conditional ({conditional.__name__})."
    return update


_update_s_x = gamma_update("s_x", s_x_conditional, root=False)
_update_s_yv = gamma_update("s_yv", s_yv_conditional, root=False)
_update_s_T = gamma_update("s_T", s_T_conditional, root=True)


def update_s_x(model, state, data, rng):
    """Draw s_x from its Gamma full conditional (:func:`.conditionals.s_x_conditional`; the
    compiled backend in one call of :func:`.update_kernels.noise_step`, the same draws)."""
    if not backend.compiled():
        return _update_s_x(model, state, data, rng)
    h = model.hyper
    X, M, Fi = observations(model, state, data)
    s = np.array(state.s_x, dtype=float)
    noise_step(backend.frozen(X), backend.frozen(M), backend.frozen(Fi),
               *backend.ints(state.indicators), *backend.fields(state, ("theta", "T", "y")),
               s, float(h.a_sx), float(h.likelihood_power), float(rates(h, state).s_x),
               backend.generator(rng))
    return state.replace(s_x=s), s.size - 1, s.size - 1


def update_s_yv(model, state, data, rng):
    """Draw s_yv from its Gamma full conditional (:func:`.conditionals.s_yv_conditional`;
    compiled: :func:`.update_kernels.vertical_step`, the same draws)."""
    if not backend.compiled():
        return _update_s_yv(model, state, data, rng)
    h = model.hyper
    s = np.array(state.s_yv, dtype=float)
    vertical_step(*backend.ints(state.indicators), *backend.fields(state, ("y",)), s,
                  float(h.a_syv), float(rates(h, state).s_yv), backend.generator(rng))
    return state.replace(s_yv=s), s.size - 1, s.size - 1


def update_s_T(model, state, data, rng):
    """Draw s_T (the root's too) from its Gamma full conditional
    (:func:`.conditionals.s_T_conditional`; compiled:
    :func:`.update_kernels.joint_precision_step`, the same draws)."""
    if not backend.compiled():
        return _update_s_T(model, state, data, rng)
    h, r = model.hyper, rates(model.hyper, state)
    s = np.array(state.s_T, dtype=float)
    joint_precision_step(*backend.ints(state.parents),
                         *backend.fields(state, ("theta", "T", "s_yh")), s, float(h.a_sT),
                         float(h.a_0T), float(r.s_T), float(r.root_T), backend.generator(rng))
    return state.replace(s_T=s), s.size, s.size


def s_yh_elements(state):
    """The nodes whose s_yh is slice-sampled (all non-root nodes)."""
    return range(1, state.parents.size)


def s_yh_get(state, k):
    """The slice coordinate u = log s_yh of node k."""
    return float(np.log(state.s_yh[k]))


def s_yh_set(state, k, u):
    s = np.array(state.s_yh)
    s[k] = np.exp(u)
    return state.replace(s_yh=s)


def update_scales(model, state, data, rng):
    """omega and nu from their Gamma conditionals (docs/model.md section 8); fixed at 1 in
    the paper's model."""
    if not model.hyper.learns_scale:
        return state, 0, 0
    shape_w, rate_w, shape_n, rate_n = scales_conditional(model, state)
    omega = float(rng.gamma(shape_w, 1.0 / rate_w))
    nu = float(rng.gamma(shape_n, 1.0 / rate_n))
    return state.replace(omega=omega, nu=nu), 2, 2


def update_anchor(model, state, data, rng):
    """The anchor T_0 (the root's position, the same in every frame) from its Gaussian
    conditional (docs/model.md section 8); fixed at the origin in the paper's model."""
    if not model.hyper.learns_anchor:
        return state, 0, 0
    mean, prec = anchor_conditional(model, state)
    T = np.array(state.T)
    T[0] = mean + rng.standard_normal(mean.shape) / np.sqrt(prec)
    return state.replace(T=T), 1, 1


def update_growth(model, state, data, rng):
    """lambda | K by Escobar & West (1995) when the model has a growth prior; else fixed."""
    gp = model.hyper.growth_prior
    if gp is None:
        return state, 0, 0
    lam = TreePrior(state.growth).update_growth(state.parents.size - 1, state.indicators.size,
                                                rng, gp[0], gp[1])
    return state.replace(growth=lam), 1, 1


def update_missing(model, state, data, rng):
    """Imputed x_if ~ N(R y_i + T, I / s_x) at unobserved entries (``missing="impute"``)."""
    if model.missing != "impute" or not data.has_missing:
        return state, 0, 0
    c = state.indicators
    I, F = data.mask.shape
    x = (rotate(state.theta[c], state.y[:, None, :]) + state.T[c]
         + rng.standard_normal((I, F, 2)) / np.sqrt(state.s_x[c])[:, None, None])
    n = int((~data.mask).sum())
    return state.replace(x_missing=np.where(data.mask[..., None], 0.0, x)), n, n
