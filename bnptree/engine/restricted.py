"""Restricted scans and launch states: the machinery of the split-merge and refit proposals
(Jain & Neal 2007, non-conjugate; docs/model.md section 6).

A restricted proposal changes only a few nodes (:class:`Restriction`): the free data among
them and their parameters. Its launch state is built from the data and from the parts of the
state the move leaves unchanged: each free datum goes to the node of its nearest anchor, the
nodes get the model's data-driven ``fit_nodes``, then ``n_scans`` restricted scans run (the
free data among the nodes with the exact tree-prior weights, then the model's
``param_scan``). The proposal is one further scan from the launch, whose density is known
(:func:`propose`); the reverse move's density is that of a scan from its own launch to the
current state (:func:`propose` with ``target``).

The tree surgery of a split and a merge (:func:`split_structure`, :func:`merge_structure`)
and the choice of data (:func:`free_data`, :func:`nearest_anchor`) are here too, so that the
split-merge moves and the sub-tree move's refit share one implementation.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..core import backend
from ..core import tree as _tree
from .allocation import allocate
from .nodes import add_nodes, keep_nodes, node_params
from .protocols import (
    FusedProposal,
    FusedRestrictedScan,
    LaunchRefinable,
    LaunchVariants,
    SplitMergeable,
    implements,
)

__all__ = [
    "A_ABOVE_B",
    "B_ABOVE_A",
    "LOG_SPLIT_TYPE",
    "SIBLING",
    "GroupPrior",
    "Restriction",
    "free_data",
    "generic_launch_scans",
    "generic_restricted_scan",
    "group_children",
    "launch",
    "launch_scans",
    "launch_starts",
    "log_child_assignment",
    "merge_structure",
    "nearest_anchor",
    "pair_top",
    "parent_first",
    "propose",
    "require_split_merge",
    "restricted_scan",
    "split_structure",
]

SIBLING, A_ABOVE_B, B_ABOVE_A = 0, 1, 2
LOG_SPLIT_TYPE = np.log(1.0 / 3.0)  # the split's structure: siblings, a above b, b above a


def log_child_assignment(n_children: int) -> float:
    """log P(each of the splitting node's ``n_children`` children goes to a or b) = n log 1/2."""
    return n_children * np.log(0.5)


def require_split_merge(model, move: str) -> None:
    """A ValueError unless the model implements :class:`SplitMergeable`."""
    if not implements(model, SplitMergeable):
        raise ValueError(f"{move} needs a model with log_joint_marginal, fit_nodes and "
                         f"param_scan (SplitMergeable, docs/models.md); "
                         f"{type(model).__name__} has not")


@dataclasses.dataclass(frozen=True)
class Restriction:
    """What a restricted proposal may change.

    Attributes
    ----------
    nodes : tuple of int
        The nodes whose parameters (and, with two or more, whose share of ``free``) change.
    free : (n,) int array
        The data re-partitioned among ``nodes``.
    anchors : (m,) int array
        Data that stay in their nodes and seed the launch: each free datum starts in the
        node of its nearest anchor.
    owners : tuple of int, optional
        ``owners[n]``: the node anchor n seeds (default: ``nodes``, one anchor per node).
    """

    nodes: tuple
    free: np.ndarray
    anchors: np.ndarray
    owners: tuple | None = None

    def __post_init__(self):
        object.__setattr__(self, "nodes", tuple(int(k) for k in self.nodes))
        object.__setattr__(self, "free", np.asarray(self.free, dtype=np.int64))
        object.__setattr__(self, "anchors", np.asarray(self.anchors, dtype=np.int64))
        owners = self.nodes if self.owners is None else self.owners
        object.__setattr__(self, "owners", tuple(int(k) for k in owners))

    def touched(self) -> np.ndarray:
        """The free data and the anchors: the data whose latents a scan redraws."""
        return np.concatenate([self.free, self.anchors]).astype(np.int64)


def parent_first(parents, nodes) -> list[int]:
    """``nodes`` ordered so that a node comes after its ancestors (stable by depth)."""
    depth = [_tree.path_to_root(parents, int(k)).size for k in nodes]
    return [int(nodes[n]) for n in np.argsort(depth, kind="stable")]


class GroupPrior:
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


def restricted_scan(model, state, data, rx: Restriction, rng, target=None, order=None):
    """One restricted scan: the free data among ``rx.nodes`` (when there are two or more)
    with the exact tree-prior weights, then the model's parameter scan of the nodes
    (parents first; ``order``, when given, is that order for ``state``'s tree). Returns
    ``(state, log q)``; with ``target``, moves to the target's values and returns their
    density. A :class:`FusedRestrictedScan` model runs it in one compiled call on the
    compiled backend (:func:`generic_restricted_scan` is its oracle)."""
    if backend.compiled() and _fused(model):
        if order is None:
            order = parent_first(state.parents, rx.nodes)
        return model.fused_restricted_scan(state, data, rx.nodes, rx.free, order, rng,
                                           target=target)
    return generic_restricted_scan(model, state, data, rx, rng, target, order)


def _fused(model) -> bool:
    return implements(model, FusedRestrictedScan) and model.fuses_restricted_scans


def generic_restricted_scan(model, state, data, rx: Restriction, rng, target=None,
                            order=None):
    """:func:`restricted_scan` from the model's ``log_lik_table`` and ``param_scan``, for any
    :class:`SplitMergeable` model."""
    logq = 0.0
    nodes = list(rx.nodes)
    S = rx.free
    if len(nodes) > 1 and S.size:
        params = node_params(model, state, nodes)
        lik = model.log_lik_table(state, data, params, markers=S)  # (|S|, len(nodes))
        c = np.array(state.indicators, dtype=np.int64)
        counts = _tree.node_counts(c, state.parents.size).astype(np.int64)
        target_c = None if target is None else np.asarray(target.indicators, dtype=np.int64)
        if backend.compiled():
            logq = allocate(np.ascontiguousarray(lik, dtype=float), S, c,
                            np.array(nodes, dtype=np.int64),
                            *backend.ints(state.parents), counts,
                            backend.generator(rng),
                            target is not None, c if target is None else target_c)
        else:
            logq = _allocate_numpy(lik, S, c, nodes, state.parents, counts, rng, target_c)
        state = state.replace(indicators=c)
    if order is None:
        order = parent_first(state.parents, nodes)
    state, lq = model.param_scan(state, data, order, rx.touched(), rng, target=target)
    return state, logq + lq


def _allocate_numpy(lik, S, c, nodes, parents, counts, rng, target_c) -> float:
    """The oracle of :func:`.allocation.allocate`: the data S, in order, among ``nodes``
    with :class:`GroupPrior`'s weights (``c`` changed in place); returns log q."""
    logq = 0.0
    group = GroupPrior(parents, counts, nodes)
    for n, i in enumerate(S):
        group.remove(c[i])
        w = [wk + lik[n, m] for m, wk in enumerate(group.log_weights())]
        norm = np.logaddexp.reduce(w)  # stable even where one choice has p ~ 0
        if target_c is not None:
            choice = nodes.index(int(target_c[i]))
        else:
            u, choice, cum = rng.random(), 0, math.exp(w[0] - norm)
            while choice < len(nodes) - 1 and u >= cum:
                choice += 1
                cum += math.exp(w[choice] - norm)
        logq += float(w[choice] - norm)
        c[i] = nodes[choice]
        group.add(c[i])
    return logq


def _sq_distance(data, S, k):
    """Mean squared distance of each datum of S to datum k over the entries both observe
    (plain squared distance for (I, D) data). Depends on the data only."""
    x, m = data.positions, data.mask
    if x.ndim == 2:
        return np.sum((x[S] - x[k]) ** 2, axis=1)
    if m.all():  # every frame observed by both: the same sums
        return ((x[S] - x[k]) ** 2).sum(axis=(1, 2)) / x.shape[1]
    both = m[S] & m[k]
    sq = np.sum(np.where(both[..., None], (x[S] - x[k]) ** 2, 0.0), axis=(1, 2))
    return sq / np.maximum(both.sum(axis=1), 1)


def _close(a, b):
    """``np.isclose(a, b)`` for finite arrays (its default tolerances), without its
    overhead."""
    return np.abs(a - b) <= 1e-8 + 1e-5 * np.abs(b)


def nearest_anchor(data, S, anchors, rng) -> np.ndarray:
    """For each datum of S, the position in ``anchors`` of the anchor it is nearest to
    (mean squared distance over the frames both observe; ties at random). Depends on the
    data only."""
    if len(anchors) == 2:
        di, dj = _sq_distance(data, S, anchors[0]), _sq_distance(data, S, anchors[1])
        tie = _close(di, dj)
        return np.where(np.where(tie, rng.random(S.size) < 0.5, di < dj), 0, 1)
    d = np.stack([_sq_distance(data, S, k) for k in anchors], 1)
    near = _close(d, d.min(axis=1, keepdims=True))
    # ties broken uniformly: a random key for each tied anchor, the largest wins
    key = np.where(near, rng.random(d.shape), -1.0)
    return np.argmax(key, axis=1)


def launch(model, state, data, rx: Restriction, rng, n_scans: int) -> list:
    """Launch states: from each of :func:`launch_starts`, ``n_scans`` restricted scans,
    every scan after the first preceded by the model's deterministic refinement
    (:class:`LaunchRefinable`; refining the rigid fit before the first scan, whose
    precisions are still the prior means, measured worse)."""
    starts, order = launch_starts(model, state, data, rx, rng)
    return [launch_scans(model, start, data, rx, rng, n_scans, order) for start in starts]


def launch_starts(model, state, data, rx: Restriction, rng) -> tuple:
    """The launches' starts and the nodes' parent-first order: with two or more nodes, each
    free datum goes to the owner of its nearest anchor; then data-driven parameters
    (``model.fit_nodes``) and the model's launch variants of them (:class:`LaunchVariants`,
    if it has any)."""
    if len(rx.nodes) > 1 and rx.free.size:
        c = np.array(state.indicators)
        c[rx.free] = np.asarray(rx.owners)[nearest_anchor(data, rx.free, rx.anchors, rng)]
        state = state.replace(indicators=c)
    order = parent_first(state.parents, rx.nodes)
    state = model.fit_nodes(state, data, order)
    starts = (model.launch_variants(state, data, order)
              if implements(model, LaunchVariants) else [state])
    return starts, order


def launch_scans(model, state, data, rx: Restriction, rng, n_scans: int, order=None):
    """A launch's ``n_scans`` restricted scans from ``state``, each after the first preceded
    by the model's refinement (:class:`LaunchRefinable`); one compiled call for a
    :class:`FusedRestrictedScan` model on the compiled backend."""
    if order is None:
        order = parent_first(state.parents, rx.nodes)
    if backend.compiled() and _fused(model):
        return model.fused_launch_scans(state, data, rx.nodes, rx.free, order, rng, n_scans)
    return generic_launch_scans(model, state, data, rx, rng, n_scans, order)


def generic_launch_scans(model, state, data, rx: Restriction, rng, n_scans: int, order):
    """A launch's ``n_scans`` restricted scans from ``state``, each after the first preceded
    by the model's refinement (:class:`LaunchRefinable`), for any :class:`SplitMergeable`
    model (a :class:`FusedRestrictedScan` model's oracle)."""
    refine = implements(model, LaunchRefinable)
    for n in range(n_scans):
        if refine and n > 0:
            state = model.refine_launch(state, data, order)
        state, _ = generic_restricted_scan(model, state, data, rx, rng, order=order)
    return state


def propose(model, state, data, rx: Restriction, rng, n_scans: int, target=None):
    """Launch from ``state``, then one final scan from a launch chosen uniformly:
    ``(proposal, log density)``, the density being the mixture over the launches; with
    ``target``, the mixture density of reaching the target instead. A
    :class:`FusedProposal` model runs it from the launch starts in one compiled call on the
    compiled backend (the steps below are its oracle)."""
    if backend.compiled() and implements(model, FusedProposal) and model.fuses_proposals:
        starts, order = launch_starts(model, state, data, rx, rng)
        proposal, logq = model.fused_proposal(starts, data, rx.nodes, rx.free, order, rng,
                                              n_scans, target=target)
        return proposal, _log_mean_exp(logq)
    launches = launch(model, state, data, rx, rng, n_scans)
    # (scans change indicators and parameters, never the tree: one order for every scan)
    order = parent_first(launches[0].parents, rx.nodes)
    logq = np.empty(len(launches))
    if target is None:
        v = int(rng.integers(len(launches)))
        target, logq[v] = restricted_scan(model, launches[v], data, rx, rng, order=order)
    else:
        v = -1
    for n, start in enumerate(launches):
        if n != v:
            logq[n] = restricted_scan(model, start, data, rx, rng, target=target,
                                      order=order)[1]
    return target, _log_mean_exp(logq)


def _log_mean_exp(values) -> float:
    """``log(mean(exp(values)))`` without overflow (a few launches: scipy's logsumexp costs
    more than the rest of this function's arithmetic)."""
    top = float(np.max(values))
    if not math.isfinite(top):
        return top
    return top + math.log(sum(math.exp(float(v) - top) for v in values) / len(values))


def pair_top(parents, u, v):
    """The upper node of a mergeable pair (siblings: u; a parent and its child: the parent),
    or None when u and v are neither."""
    if parents[u] == parents[v] or parents[v] == u:
        return u
    if parents[u] == v:
        return v
    return None


def free_data(state, anchors, nodes) -> np.ndarray:
    """The data of ``nodes`` other than the ``anchors``."""
    others = np.ones(state.indicators.size, dtype=bool)
    others[np.asarray(anchors)] = False
    return np.flatnonzero(_tree.in_group(state.indicators, nodes) & others)


def split_structure(model, state, k, j, rng):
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


def group_children(parents, group) -> np.ndarray:
    """The children of the nodes in ``group`` that are not themselves in it, in label
    order."""
    inside = _tree.in_group(np.arange(parents.size), group)
    return np.flatnonzero(_tree.in_group(parents, group) & ~inside)


def merge_structure(model, state, u, v):
    """The tree of a merge of nodes u and v (siblings, or parent and child): u takes v's
    data and children and sits where the upper one was; v's label is dropped (the labels
    above it shift down by one). Returns ``(state, n)``, n the number of the merged node's
    children (which the reverse split assigns with probability 2^-n)."""
    p = state.parents
    top = pair_top(p, u, v)
    kids = group_children(p, [u, v])
    parents = np.array(p)
    parents[kids] = u
    parents[u] = p[top]
    c = np.array(state.indicators)
    c[c == v] = u
    keep = np.ones(p.size, dtype=bool)
    keep[v] = False
    return keep_nodes(model, state.replace(parents=parents, indicators=c), keep), kids.size
