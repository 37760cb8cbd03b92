"""The restricted scan of split-merge and refit launches in one compiled call
(docs/model.md section 6): the free data among the group's nodes with the exact tree-prior
weights, then the parameter scan of the nodes. The generic
:func:`~bnptree.engine.restricted.restricted_scan` (the likelihood table, the allocation
kernel and :func:`.scan.param_scan`, called one after another) is its oracle: the same draws
in the same order, so the same values."""

from __future__ import annotations

import numpy as np
from numba import njit

from ...core import backend
from ...engine.allocation import allocate
from .hyper import rates
from .kernels import scan_nodes, woodbury_table
from .likelihood import observations
from .scan import scanned_copy
from .tempering import log_factor

__all__ = ["restricted_scan", "restricted_scan_kernel"]


def restricted_scan(model, state, data, nodes, free, order, rng, target=None):
    """:func:`~bnptree.engine.restricted.restricted_scan` for the 2-D stick model: returns
    ``(state, log q)``; with ``target``, the density of moving to the target's values."""
    X, M, Fi = observations(model, state, data)
    nodes = np.asarray(nodes, dtype=np.int64)
    free = np.asarray(free, dtype=np.int64)
    allocating = nodes.size > 1 and free.size > 0
    c = np.array(state.indicators, dtype=np.int64)
    # a tempered model's likelihood factor (docs/model.md section 8), as the table adds it
    shift = (log_factor(model.hyper, Fi[free][:, None], state.s_x[nodes][None, :], 2)
             if allocating and model.hyper.likelihood_power != 1.0 else np.zeros((0, 0)))
    state = scanned_copy(state)
    h, r = model.hyper, rates(model.hyper, state)
    t = state if target is None else target
    logq = restricted_scan_kernel(
        backend.frozen(X), backend.frozen(M), backend.frozen(Fi),
        *backend.ints(state.parents), c, state.theta, state.T, state.s_x, state.s_yh,
        state.s_yv, state.s_T, state.y, nodes, free, *backend.ints(order),
        np.ascontiguousarray(shift, dtype=float), h.kappa_rho, h.kappa_nd, h.a_sx, h.a_syh, h.a_syv,
        h.a_sT, h.a_0T, r.s_x, r.s_yh, r.s_yv, r.s_T, r.root_T, backend.generator(rng),
        target is not None,
        *backend.ints(t.indicators),
        *backend.fields(t, ("theta", "T", "s_x", "s_yh", "s_yv", "s_T")))
    return state.replace(indicators=c), float(logq)


@njit(cache=True)
def restricted_scan_kernel(X, M, Fi, parents, c, theta, T, s_x, s_yh, s_yv, s_T, y, nodes,
                           free, order, shift, kappa_rho, kappa_nd, a_sx, a_syh, a_syv,
                           a_sT, a_0T, b_sx, b_syh, b_syv, b_sT, b_0T, rng, has_target,
                           t_c, t_theta, t_T, t_s_x, t_s_yh, t_s_yv, t_s_T):
    """The free data among ``nodes`` (two or more of them), then the parameter scan of
    ``order``; changes ``c`` and the state arrays in place and returns log q."""
    logq = 0.0
    if nodes.size > 1 and free.size > 0:
        lik = woodbury_table(X[free], M[free], Fi[free], s_x[nodes], s_yh[nodes],
                             s_yv[nodes], T[nodes], theta[nodes])
        if shift.size:
            lik = lik + shift
        counts = np.zeros(parents.size, dtype=np.int64)
        for i in range(c.size):
            counts[c[i]] += 1
        logq = allocate(lik, free, c, nodes, parents, counts, rng, has_target, t_c)
    return logq + scan_nodes(X, M, Fi, parents, c, theta, T, s_x, s_yh, s_yv, s_T, y, order,
                             kappa_rho, kappa_nd, a_sx, a_syh, a_syv, a_sT, a_0T, b_sx,
                             b_syh, b_syv, b_sT, b_0T, rng, has_target, t_theta, t_T, t_s_x,
                             t_s_yh, t_s_yv, t_s_T)
