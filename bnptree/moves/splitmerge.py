"""Split-merge moves: Jain & Neal (2007) non-conjugate split-merge on the tree (MODEL.md 6).

Pick data i != j. If they share node k, propose splitting k into a (holding i, keeping k's
label) and b (holding j): siblings under k's parent, or a chain (a above b, or b above a),
each of k's child subtrees going to a or b with probability 1/2. If they are in different
nodes that are siblings or parent and child, propose merging them into one node that takes
both nodes' children, or (with probability ``shift_probability``) re-partitioning their data
between them; other pairs are rejected at once (counted under ``.merge_invalid``).

Launch states are built only from the data and the parts of the state the move leaves
unchanged: the other data of the two nodes go to the nearer anchor, the new nodes' parameters
come from the model's data-driven ``fit_nodes``, then ``n_scans`` restricted scans run (the
data of S between a and b with the exact tree-prior weights, then the model's
``param_scan``). The proposal is one further scan from the launch, whose density is known;
the reverse move's density is that of a scan from its own launch to the current state. The
acceptance ratio is the exact joint times the ratio of those densities and of the discrete
choices (split type 1/3, child assignment 1/2 per child, merge rather than shift).

Two refinements keep the reverse densities of real data reasonable (docs/moves.md): the
angle proposal integrates the joint translation out (they are strongly correlated), and the
proposal mixes the scans from every launch variant the model offers (the stick model's
sticks in both orientations).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import logsumexp

from .. import tree as _tree
from ..models.base import add_nodes, keep_nodes, node_params
from ..utils import check_int
from .base import Move, MoveInfo, register

__all__ = ["SplitMerge"]

SIBLING, A_ABOVE_B, B_ABOVE_A = 0, 1, 2
LOG_TYPE = np.log(1.0 / 3.0)


def _parent_first(parents, nodes):
    """``nodes`` ordered so that a node comes after its ancestors (stable by depth)."""
    depth = [_tree.path_to_root(parents, int(k)).size for k in nodes]
    return [int(nodes[n]) for n in np.argsort(depth, kind="stable")]


def _scan(model, state, data, nodes, S, anchors, rng, target=None):
    """One restricted scan: the data of S among ``nodes`` (when there are two or more)
    with the exact tree-prior weights, then the model's parameter scan of the nodes
    (parents first) with the latents of S and anchors."""
    logq = 0.0
    nodes = [int(k) for k in nodes]
    if len(nodes) > 1 and S.size:
        params = node_params(model, state, nodes)
        lik = model.log_lik_table(state, data, params, markers=S)  # (|S|, len(nodes))
        c = np.array(state.indicators)
        group = _GroupPrior(state.parents, _tree.node_counts(c, state.parents.size), nodes)
        for n, i in enumerate(S):
            group.remove(c[i])
            w = [wk + lik[n, m] for m, wk in enumerate(group.log_weights())]
            norm = np.logaddexp.reduce(w)  # stable even where one choice has p ~ 0
            if target is not None:
                choice = nodes.index(int(target.indicators[i]))
            else:
                u, choice, cum = rng.random(), 0, math.exp(w[0] - norm)
                while choice < len(nodes) - 1 and u >= cum:
                    choice += 1
                    cum += math.exp(w[choice] - norm)
            logq += float(w[choice] - norm)
            c[i] = nodes[choice]
            group.add(c[i])
        state = state.replace(indicators=c)
    markers = np.concatenate([S, anchors]).astype(np.int64)
    order = _parent_first(state.parents, nodes)
    state, lq = model.param_scan(state, data, order, markers, rng, target)
    return state, logq + lq


class _GroupPrior:
    """The exact tree-prior log weights (:meth:`TreePrior.reduced_weights`) of joining each
    of ``nodes``, for the restricted scan: ``log(n_k + 1) + sum_j log(N_j / (N_j + 1))``
    over k and its non-root ancestors j (N the subtree counts), kept up to date
    incrementally as one datum at a time leaves and rejoins one of the nodes."""

    def __init__(self, parents, counts, nodes):
        self.n = [int(v) for v in counts]
        self.N = [int(v) for v in _tree.ancestor_matrix(parents).T @ counts]
        self.nodes = [int(k) for k in nodes]
        self.path = {k: _tree.path_to_root(parents, k)[:-1].tolist() for k in self.nodes}

    def remove(self, k):
        self.n[k] -= 1
        for j in self.path[k]:
            self.N[j] -= 1

    def add(self, k):
        self.n[k] += 1
        for j in self.path[k]:
            self.N[j] += 1

    def _log_weight(self, k):
        N = self.N
        if N[k] == 0:
            return -math.inf
        return math.log(self.n[k] + 1.0) + sum(math.log(N[j]) - math.log1p(N[j])
                                               for j in self.path[k] if N[j] > 0)

    def log_weights(self):
        return tuple(self._log_weight(k) for k in self.nodes)


def _sq_distance(data, S, k):
    """Mean squared distance of each datum of S to datum k over the entries both observe
    (plain squared distance for (I, D) data). Depends on the data only."""
    x, m = data.positions, data.mask
    if x.ndim == 2:
        return np.sum((x[S] - x[k]) ** 2, axis=1)
    both = m[S] & m[k]
    sq = np.sum(np.where(both[..., None], (x[S] - x[k]) ** 2, 0.0), axis=(1, 2))
    return sq / np.maximum(both.sum(axis=1), 1)


def _nearer_to_first(data, S, i, j, rng):
    """For each datum of S, whether it is nearer to datum i than to j (:func:`_sq_distance`;
    ties at random). Depends on the data only."""
    di, dj = _sq_distance(data, S, i), _sq_distance(data, S, j)
    tie = np.isclose(di, dj)
    return np.where(tie, rng.random(S.size) < 0.5, di < dj)


def _nearest_anchor(data, S, anchors, rng):
    """For each datum of S, the position in ``anchors`` of the anchor it is nearest to
    (:func:`_sq_distance`; ties at random). Depends on the data only. With two anchors this
    is :func:`_nearer_to_first` (the same draws)."""
    if len(anchors) == 2:
        return np.where(_nearer_to_first(data, S, anchors[0], anchors[1], rng), 0, 1)
    d = np.stack([_sq_distance(data, S, k) for k in anchors], 1)
    near = np.isclose(d, d.min(axis=1, keepdims=True))
    # ties broken uniformly: a random key for each tied anchor, the largest wins
    key = np.where(near, rng.random(d.shape), -1.0)
    return np.argmax(key, axis=1)


def _launch(model, state, data, nodes, S, anchors, owner, rng, n_scans):
    """Launch states: with two or more ``nodes``, each datum of S goes to the node
    ``owner[n]`` of its nearest anchor ``anchors[n]``; then data-driven parameters
    (``model.fit_nodes``), the model's ``launch_variants`` of them (if it has any), and
    ``n_scans`` restricted scans from each, every scan after the first preceded by the
    model's deterministic ``refine_launch`` (if it has one; refining the rigid fit before
    the first scan, whose precisions are still the prior means, measured worse)."""
    if len(nodes) > 1 and S.size:
        c = np.array(state.indicators)
        c[S] = np.asarray(owner)[_nearest_anchor(data, S, anchors, rng)]
        state = state.replace(indicators=c)
    order = _parent_first(state.parents, nodes)
    state = model.fit_nodes(state, data, order)
    variants = getattr(model, "launch_variants", None)
    launches = variants(state, data, order) if variants is not None else [state]
    refine = getattr(model, "refine_launch", None)
    out = []
    for launch in launches:
        for n in range(n_scans):
            if refine is not None and n > 0:
                launch = refine(launch, data, order)
            launch, _ = _scan(model, launch, data, nodes, S, anchors, rng)
        out.append(launch)
    return out


def _propose(model, state, data, nodes, S, anchors, owner, rng, n_scans, target=None):
    """Launch from ``state`` then one final scan from a launch chosen uniformly:
    ``(proposal, log density)``, the density being the mixture over the launches; with
    ``target``, the mixture density of reaching the target instead."""
    launches = _launch(model, state, data, nodes, S, anchors, owner, rng, n_scans)
    logq = np.empty(len(launches))
    if target is None:
        v = int(rng.integers(len(launches)))
        target, logq[v] = _scan(model, launches[v], data, nodes, S, anchors, rng)
    else:
        v = -1
    for n, launch in enumerate(launches):
        if n != v:
            logq[n] = _scan(model, launch, data, nodes, S, anchors, rng, target=target)[1]
    return target, float(logsumexp(logq) - np.log(len(launches)))


def _pair_top(parents, u, v):
    """The upper node of a mergeable pair (siblings: u; a parent and its child: the parent),
    or None when u and v are neither."""
    if parents[u] == parents[v] or parents[v] == u:
        return u
    if parents[u] == v:
        return v
    return None


def _others(state, anchors, nodes):
    """The data of ``nodes`` other than the ``anchors``."""
    others = np.ones(state.indicators.size, dtype=bool)
    others[np.asarray(anchors)] = False
    return np.flatnonzero(np.isin(state.indicators, nodes) & others)


def _split_structure(model, state, k, j, rng):
    """The tree of a split of node k: k keeps its label (and datum i), a new node b = K + 1
    takes datum j, as siblings under k's parent or a chain (k above b, or b above k), each
    of k's children going to k or b with probability 1/2. Returns ``(state, b, n)``, n the
    number of k's children (the choice has probability 1/3 x 2^-n)."""
    kids = np.flatnonzero(state.parents == k)
    kind = int(rng.integers(3))
    to_b = rng.random(kids.size) < 0.5
    rho, b = int(state.parents[k]), state.parents.size
    b_parent = rho if kind in (SIBLING, B_ABOVE_A) else k
    s = add_nodes(model, state, [b_parent], node_params(model, state, [k]))
    parents = np.array(s.parents)
    if kind == B_ABOVE_A:
        parents[k] = b
    parents[kids[to_b]] = b
    c = np.array(s.indicators)
    c[j] = b
    return s.replace(parents=parents, indicators=c), b, kids.size


def _group_children(parents, group):
    """The children of the nodes in ``group`` that are not themselves in it, in label
    order."""
    inside = np.isin(np.arange(parents.size), group)
    return np.flatnonzero(np.isin(parents, group) & ~inside)


def _merge_structure(model, state, u, v):
    """The tree of a merge of nodes u and v (siblings, or parent and child): u takes v's
    data and children and sits where the upper one was; v's label is dropped (the labels
    above it shift down by one). Returns ``(state, n)``, n the number of the merged node's
    children (which the reverse split assigns with probability 2^-n)."""
    p = state.parents
    top = _pair_top(p, u, v)
    kids = _group_children(p, [u, v])
    parents = np.array(p)
    parents[kids] = u
    parents[u] = p[top]
    c = np.array(state.indicators)
    c[c == v] = u
    keep = np.ones(p.size, dtype=bool)
    keep[v] = False
    return keep_nodes(model, state.replace(parents=parents, indicators=c), keep), kids.size


@register("split-merge")
class SplitMerge(Move):
    """Jain-Neal split-merge proposals on the tree (paper section 3.1.2; MODEL.md section 6).

    Parameters
    ----------
    n_scans : int
        Intermediate restricted scans that build each launch state.
    n_proposals : int
        Proposals per step.
    child_probability : bool
        ``False`` leaves the child-assignment probability out of the acceptance ratio; this
        is wrong, and exists to show that the Geweke test catches it.
    shift_probability : float
        When i and j are in two nodes that could merge, the probability of proposing
        instead to re-partition the two nodes' data between them (same tree, a launch and
        final scan exactly as for a split, reversed by the same move) rather than a merge.
        It moves a boundary between two sticks in one step, where a merge then a split
        would have to pass through a much worse state.

    The info reports ``split-merge.split`` and ``split-merge.merge`` (proposals and
    acceptances) separately, and ``split-merge.merge_invalid`` for pairs that cannot merge.
    """

    name = "split-merge"

    def __init__(self, n_scans: int = 3, n_proposals: int = 1,
                 child_probability: bool = True, shift_probability: float = 0.5):
        self.n_scans = check_int("n_scans", n_scans, 0)
        self.n_proposals = check_int("n_proposals", n_proposals)
        self.child_probability = bool(child_probability)
        if not 0.0 <= shift_probability < 1.0:
            raise ValueError(f"shift_probability must be in [0, 1), got {shift_probability!r}")
        self.shift_probability = float(shift_probability)
        self._log_merge = float(np.log1p(-self.shift_probability))

    def __repr__(self) -> str:
        return (f"SplitMerge(n_scans={self.n_scans}, n_proposals={self.n_proposals}, "
                f"shift_probability={self.shift_probability})")

    def step(self, state, model, data, rng):
        counts = {"split": [0, 0], "merge": [0, 0], "shift": [0, 0], "merge_invalid": [0, 0]}
        I = state.indicators.size
        if I < 2:
            return state, MoveInfo()
        # the target is the joint with datum latents integrated out; the latents of the
        # data whose node changed are redrawn from their conditionals after an acceptance
        target = getattr(model, "log_joint_marginal", model.log_joint)
        lp = None
        for _ in range(self.n_proposals):
            i, j = (int(v) for v in rng.choice(I, 2, replace=False))
            if lp is None:
                lp = target(state, data)
            if state.indicators[i] == state.indicators[j]:
                new, log_ratio = self._split(state, model, data, rng, i, j)
                kind = "split"
            elif _pair_top(state.parents, int(state.indicators[i]),
                           int(state.indicators[j])) is None:
                counts["merge_invalid"][0] += 1
                continue
            elif rng.random() < self.shift_probability:
                new, log_ratio = self._shift(state, model, data, rng, i, j)
                kind = "shift"
            else:
                new, log_ratio = self._merge(state, model, data, rng, i, j)
                kind = "merge"
            counts[kind][0] += 1
            lp_new = target(new, data)
            if np.log(rng.random()) < lp_new - lp + log_ratio:
                moved = np.flatnonzero(np.isin(state.indicators,
                                               [state.indicators[i], state.indicators[j]]))
                state, lp = model.sample_latents(new, data, moved, rng), lp_new
                counts[kind][1] += 1
        return state, MoveInfo.of(self.name, counts)

    # -- split ----------------------------------------------------------------------------
    def _split(self, state, model, data, rng, i, j):
        k = int(state.indicators[i])
        anchors = np.array([i, j])
        S = _others(state, anchors, [k])
        s, b, n_kids = _split_structure(model, state, k, j, rng)
        log_choice = LOG_TYPE + n_kids * np.log(0.5)
        proposal, log_fwd = _propose(model, s, data, [k, b], S, anchors, [k, b], rng,
                                     self.n_scans)
        # reverse: the merge of a and b back into k, from its own launch
        _, log_rev = _propose(model, state, data, [k], S, anchors, [k, k], rng,
                              self.n_scans, target=state)
        if not self.child_probability:
            log_choice = LOG_TYPE
        return proposal, log_rev + self._log_merge - log_fwd - log_choice

    # -- shift ----------------------------------------------------------------------------
    def _shift(self, state, model, data, rng, i, j):
        """Re-partition the data of c_i and c_j between them, tree unchanged: a launch and
        final scan from the data, reversed by the same move from its own launch."""
        u, v = int(state.indicators[i]), int(state.indicators[j])
        anchors = np.array([i, j])
        S = _others(state, anchors, [u, v])
        proposal, log_fwd = _propose(model, state, data, [u, v], S, anchors, [u, v], rng,
                                     self.n_scans)
        _, log_rev = _propose(model, state, data, [u, v], S, anchors, [u, v], rng,
                              self.n_scans, target=state)
        return proposal, log_rev - log_fwd

    # -- merge ----------------------------------------------------------------------------
    def _merge(self, state, model, data, rng, i, j):
        u, v = int(state.indicators[i]), int(state.indicators[j])
        anchors = np.array([i, j])
        S = _others(state, anchors, [u, v])
        merged, n_kids = _merge_structure(model, state, u, v)
        log_choice_rev = LOG_TYPE + n_kids * np.log(0.5)
        m = u - int(v < u)
        proposal, log_fwd = _propose(model, merged, data, [m], S, anchors, [m, m], rng,
                                     self.n_scans)
        # reverse: the split of m into u (holding i) and v (holding j), from its own launch
        _, log_rev = _propose(model, state, data, [u, v], S, anchors, [u, v], rng,
                              self.n_scans, target=state)
        if not self.child_probability:
            log_choice_rev = LOG_TYPE
        return proposal, log_rev + log_choice_rev - log_fwd - self._log_merge
