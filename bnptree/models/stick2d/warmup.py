"""Every compiled kernel of the stick model called once, on a toy problem, with the argument
types of a real run: it compiles them (or loads them from numba's on-disk cache) up front,
so that the sampler's worker processes inherit them instead of each compiling; in shares,
so that processes can compile them side by side."""

from __future__ import annotations

import numpy as np

from ...core import backend
from ...core.prior import TreePrior
from ...engine.moves import indicator_loop
from ...engine.restricted import Restriction, propose, restricted_scan
from . import conditionals, fits, updates
from .moves import LengthPrecisions

__all__ = ["warm_up"]


def fixed_tree(model, state, data, rng) -> None:
    """The compiled fixed-tree updates of y, T, s_x, s_yv, s_T and log s_yh
    (:mod:`.update_kernels`)."""
    updates.update_y(model, state, data, rng)
    updates.update_T(model, state, data, rng)
    conditionals.T_conditional(model, state, data, np.array([1]))  # (the sub-tree moves')
    updates.update_s_x(model, state, data, rng)
    updates.update_s_yv(model, state, data, rng)
    updates.update_s_T(model, state, data, rng)
    LengthPrecisions().step(state, model, data, rng)


def warm_up(model, part: int = 0, parts: int = 1) -> None:
    """Call each kernel once (scratch Generator; nothing the caller holds is touched), or
    the kernels of share ``part`` of ``parts`` (:func:`~bnptree.core.backend.run_share`;
    the costs are the seconds each step took to compile on a 2-core machine)."""
    rng = np.random.default_rng(0)
    tree = (np.array([-1, 0, 1, 1]), np.array([1, 1, 2, 2, 3, 3]))
    # unit scales and the anchor at the origin: a vague scale or anchor prior's draws
    # would make a toy problem with no numerical room (the kernels' types are the same);
    # drawn by the numpy code, so that a share compiles only its own kernels
    with backend.use("numpy"):
        state, data = model.sample_prior(6, 4, rng, tree=tree, scales=(1.0, 1.0),
                                         anchor=np.zeros(2))
    if model.missing == "impute":
        state = state.replace(x_missing=np.zeros(data.positions.shape))
    nodes = np.array([1, 2, 3])
    rx = Restriction(nodes=(2, 3), free=np.array([3, 5]), anchors=np.array([2, 4]))

    def scans():  # the restricted scans in one kernel (allocation, parameter scan,
        # alignment), then the whole proposal's kernel, which calls it
        restricted_scan(model, state, data, rx, rng)
        propose(model, state, data, rx, rng, 1)

    backend.run_share([
        (0.5, lambda: model.log_lik_table(state, data)),  # Woodbury, all pairs
        (0.2, lambda: model.log_lik_own(state, data)),  # Woodbury, paired
        (0.3, lambda: model.log_lik_blocks(  # Woodbury, the indicator sweep's blocks
            state, data, model.sample_base(state, np.array([0, 1, 0, 1]), rng),
            np.arange(6), np.array([0, 3, 6]))),
        (1.3, lambda: model.log_joint(state, data)),  # base and data terms, tree prior
        (0.9, lambda: model.sample_base(state, np.array([0, 1]), rng)),  # theta chains
        (18.1, scans),
        (1.1, lambda: fits.fit_nodes(model, state, data, nodes)),  # the rigid fit
        (1.7, lambda: updates.update_theta(model, state, data, rng)),  # rotations kernel
        (1.9, lambda: fixed_tree(model, state, data, rng)),
        (0.3, lambda: TreePrior(1.0).reduced_weights(
            state.parents, np.bincount(state.indicators, minlength=4))),
        (1.1, indicator_loop.warm_up),  # the indicator sweep's datum loop
    ], part, parts)
