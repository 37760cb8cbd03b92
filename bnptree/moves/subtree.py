"""Sub-tree moves: Metropolis-Hastings re-attachment of a subtree (MODEL.md section 7)."""

from __future__ import annotations

import numpy as np

from .. import tree as _tree
from .base import Move, MoveInfo, register

__all__ = ["SubtreeMove"]


@register("subtree")
class SubtreeMove(Move):
    """Move the subtree under a node to a new parent (paper section 3.1.3).

    A non-root node r is chosen with probability proportional to its number of data; the new
    parent is uniform over the root and the nodes outside r's subtree, other than r's current
    parent. The model's ``propose_attachment`` redraws the parameters that tie r to its
    parent (for the stick model, T_r from its Gaussian full conditional under the proposed
    parent) and returns both proposal densities. The acceptance ratio is the exact joint
    ratio times the ratio of those densities; the choice probabilities cancel.

    For a model with a ``flip_node`` involution (the stick model: a stick turned end for
    end), the re-attachment also flips r with probability ``flip_probability``; the flip is
    its own inverse, so the reverse move flips back with the same probability. A stick
    that hangs from the root with its joint at the wrong end can then re-attach where its
    true joint is.

    Parameters
    ----------
    n_proposals : int
        Proposals per step.
    flip_probability : float
        Probability of also flipping r (ignored for models without ``flip_node``).
    """

    name = "subtree"

    def __init__(self, n_proposals: int = 1, flip_probability: float = 0.5):
        if not isinstance(n_proposals, int | np.integer) or n_proposals < 1:
            raise ValueError(f"n_proposals must be a positive integer, got {n_proposals!r}")
        if not 0.0 <= flip_probability <= 1.0:
            raise ValueError(f"flip_probability must be in [0, 1], got {flip_probability!r}")
        self.n_proposals = int(n_proposals)
        self.flip_probability = float(flip_probability)

    def step(self, state, model, data, rng):
        n_prop = n_acc = 0
        lp = None
        for _ in range(self.n_proposals):
            K = state.parents.size - 1
            if K < 2:
                break
            counts = _tree.node_counts(state.indicators, K + 1)
            r = int(rng.choice(np.arange(1, K + 1), p=counts[1:] / counts[1:].sum()))
            outside = ~_tree.in_subtree(state.parents, r)
            outside[state.parents[r]] = False
            candidates = np.flatnonzero(outside)
            if candidates.size == 0:
                continue
            q = int(rng.choice(candidates))
            if hasattr(model, "flip_node") and rng.random() < self.flip_probability:
                out = model.propose_attachment(state, data, r, q, rng, flip=True)
            else:
                out = model.propose_attachment(state, data, r, q, rng)
            proposal, log_fwd, log_rev = out
            if lp is None:
                lp = model.log_joint(state, data)
            lp_new = model.log_joint(proposal, data)
            n_prop += 1
            if np.log(rng.random()) < lp_new - lp + log_rev - log_fwd:
                state, lp = proposal, lp_new
                n_acc += 1
        return state, MoveInfo.single(self.name, n_prop, n_acc)

    def __repr__(self) -> str:
        return (f"SubtreeMove(n_proposals={self.n_proposals}, "
                f"flip_probability={self.flip_probability})")
