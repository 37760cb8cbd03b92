"""Every compiled kernel of the stick model called once, on a toy problem, with the argument
types of a real run: it compiles them (or loads them from numba's on-disk cache) up front,
so that the sampler's worker processes inherit them instead of each compiling."""

from __future__ import annotations

import numpy as np

from ...core.prior import TreePrior
from ...engine.moves import indicator_loop
from ...engine.restricted import Restriction, restricted_scan
from . import fits, scan, updates

__all__ = ["warm_up"]


def warm_up(model) -> None:
    """Call each kernel once (scratch Generator; nothing the caller holds is touched)."""
    rng = np.random.default_rng(0)
    tree = (np.array([-1, 0, 1, 1]), np.array([1, 1, 2, 2, 3, 3]))
    # unit scales and the anchor at the origin: a vague scale or anchor prior's draws
    # would make a toy problem with no numerical room (the kernels' types are the same)
    state, data = model.sample_prior(6, 4, rng, tree=tree, scales=(1.0, 1.0),
                                     anchor=np.zeros(2))
    if model.missing == "impute":
        state = state.replace(x_missing=np.zeros(data.positions.shape))
    nodes = np.array([1, 2, 3])
    model.log_lik_table(state, data)  # Woodbury, all pairs
    model.log_lik_own(state, data)  # Woodbury, paired
    model.log_joint(state, data)  # the base and data terms, the tree prior
    model.sample_base(state, np.array([0, 1]), rng)  # theta chains, von Mises
    drawn, _ = scan.param_scan(model, state, data, nodes, None, rng)
    scan.param_scan(model, state, data, nodes, None, rng, target=drawn)
    fits.align_rotations(model, state, data, nodes)
    fits.fit_nodes(model, state, data, nodes)  # the rigid fit
    rx = Restriction(nodes=(2, 3), free=np.array([3, 5]), anchors=np.array([2, 4]))
    restricted_scan(model, state, data, rx, rng)  # the allocation kernel
    updates.update_theta(model, state, data, rng)  # the rotations kernel
    TreePrior(1.0).reduced_weights(state.parents, np.bincount(state.indicators, minlength=4))
    indicator_loop.warm_up()  # the indicator sweep's datum loop
