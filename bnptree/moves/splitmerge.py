"""Split-merge moves on the tree (paper section 3.1.2; MODEL.md section 6), in the style of
Jain & Neal (2007): launch states from the data, restricted scans, exact acceptance ratios.

Pick data i != j. If they share node k, propose splitting k into a (holding i, keeping k's
label) and b (holding j): siblings under k's parent, or a chain (a above b, or b above a),
each of k's child subtrees going to a or b with probability 1/2. If they are in different
nodes that are siblings or parent and child, propose merging them into one node that takes
both nodes' children; other pairs are rejected at once (counted under ``.merge_invalid``).

A split is a bijection (phi_k, u) -> (phi_a, phi_b) with the new node's parameters u drawn
from a proposal: the data of S (the other data of k) are assigned between a and b by a
restricted scan (launch: nearer anchor, then ``n_scans`` passes that refit both nodes to their
data and redraw S with the exact tree-prior weights; the proposal is one further pass);
a's shift-fields (for the stick model T, theta and log s_yh) move by the difference between
the rigid fits of a's data and of k's data, a translation of unit Jacobian (the log-scale
field contributes its shift); b's parameters come from its rigid fit, ``n_scans`` launch
scans and one scan with its density (``model.param_scan``). A merge is the inverse map, so
its only proposal density is that of the reverse split, evaluated at the current state. The
target is the joint with the datum latents integrated out; the latents of the data that
moved are redrawn from their conditionals after an acceptance. Launches depend only on the
data, the anchors and parameters the move leaves unchanged, never on the current values of
the nodes being split or merged; the merged node's parameters are never proposed from a
density, which is what made full Jain-Neal proposals fail on sticks whose posterior is broad.
"""

from __future__ import annotations

import numpy as np

from .. import tree as _tree
from ..models.base import add_nodes, keep_nodes, node_params
from ..prior import TreePrior
from .base import Move, MoveInfo, register

__all__ = ["SplitMerge"]

SIBLING, A_ABOVE_B, B_ABOVE_A = 0, 1, 2
LOG_TYPE = np.log(1.0 / 3.0)


def _nearer_to_first(data, S, i, j, rng):
    """For each datum of S, whether it is nearer to datum i than to j (mean squared distance
    over the entries both observe; ties at random). Depends on the data only."""
    x, m = data.positions, data.mask
    if x.ndim == 2:
        di = np.sum((x[S] - x[i]) ** 2, axis=1)
        dj = np.sum((x[S] - x[j]) ** 2, axis=1)
    else:
        def dist(k):
            both = m[S] & m[k]
            sq = np.sum(np.where(both[..., None], (x[S] - x[k]) ** 2, 0.0), axis=(1, 2))
            return sq / np.maximum(both.sum(axis=1), 1)

        di, dj = dist(i), dist(j)
    tie = np.isclose(di, dj)
    return np.where(tie, rng.random(S.size) < 0.5, di < dj)


def _fits(model, state, data, groups, parent):
    """Rigid-fit parameters (one per group of data), all under ``parent``, concatenated."""
    parts = [model.fit_params(state, data, g, parent) for g in groups]
    return {f: np.concatenate([p[f] for p in parts]) for f in parts[0]}


def _assign(model, state, data, a, b, S, anchors, rho, rng, n_scans, target=None):
    """The data of S between a and b: ``(indicators, log q)``.

    Launch: S goes to the nearer anchor; then ``n_scans`` passes, each refitting both nodes
    to their current data (``model.fit_params``, under rho) and redrawing S from the exact
    tree-prior weights times the likelihoods under those fits. The proposal is one further
    pass, whose probability is ``q`` (with ``target``, the probability of the target's
    assignment). Everything depends on the data, the anchors and unchanged parameters only.
    """
    c = np.array(state.indicators)
    c[S] = np.where(_nearer_to_first(data, S, anchors[0], anchors[1], rng), a, b)
    prior = TreePrior(state.growth)
    logq = 0.0
    for r in range(n_scans + 1):
        final = r == n_scans
        groups = [np.flatnonzero(c == a), np.flatnonzero(c == b)]
        lik = model.log_lik_table(state, data, _fits(model, state, data, groups, rho),
                                  markers=S)
        counts = _tree.node_counts(c, state.parents.size)
        for n, i in enumerate(S):
            counts[c[i]] -= 1
            existing, _ = prior.reduced_weights(state.parents, counts)
            w = np.array([existing[a] + lik[n, 0], existing[b] + lik[n, 1]])
            p = np.exp(w - w.max())
            p /= p.sum()
            if final and target is not None:
                choice = 0 if target[i] == a else 1
            else:
                choice = int(rng.random() >= p[0])
            if final:
                logq += float(np.log(p[choice]))
            c[i] = (a, b)[choice]
            counts[c[i]] += 1
    return c, logq


def _shift(model, state, data, a, members_a, members_all, rho, sign):
    """Shift a's shift-fields by ``sign * (fit(a's data) - fit(all data))``: returns the new
    state and the log Jacobian of the map (log-scale fields contribute their shift)."""
    fa = model.fit_params(state, data, members_a, rho)
    fall = model.fit_params(state, data, members_all, rho)
    changes, logjac = {}, 0.0
    for field, how in model.shift_fields.items():
        arr = np.array(getattr(state, field), dtype=float)
        if how == "log":
            d = sign * float(np.log(fa[field][0]) - np.log(fall[field][0]))
            arr[a] = arr[a] * np.exp(d)
            logjac += d
        elif how == "angle":
            d = np.angle(np.exp(1j * (fa[field][0] - fall[field][0])))
            arr[a] = np.angle(np.exp(1j * (arr[a] + sign * d)))
        else:
            arr[a] = arr[a] + sign * (fa[field][0] - fall[field][0])
        changes[field] = arr
    return state.replace(**changes), logjac


def _new_node(model, state, data, b, rng, n_scans, target=None):
    """b's parameters: from its rigid fit, ``n_scans`` launch scans, then one scan with its
    density (or the density of the target's values)."""
    fit = model.fit_params(state, data, np.flatnonzero(state.indicators == b),
                           int(state.parents[b]))
    changes = {}
    for f, v in fit.items():
        arr = np.array(getattr(state, f))
        arr[b] = v[0]
        changes[f] = arr
    state = state.replace(**changes)
    none = np.array([], dtype=np.int64)
    for _ in range(n_scans):
        state, _ = model.param_scan(state, data, [b], none, rng)
    return model.param_scan(state, data, [b], none, rng, target)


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

    The info reports ``split-merge.split`` and ``split-merge.merge`` (proposals and
    acceptances) separately, and ``split-merge.merge_invalid`` for pairs that cannot merge.
    """

    name = "split-merge"

    def __init__(self, n_scans: int = 3, n_proposals: int = 1,
                 child_probability: bool = True):
        if not isinstance(n_scans, int | np.integer) or n_scans < 0:
            raise ValueError(f"n_scans must be a non-negative integer, got {n_scans!r}")
        if not isinstance(n_proposals, int | np.integer) or n_proposals < 1:
            raise ValueError(f"n_proposals must be a positive integer, got {n_proposals!r}")
        self.n_scans = int(n_scans)
        self.n_proposals = int(n_proposals)
        self.child_probability = bool(child_probability)

    def __repr__(self) -> str:
        return f"SplitMerge(n_scans={self.n_scans}, n_proposals={self.n_proposals})"

    def step(self, state, model, data, rng):
        counts = {"split": [0, 0], "merge": [0, 0], "merge_invalid": [0, 0]}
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
            else:
                out = self._merge(state, model, data, rng, i, j)
                if out is None:
                    counts["merge_invalid"][0] += 1
                    continue
                new, log_ratio = out
                kind = "merge"
            counts[kind][0] += 1
            lp_new = target(new, data)
            if np.log(rng.random()) < lp_new - lp + log_ratio:
                moved = np.flatnonzero(np.isin(state.indicators,
                                               [state.indicators[i], state.indicators[j]]))
                state, lp = model.sample_latents(new, data, moved, rng), lp_new
                counts[kind][1] += 1
        info = MoveInfo()
        for k, (p, a) in counts.items():
            info = info.merge(MoveInfo.single(f"{self.name}.{k}", p, a))
        return state, info

    # -- split ----------------------------------------------------------------------------
    def _split(self, state, model, data, rng, i, j):
        k = int(state.indicators[i])
        K = state.parents.size - 1
        others = np.ones(state.indicators.size, dtype=bool)
        others[[i, j]] = False
        S = np.flatnonzero((state.indicators == k) & others)
        anchors = np.array([i, j])
        kids = np.flatnonzero(state.parents == k)
        kind = int(rng.integers(3))
        to_b = rng.random(kids.size) < 0.5
        log_choice = LOG_TYPE + (kids.size * np.log(0.5) if self.child_probability else 0.0)
        rho = int(state.parents[k])
        b = K + 1
        s = add_nodes(model, state, [rho if kind in (SIBLING, B_ABOVE_A) else k],
                      node_params(model, state, [k]))
        parents = np.array(s.parents)
        if kind == B_ABOVE_A:
            parents[k] = b
        parents[kids[to_b]] = b
        c = np.array(s.indicators)
        c[j] = b
        s = s.replace(parents=parents, indicators=c)
        c, log_c = _assign(model, s, data, k, b, S, anchors, rho, rng, self.n_scans)
        s = s.replace(indicators=c)
        all_k = np.flatnonzero(state.indicators == k)
        s, logjac = _shift(model, s, data, k, np.flatnonzero(c == k), all_k, rho, +1)
        proposal, log_b = _new_node(model, s, data, b, rng, self.n_scans)
        # the reverse merge is deterministic: its proposal probability is 1
        return proposal, logjac - log_c - log_b - log_choice

    # -- merge ----------------------------------------------------------------------------
    def _merge(self, state, model, data, rng, i, j):
        u, v = int(state.indicators[i]), int(state.indicators[j])
        p = state.parents
        if p[u] == p[v]:
            top = u
        elif p[v] == u:
            top = u
        elif p[u] == v:
            top = v
        else:
            return None
        others = np.ones(state.indicators.size, dtype=bool)
        others[[i, j]] = False
        S = np.flatnonzero(((state.indicators == u) | (state.indicators == v)) & others)
        anchors = np.array([i, j])
        rho = int(p[top])
        kids = np.flatnonzero(((p == u) | (p == v)) & (np.arange(p.size) != u)
                              & (np.arange(p.size) != v))
        log_choice_rev = LOG_TYPE + (kids.size * np.log(0.5) if self.child_probability
                                     else 0.0)
        # reverse split's densities at the current state: the assignment of S, then v's
        _, log_c = _assign(model, state, data, u, v, S, anchors, rho, rng, self.n_scans,
                           target=state.indicators)
        _, log_b = _new_node(model, state, data, v, rng, self.n_scans, target=state)
        # merged: u takes v's data and children, sits where top was, and its shift-fields
        # move back by the difference of the two rigid fits
        members_u = np.flatnonzero(state.indicators == u)
        members_all = np.flatnonzero((state.indicators == u) | (state.indicators == v))
        shifted, logjac = _shift(model, state, data, u, members_u, members_all, rho, -1)
        parents = np.array(p)
        parents[kids] = u
        parents[u] = rho
        c = np.array(state.indicators)
        c[c == v] = u
        keep = np.ones(p.size, dtype=bool)
        keep[v] = False
        merged = keep_nodes(model, shifted.replace(parents=parents, indicators=c), keep)
        return merged, logjac + log_c + log_b + log_choice_rev
