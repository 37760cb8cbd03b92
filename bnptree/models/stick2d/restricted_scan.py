"""The restricted scans of split-merge and refit launches in one compiled call
(docs/model.md section 6): the free data among the group's nodes with the exact tree-prior
weights, then the parameter scan of the nodes; and a launch's scans, each after the first
preceded by the launch refinement (:func:`.fits.align_rotations`). The generic
:func:`~bnptree.engine.restricted.generic_restricted_scan` and
:func:`~bnptree.engine.restricted.generic_launch_scans` (the likelihood table, the
allocation kernel, :func:`.scan.param_scan` and the refinement, called one after another)
are their oracles: the same draws in the same order."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from ...core import backend
from ...core.rng_handle import as_generator
from ...engine.allocation import allocate
from .conditioning import positive_definite
from .fits import ALIGN_GRID
from .hyper import rates
from .kernels import align_nodes, scan_nodes, woodbury_rows
from .likelihood import observations
from .scan import SCANNED, scanned_copy

__all__ = ["LAYOUT", "FusedLayout", "allocate_free", "kernel_arguments", "launch_scans_kernel",
           "proposal_kernel", "run_proposal", "run_scans"]


class FusedLayout(NamedTuple):
    """How a stick model's fused kernels are called: the launch-scans kernel, its arguments
    after the scan count (the 2-D alignment grid), the model's ``observations``, the fields
    a scan changes, the rotation field and D; and the whole proposal's kernel, if the model
    has one (:func:`proposal_kernel`'s arguments)."""

    kernel: Any
    extra: tuple
    observe: Any
    fields: tuple
    rotation: str
    n_dims: int
    proposal: Any = None


def kernel_arguments(layout: FusedLayout, model, state, data, nodes, free, order):
    """The fused kernel's leading arguments, on a working copy of the scanned fields and of
    the indicators: ``(state, c, arguments)``."""
    c = np.array(state.indicators, dtype=np.int64)
    state = scanned_copy(state, layout.fields)
    return state, c, _arguments(layout, model, state, data, nodes, free, order, c, state)


def _arguments(layout, model, state, data, nodes, free, order, c, arrays):
    """The fused kernels' leading arguments: the data, ``state``'s tree and rates, the
    indicators ``c`` and the scanned fields of ``arrays`` (a state, or a dictionary of the
    fields stacked over launches), the nodes and the hyperparameters."""
    X, M, Fi = layout.observe(model, state, data)
    h, r = model.hyper, rates(model.hyper, state)
    # a tempered model's likelihood factor (docs/model.md section 8): (c0 F_i) log s_x
    c0 = -(1.0 - h.likelihood_power) * 0.5 * layout.n_dims
    get = arrays.__getitem__ if isinstance(arrays, dict) else arrays.__getattribute__
    return (backend.frozen(X), backend.frozen(M), backend.frozen(Fi),
            *backend.ints(state.parents), c, get(layout.rotation), get("T"), get("s_x"),
            get("s_yh"), get("s_yv"), get("s_T"), get("y"),
            *backend.ints(nodes, free, order), c0, h.kappa_rho, h.kappa_nd, h.a_sx, h.a_syh,
            h.a_syv, h.a_sT, h.a_0T, r.s_x, r.s_yh, r.s_yv, r.s_T, r.root_T)


def run_scans(layout: FusedLayout, model, state, data, nodes, free, order, rng,
              n_scans: int, target=None):
    """``n_scans`` restricted scans in one call of ``layout.kernel`` (one for a final scan,
    or with ``target`` its density): ``(state, log q of the last scan)``."""
    state, c, args = kernel_arguments(layout, model, state, data, nodes, free, order)
    t = state if target is None else target  # (without a target, passed but not read)
    with positive_definite(state):
        logq = layout.kernel(
            *args, backend.generator(rng), int(n_scans), *layout.extra, target is not None,
            *backend.ints(t.indicators),
            *backend.fields(t, (layout.rotation, "T", "s_x", "s_yh", "s_yv", "s_T")))
    return state.replace(indicators=c), float(logq)


def run_proposal(layout: FusedLayout, model, starts, data, nodes, free, order, rng,
                 n_scans: int, target=None):
    """A whole restricted proposal from the launch starts ``starts`` in one call of
    ``layout.proposal`` (:class:`~bnptree.engine.protocols.FusedProposal`): ``(proposal or
    target, log q per launch)``."""
    first = starts[0]
    stacked = {f: np.array([getattr(s, f) for s in starts], dtype=float)
               for f in layout.fields}
    c = np.array([s.indicators for s in starts], dtype=np.int64)
    t = first if target is None else target  # (without a target, passed but not read)
    with positive_definite(first):
        w, logq = layout.proposal(
            *_arguments(layout, model, first, data, nodes, free, order, c, stacked),
            backend.generator(rng), int(n_scans), *layout.extra, target is not None,
            *backend.ints(t.indicators),
            *backend.fields(t, (layout.rotation, "T", "s_x", "s_yh", "s_yv", "s_T")))
    if target is None:
        target = starts[w].replace(indicators=c[w],
                                   **{f: stacked[f][w] for f in layout.fields})
    return target, logq


@njit(cache=True)
def allocate_free(lik, Fi, s_x, c0, free, c, nodes, parents, rng, has_target, t_c):
    """The free data's allocation among ``nodes`` (:func:`~bnptree.engine.allocation.allocate`)
    from their likelihood rows ``lik``, with a tempered model's factor ``(c0 F_i) log s_x``
    added (``c0`` = 0 untempered); changes ``lik`` and ``c`` in place, returns log q."""
    rng = as_generator(rng)
    if c0 != 0.0:
        for j in range(free.size):
            for m in range(nodes.size):
                lik[j, m] += (c0 * Fi[free[j]]) * math.log(s_x[nodes[m]])
    counts = np.zeros(parents.size, dtype=np.int64)
    for i in range(c.size):
        counts[c[i]] += 1
    return allocate(lik, free, c, nodes, parents, counts, rng, has_target, t_c)


@njit(cache=True)
def launch_scans_kernel(X, M, Fi, parents, c, theta, T, s_x, s_yh, s_yv, s_T, y, nodes,
                        free, order, c0, kappa_rho, kappa_nd, a_sx, a_syh, a_syv, a_sT, a_0T,
                        b_sx, b_syh, b_syv, b_sT, b_0T, rng, n_scans, grid, has_target, t_c,
                        t_theta, t_T, t_s_x, t_s_yh, t_s_yv, t_s_T):
    """``n_scans`` restricted scans (the free data among ``nodes``, two or more of them,
    then the parameter scan of ``order``), each after the first preceded by
    :func:`.kernels.align_nodes` over ``grid``; changes ``c`` and the state arrays in place
    and returns the last scan's log q. ``c0``: a tempered model's likelihood factor per
    observation and log s_x (0 untempered). One kernel for the final scan and the launch
    scans, so that they compile once."""
    rng = as_generator(rng)
    logq = 0.0
    for n in range(n_scans):
        if n > 0:
            align_nodes(X, M, Fi, parents, c, theta, T, s_x, s_yh, s_yv, s_T, y, order,
                        kappa_rho, kappa_nd, grid)
        logq = 0.0  # the free data among the nodes, then the parameter scan of order
        if nodes.size > 1 and free.size > 0:
            lik = woodbury_rows(X, M, Fi, free, s_x, s_yh, s_yv, T, theta, nodes)
            logq = allocate_free(lik, Fi, s_x, c0, free, c, nodes, parents, rng, has_target,
                                 t_c)
        logq = logq + scan_nodes(X, M, Fi, parents, c, theta, T, s_x, s_yh, s_yv, s_T, y,
                                 order, kappa_rho, kappa_nd, a_sx, a_syh, a_syv, a_sT, a_0T,
                                 b_sx, b_syh, b_syv, b_sT, b_0T, rng, has_target, t_theta, t_T,
                                 t_s_x, t_s_yh, t_s_yv, t_s_T)
    return logq


@njit(cache=True)
def proposal_kernel(X, M, Fi, parents, c, theta, T, s_x, s_yh, s_yv, s_T, y, nodes, free,
                    order, c0, kappa_rho, kappa_nd, a_sx, a_syh, a_syv, a_sT, a_0T, b_sx,
                    b_syh, b_syv, b_sT, b_0T, rng, n_scans, grid, has_target, t_c, t_theta,
                    t_T, t_s_x, t_s_yh, t_s_yv, t_s_T):
    """A restricted proposal (:func:`~bnptree.engine.restricted.propose`) from launch starts
    stacked on the first axis of ``c`` and the scanned arrays: each launch's ``n_scans``
    scans (:func:`launch_scans_kernel`); without ``has_target``, a launch w drawn uniformly
    and the final scan from it (launch w's arrays become the proposal); then each other
    launch's density of reaching the proposal, or the ``t_*`` target. Changes the stacked
    arrays in place; returns ``(w, log q per launch)`` (w = -1 with a target). The scans
    get ``rng`` as it came and run-time values, not literals, for their scan count and
    flag: the launch kernel's own compiled signature, not a new one for each literal."""
    V = c.shape[0]
    one = n_scans - n_scans + 1
    no, yes = has_target != has_target, has_target == has_target
    for v in range(V):
        launch_scans_kernel(X, M, Fi, parents, c[v], theta[v], T[v], s_x[v], s_yh[v],
                            s_yv[v], s_T[v], y[v], nodes, free, order, c0, kappa_rho,
                            kappa_nd, a_sx, a_syh, a_syv, a_sT, a_0T, b_sx, b_syh, b_syv,
                            b_sT, b_0T, rng, n_scans, grid, no, t_c, t_theta, t_T, t_s_x,
                            t_s_yh, t_s_yv, t_s_T)
    logq = np.empty(V)
    w = -1
    if not has_target:
        w = as_generator(rng).integers(0, V)
        logq[w] = launch_scans_kernel(
            X, M, Fi, parents, c[w], theta[w], T[w], s_x[w], s_yh[w], s_yv[w], s_T[w], y[w],
            nodes, free, order, c0, kappa_rho, kappa_nd, a_sx, a_syh, a_syv, a_sT, a_0T, b_sx,
            b_syh, b_syv, b_sT, b_0T, rng, one, grid, no, t_c, t_theta, t_T, t_s_x, t_s_yh,
            t_s_yv, t_s_T)
        t_c, t_theta, t_T, t_s_x = c[w], theta[w], T[w], s_x[w]
        t_s_yh, t_s_yv, t_s_T = s_yh[w], s_yv[w], s_T[w]
    for v in range(V):
        if v != w:
            logq[v] = launch_scans_kernel(
                X, M, Fi, parents, c[v], theta[v], T[v], s_x[v], s_yh[v], s_yv[v], s_T[v],
                y[v], nodes, free, order, c0, kappa_rho, kappa_nd, a_sx, a_syh, a_syv, a_sT,
                a_0T, b_sx, b_syh, b_syv, b_sT, b_0T, rng, one, grid, yes, t_c, t_theta, t_T,
                t_s_x, t_s_yh, t_s_yv, t_s_T)
    return w, logq


LAYOUT = FusedLayout(launch_scans_kernel, (ALIGN_GRID,), observations, SCANNED, "theta", 2,
                     proposal_kernel)
