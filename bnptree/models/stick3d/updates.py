"""Parameter updates of the 3-D stick model (docs/model.md sections 4 and 10): each takes
``(model, state, data, rng)`` and returns ``(state, n_proposed, n_accepted)``.

Translations are drawn by depth parity; rotations by depth parity x frame parity, whose
sites share no factor of the joint (g couples R_kf only to R_rho,f+1 and R_c,f-1)."""

from __future__ import annotations

import numpy as np

from ...core import backend
from ...core import tree as _tree
from ...core.matrix_fisher import mf_draw
from ..stick2d.updates import (
    gamma_update,
    parity_blocks,
    s_yh_get,
    s_yh_set,
    update_anchor,
    update_growth,
    update_scales,
    update_y,
)
from ..stick2d.updates import update_T as _update_T
from .base import pair_series_args
from .conditionals import (
    T_conditional,
    rotation_correction,
    rotation_data_terms,
    rotation_prior_terms,
    s_T_conditional,
    s_x_conditional,
    s_yv_conditional,
)
from .kernels import rotation_update

__all__ = ["s_yh_get", "s_yh_set", "update_R", "update_T", "update_anchor", "update_growth",
           "update_s_T", "update_s_x", "update_s_yv", "update_scales", "update_y"]


def update_T(model, state, data, rng):
    """T_k | rest for all frames, in two half-sweeps by depth parity (the 2-D update with
    the 3-D conditional)."""
    return _update_T(model, state, data, rng, conditional=T_conditional)


def update_R(model, state, data, rng, log_correction=rotation_correction):
    """R_kf proposed from MF(A_kf) and accepted with min(1, exp(g(new) - g(old))), in four
    blocks (depth parity x frame parity); sites in index order within a block.
    ``log_correction(model, R, parents, rows, cols)`` is g; with the exact g the compiled
    backend runs :func:`.kernels.rotation_update` (the same draws)."""
    p = state.parents
    K1, F = state.T.shape[:2]
    if K1 == 1:
        return state, 0, 0
    depth = _tree.depths(p)
    A0 = rotation_data_terms(model, state, data)
    R = np.array(state.R)
    if backend.compiled() and log_correction is rotation_correction:
        h = model.hyper
        n_prop, n_acc = rotation_update(R, np.ascontiguousarray(A0), *backend.ints(p, depth),
                                        float(h.kappa_rho), float(h.kappa_nd),
                                        backend.generator(rng),
                                        *pair_series_args(h))
        return state.replace(R=R), int(n_prop), int(n_acc)
    n_prop = n_acc = 0
    for rows, cols in parity_blocks(depth, F):
        A = (rotation_prior_terms(model, R, p) + A0)[np.ix_(rows, cols)]
        prop = np.empty(A.shape)
        for a in range(rows.size):
            for b in range(cols.size):
                prop[a, b] = mf_draw(backend.generator(rng), np.ascontiguousarray(A[a, b]))
        n_prop += rows.size * cols.size
        g_old = log_correction(model, R, p, rows, cols)
        cand = np.array(R)
        cand[np.ix_(rows, cols)] = prop
        g_new = log_correction(model, cand, p, rows, cols)
        accept = np.log(rng.random(g_old.shape)) < g_new - g_old
        n_acc += int(accept.sum())
        block = R[np.ix_(rows, cols)]
        R[np.ix_(rows, cols)] = np.where(accept[..., None, None], prop, block)
    return state.replace(R=R), n_prop, n_acc


update_s_x = gamma_update("s_x", s_x_conditional, root=False)
update_s_yv = gamma_update("s_yv", s_yv_conditional, root=False)
update_s_T = gamma_update("s_T", s_T_conditional, root=True)
