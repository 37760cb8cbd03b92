"""Split-merge moves: Jain & Neal (2007) non-conjugate split-merge on the tree (docs/model.md
section 6).

Pick data i != j (uniformly, or informed by the data: :mod:`bnptree.engine.pairs`). If they
share node k, propose splitting k into a (holding i, keeping k's label) and b (holding j):
siblings under k's parent, or a chain (a above b, or b above a), each of k's child subtrees
going to a or b with probability 1/2. If they are in different nodes that are siblings or
parent and child, propose merging them into one node that takes both nodes' children, or
(with probability ``shift_probability``) re-partitioning their data between them; other
pairs are rejected at once (counted under ``.merge_invalid``).

Launch states, restricted scans and proposal densities are those of
:mod:`bnptree.engine.restricted`. The acceptance ratio is the exact joint times the ratio of
those densities and of the discrete choices (split type 1/3, child assignment 1/2 per
child, merge rather than shift).

Two refinements keep the reverse densities of real data reasonable (docs/moves.md): the
angle proposal integrates the joint translation out (they are strongly correlated), and the
proposal mixes the scans from every launch variant the model offers (the stick model's
sticks in both orientations).
"""

from __future__ import annotations

import numpy as np

from ...core import tree as _tree
from ...core.checks import check_int
from ..move import Move, MoveInfo, metropolis_accept
from ..pairs import UniformPairs, pair_choice
from ..registry import register
from ..restricted import (
    LOG_SPLIT_TYPE,
    Restriction,
    free_data,
    log_child_assignment,
    merge_structure,
    pair_top,
    propose,
    require_split_merge,
    split_structure,
)

__all__ = ["SplitMerge", "SplitMergeBase"]


class SplitMergeBase(Move):
    """What both split-merge moves share: their options, the probability of a split's
    structure (:meth:`log_split_choice`), and the step (a template): each proposal comes from
    :meth:`propose` and is accepted on the joint with datum latents integrated out; after an
    acceptance the latents of the data whose node changed are redrawn from their
    conditionals.

    Subclasses set ``parts`` (the names their counts are reported under, the last one for
    picks that cannot move) and ``min_data``."""

    parts: tuple[str, ...] = ()
    min_data = 2

    def __init__(self, n_scans: int = 3, n_proposals: int = 1, pairs="uniform"):
        self.n_scans = check_int("n_scans", n_scans, 0)
        self.n_proposals = check_int("n_proposals", n_proposals)
        self.pairs = pair_choice(pairs)

    def _pairs_repr(self) -> str:
        """``, pairs=...`` for a repr, empty for the default uniform pairs."""
        return "" if isinstance(self.pairs, UniformPairs) else f", pairs={self.pairs!r}"

    def propose(self, state, model, data, rng):
        """One proposal: ``(part, proposal, log proposal ratio, nodes whose data moved)``,
        or None for a pick that cannot move."""
        raise NotImplementedError

    def step(self, state, model, data, rng):
        counts = {part: [0, 0] for part in self.parts}
        if state.indicators.size < self.min_data:
            return state, MoveInfo()
        require_split_merge(model, self.name)
        target = model.log_joint_marginal
        lp = None
        for _ in range(self.n_proposals):
            out = self.propose(state, model, data, rng)
            if out is None:
                counts[self.parts[-1]][0] += 1
                continue
            kind, new, log_ratio, nodes = out
            if lp is None:
                lp = target(state, data)
            counts[kind][0] += 1
            lp_new = target(new, data)
            if metropolis_accept(lp_new - lp + log_ratio, rng):
                moved = np.flatnonzero(_tree.in_group(state.indicators, nodes))
                state, lp = model.sample_latents(new, data, moved, rng), lp_new
                counts[kind][1] += 1
        return state, MoveInfo.of(self.name, counts)

    def log_split_choice(self, n_children: int) -> float:
        """log P(a split's structure): one of three types, and each of the splitting node's
        ``n_children`` children to either side."""
        return LOG_SPLIT_TYPE + log_child_assignment(n_children)


@register("split-merge")
class SplitMerge(SplitMergeBase):
    """Jain-Neal split-merge proposals on the tree (paper section 3.1.2; docs/model.md section 6).

    Parameters
    ----------
    n_scans : int
        Intermediate restricted scans that build each launch state.
    n_proposals : int
        Proposals per step.
    pairs : {"uniform", "informed"} or pair chooser
        How the pair i, j is picked (:mod:`bnptree.engine.pairs`; any choice that depends
        on the data alone keeps the move exact): uniformly, or informed by how unlike the
        two data move.
    shift_probability : float
        When i and j are in two nodes that could merge, the probability of proposing
        instead to re-partition the two nodes' data between them (same tree, a launch and
        final scan exactly as for a split, reversed by the same move) rather than a merge.
        It moves a boundary between two sticks in one step, where a merge then a split
        would have to pass through a much worse state.

    The info reports ``split-merge.split`` and ``split-merge.merge`` (proposals and
    acceptances) separately, and ``split-merge.merge_invalid`` for pairs that cannot merge.
    """

    def __init__(self, n_scans: int = 3, n_proposals: int = 1, shift_probability: float = 0.5,
                 pairs="uniform"):
        super().__init__(n_scans, n_proposals, pairs)
        if not 0.0 <= shift_probability < 1.0:
            raise ValueError(f"shift_probability must be in [0, 1), got {shift_probability!r}")
        self.shift_probability = float(shift_probability)
        self._log_merge = float(np.log1p(-self.shift_probability))

    def __repr__(self) -> str:
        return (f"SplitMerge(n_scans={self.n_scans}, n_proposals={self.n_proposals}, "
                f"shift_probability={self.shift_probability}{self._pairs_repr()})")

    parts = ("split", "merge", "shift", "merge_invalid")

    def propose(self, state, model, data, rng):
        i, j = self.pairs.draw(data, state.indicators.size, rng)
        u, v = int(state.indicators[i]), int(state.indicators[j])
        if u == v:
            return ("split", *self._split(state, model, data, rng, i, j), [u])
        if pair_top(state.parents, u, v) is None:
            return None
        if rng.random() < self.shift_probability:
            return ("shift", *self._shift(state, model, data, rng, i, j), [u, v])
        return ("merge", *self._merge(state, model, data, rng, i, j), [u, v])

    # -- split ----------------------------------------------------------------------------
    def _split(self, state, model, data, rng, i, j):
        k = int(state.indicators[i])
        anchors = np.array([i, j])
        S = free_data(state, anchors, [k])
        s, b, n_kids = split_structure(model, state, k, j, rng)
        log_choice = self.log_split_choice(n_kids)
        proposal, log_fwd = propose(model, s, data, Restriction((k, b), S, anchors), rng,
                                    self.n_scans)
        # reverse: the merge of a and b back into k, from its own launch
        _, log_rev = propose(model, state, data, Restriction((k,), S, anchors), rng,
                             self.n_scans, target=state)
        return proposal, log_rev + self._log_merge - log_fwd - log_choice

    # -- shift ----------------------------------------------------------------------------
    def _shift(self, state, model, data, rng, i, j):
        """Re-partition the data of c_i and c_j between them, tree unchanged: a launch and
        final scan from the data, reversed by the same move from its own launch."""
        u, v = int(state.indicators[i]), int(state.indicators[j])
        anchors = np.array([i, j])
        rx = Restriction((u, v), free_data(state, anchors, [u, v]), anchors)
        proposal, log_fwd = propose(model, state, data, rx, rng, self.n_scans)
        _, log_rev = propose(model, state, data, rx, rng, self.n_scans, target=state)
        return proposal, log_rev - log_fwd

    # -- merge ----------------------------------------------------------------------------
    def _merge(self, state, model, data, rng, i, j):
        u, v = int(state.indicators[i]), int(state.indicators[j])
        anchors = np.array([i, j])
        S = free_data(state, anchors, [u, v])
        merged, n_kids = merge_structure(model, state, u, v)
        log_choice_rev = self.log_split_choice(n_kids)
        m = u - int(v < u)
        proposal, log_fwd = propose(model, merged, data, Restriction((m,), S, anchors), rng,
                                    self.n_scans)
        # reverse: the split of m into u (holding i) and v (holding j), from its own launch
        _, log_rev = propose(model, state, data, Restriction((u, v), S, anchors), rng,
                             self.n_scans, target=state)
        return proposal, log_rev + log_choice_rev - log_fwd - self._log_merge
