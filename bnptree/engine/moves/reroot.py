"""Re-rooting: hang the same stick figure from another joint.

A figure may hang from a joint that is not where the data say its root is: two branches
from the middle joint of an arm whose base turns about a fixed pivot have the same sticks
and joints as the chain hung from the pivot (``bnptree.core.tree.joint_form``), and no
single move turns one into the other. This move re-roots along a chain of sticks:
deterministically, with the anchor carried along, so it needs no proposal density for the
continuous parameters.
"""

from __future__ import annotations

import math

import numpy as np

from ..protocols import MovableAnchor, implements
from ..registry import register
from .reversal import PathFlipMove, reverse_chain

__all__ = ["ReRoot", "reroot", "single_child_chain"]


def single_child_chain(parents, start: int) -> list[int]:
    """``start`` and its descendants through only children: start, its child when it has
    exactly one, that child's when it has exactly one, ..., ending at the first node with
    none or several (inclusive)."""
    chain = [int(start)]
    while True:
        kids = np.flatnonzero(parents == chain[-1])
        if kids.size != 1:
            return chain
        chain.append(int(kids[0]))


def reroot(model, state, path, carry: bool):
    """The move's deterministic map: the path p_1 -> ... -> p_k (p_1 a root child, each
    p_j before p_k with p_{j+1} as its only child) re-hung from the root in reverse order
    with every stick turned end for end (:func:`.reversal.reverse_chain`), the root's
    other children moved under p_1 (whose end is now the old anchor) and p_k's other
    children moved to the root (the new anchor is p_k's old end). An involution."""
    p = state.parents
    first, last = int(path[0]), int(path[-1])
    others = [int(u) for u in np.flatnonzero(p == 0) if u != first]
    below = [int(u) for u in np.flatnonzero(p == last) if u not in path]
    out = reverse_chain(model, state, path, carry)
    parents = np.array(out.parents)
    parents[np.asarray(others, dtype=np.int64)] = first
    parents[np.asarray(below, dtype=np.int64)] = 0
    return out.replace(parents=parents)


def _log_choice(parents, path) -> float:
    """log of the probability of choosing ``path``: a root child uniformly, then its length
    uniformly along that child's single-child chain."""
    n_roots = int(np.sum(parents == 0))
    n_lengths = len(single_child_chain(parents, int(path[0])))
    return -math.log(n_roots) - math.log(n_lengths)


@register("reroot")
class ReRoot(PathFlipMove):
    """Metropolis-Hastings re-rooting of the stick figure (docs/model.md section 7).

    Choose a root child p_1 uniformly and a length k uniformly along its single-child
    chain (:func:`single_child_chain`); :func:`reroot` hangs the figure from the far end of
    p_k: the path reversed and turned end for end (``flip_node``), the root's other
    children under p_1, p_k's other children under the root, and a learned anchor
    (:class:`~bnptree.engine.protocols.MovableAnchor`) carried to the new root child's
    joint. The map is an involution with unit Jacobian; the reverse move chooses the
    reversed path, so the acceptance ratio is the joint ratio times the ratio of the two
    choices' probabilities (:class:`~.reversal.PathFlipMove`). Models that are not
    Flippable are left unchanged.

    Parameters
    ----------
    n_proposals : int
        Proposals per step.
    """

    def choose(self, state, model, rng):
        roots = np.flatnonzero(state.parents == 0)
        chain = single_child_chain(state.parents, int(rng.choice(roots)))
        carry = implements(model, MovableAnchor) and model.learns_anchor
        return chain[: int(rng.integers(len(chain))) + 1], carry

    def reverse(self, model, state, path, carry: bool):
        """The move's deterministic map (:func:`reroot`)."""
        return reroot(model, state, path, carry)

    def log_choice_ratio(self, state, proposal, path) -> float:
        return _log_choice(proposal.parents, path[::-1]) - _log_choice(state.parents, path)
