"""The 3-D model's restricted scans in one compiled call (as
:mod:`bnptree.models.stick2d.restricted_scan`, without a launch refinement): the free data
among the group's nodes, then the parameter scan; the engine's generic steps are the oracle,
with the same draws."""

from __future__ import annotations

from numba import njit

from ...core.rng_handle import as_generator
from ..stick2d.restricted_scan import FusedLayout, allocate_free
from .kernels import woodbury_rows
from .likelihood import observations
from .scan import SCANNED
from .scan_kernels import scan_nodes

__all__ = ["LAYOUT", "launch_scans_kernel"]


@njit(cache=True)
def launch_scans_kernel(X, M, Fi, parents, c, R, T, s_x, s_yh, s_yv, s_T, y, nodes, free,
                        order, c0, kappa_rho, kappa_nd, a_sx, a_syh, a_syv, a_sT, a_0T, b_sx,
                        b_syh, b_syv, b_sT, b_0T, rng, n_scans, has_target, t_c, t_R, t_T,
                        t_s_x, t_s_yh, t_s_yv, t_s_T):
    """``n_scans`` restricted scans (the free data among ``nodes``, then the parameter scan
    of ``order``); changes ``c`` and the state arrays in place and returns the last scan's
    log q (one kernel for the final and the launch scans, so that they compile once)."""
    rng = as_generator(rng)
    logq = 0.0
    for _ in range(n_scans):
        logq = 0.0  # the free data among the nodes, then the parameter scan of order
        if nodes.size > 1 and free.size > 0:
            lik = woodbury_rows(X, M, Fi, free, s_x, s_yh, s_yv, T, R, nodes)
            logq = allocate_free(lik, Fi, s_x, c0, free, c, nodes, parents, rng, has_target,
                                 t_c)
        logq = logq + scan_nodes(X, M, Fi, parents, c, R, T, s_x, s_yh, s_yv, s_T, y,
                                 order, kappa_rho, kappa_nd, a_sx, a_syh, a_syv, a_sT, a_0T,
                                 b_sx, b_syh, b_syv, b_sT, b_0T, rng, has_target, t_R, t_T,
                                 t_s_x, t_s_yh, t_s_yv, t_s_T)
    return logq


LAYOUT = FusedLayout(launch_scans_kernel, (), observations, SCANNED, "R", 3)
