"""Split-merge with a neighbour: a Jain-Neal split or merge that also re-partitions the
data of one adjacent node (docs/model.md section 6, extended to three nodes).

A split of node k alone must pass through a state in which the new boundary is where the
old node's data happened to be, even when the better four-node state also moves the
boundary with a neighbour: on the articulated arm a three-stick chain with shifted
boundaries ([10][13][9] markers) is such a trap, since splitting its middle stick costs
the new stick's Occam factor before the neighbour's boundary can move (docs/moves.md).
This move does both at once.

Pick data i != j (uniformly, or informed by the data: :mod:`bnptree.engine.pairs`).

- Same node k: choose a neighbour w of k (its parent unless that is the root, or one of
  its children) uniformly and an anchor l uniformly among w's data. Propose splitting k
  into k (holding i) and a new node b (holding j), with the split structures and child
  assignment of :class:`~bnptree.engine.moves.SplitMerge`, while the data of k and w other than
  i, j, l are re-partitioned among k, b and w by restricted scans.
- Different nodes u, v that could merge (siblings, or parent and child): choose a
  neighbour w of the merged node uniformly, l uniformly in w, and propose the merge with
  the data of u, v and w re-partitioned between the merged node and w.

The two are each other's reverse: both choose w among the neighbours of the merged node in
the merged tree (the same set), so that choice cancels, and the anchor's probability
1 / n_w enters with w's count in each state. Launches, scans and densities are those of
:mod:`bnptree.engine.restricted` with three anchors.
"""

from __future__ import annotations

import numpy as np

from ..registry import register
from ..restricted import (
    Restriction,
    free_data,
    group_children,
    merge_structure,
    pair_top,
    propose,
    split_structure,
)
from .splitmerge import SplitMergeBase

__all__ = ["NeighbourSplitMerge"]


def _neighbours(parents, top, group):
    """The non-root nodes adjacent to the merged node of ``group`` (whose upper node is
    ``top``): the parent of ``top`` unless it is the root, and the children of the group
    outside it, in label order."""
    up = [int(parents[top])] if parents[top] > 0 else []
    return sorted(up + group_children(parents, group).tolist())


@register("split-merge-neighbour")
class NeighbourSplitMerge(SplitMergeBase):
    """Split or merge a node while re-partitioning the data of one neighbour (see the
    module docstring; an extension of the paper's section 3.1.2 moves).

    Parameters
    ----------
    n_scans : int
        Intermediate restricted scans that build each launch state.
    n_proposals : int
        Proposals per step.
    pairs : {"uniform", "informed"} or pair chooser
        How the pair i, j is picked (:mod:`bnptree.engine.pairs`).

    The info reports ``split-merge-neighbour.split`` and ``.merge`` (proposals and
    acceptances) and ``.invalid`` for picks that cannot move (different nodes that cannot
    merge, or no neighbour).
    """

    def __repr__(self) -> str:
        return (f"NeighbourSplitMerge(n_scans={self.n_scans}, n_proposals={self.n_proposals}"
                f"{self._pairs_repr()})")

    parts = ("split", "merge", "invalid")
    min_data = 3

    def propose(self, state, model, data, rng):
        i, j = self.pairs.draw(data, state.indicators.size, rng)
        c, p = state.indicators, state.parents
        u, v = int(c[i]), int(c[j])
        top = u if u == v else pair_top(p, u, v)
        nbrs = [] if top is None else _neighbours(p, top, [u, v])
        if not nbrs:
            return None
        w = nbrs[int(rng.integers(len(nbrs)))]
        in_w = np.flatnonzero(c == w)
        l = int(in_w[rng.integers(in_w.size)])
        move = self._split if u == v else self._merge
        return ("split" if u == v else "merge", *move(state, model, data, rng, i, j, w, l),
                [u, v, w])

    @staticmethod
    def _log_anchor(state, w):
        """log P(anchor l | w) = -log n_w."""
        return -float(np.log(np.count_nonzero(state.indicators == w)))

    def _split(self, state, model, data, rng, i, j, w, l):
        k = int(state.indicators[i])
        anchors = np.array([i, j, l])
        S = free_data(state, anchors, [k, w])
        s, b, n_kids = split_structure(model, state, k, j, rng)
        log_choice = self.log_split_choice(n_kids)
        proposal, log_fwd = propose(model, s, data, Restriction((k, b, w), S, anchors), rng,
                                    self.n_scans)
        # reverse: merge k and b back, re-partitioning with w, from its own launch
        _, log_rev = propose(model, state, data, Restriction((k, w), S, anchors, (k, k, w)),
                             rng, self.n_scans, target=state)
        return proposal, (log_rev + self._log_anchor(proposal, w)
                          - log_fwd - log_choice - self._log_anchor(state, w))

    def _merge(self, state, model, data, rng, i, j, w, l):
        u, v = int(state.indicators[i]), int(state.indicators[j])
        anchors = np.array([i, j, l])
        S = free_data(state, anchors, [u, v, w])
        merged, n_kids = merge_structure(model, state, u, v)
        log_choice_rev = self.log_split_choice(n_kids)
        m, wm = u - int(v < u), w - int(v < w)
        proposal, log_fwd = propose(model, merged, data,
                                    Restriction((m, wm), S, anchors, (m, m, wm)), rng,
                                    self.n_scans)
        # reverse: the split of m into u (holding i) and v (holding j) with w, from its own
        # launch
        _, log_rev = propose(model, state, data, Restriction((u, v, w), S, anchors), rng,
                             self.n_scans, target=state)
        return proposal, (log_rev + log_choice_rev + self._log_anchor(proposal, wm)
                          - log_fwd - self._log_anchor(state, w))
