"""Gibbs sampling of node indicators: Neal (2000) Algorithm 8 on the tree (docs/model.md section 5),
optionally with the auxiliaries reused across data (Favaro & Teh 2013, "ReUse").

For each datum i: remove it (an internal singleton stays put; a leaf singleton's node dies
and its parameters replace a uniformly chosen auxiliary child of its parent); every potential
parent p (the root and every live node) has ``n_aux`` auxiliary children, draws from
G(. | phi_p), each with prior weight ``lambda / (K + 1) * A(p) / n_aux``; existing nodes have
the exact weights ``(n_k + 1) N_k / (N_k + 1) A(rho_k)`` (docs/model.md section 1). The datum's
node is drawn with those weights times its likelihood with the datum latents integrated out.
Datum latents are redrawn for every datum that moved.

The auxiliaries are part of an extended state in which they are independent draws from G
given the nodes. Drawing them all afresh is a Gibbs step of that state: ``refresh`` times per
sweep (before every datum when I <= refresh: Algorithm 8). In between they are kept from
datum to datum, which leaves the extended joint invariant provided an auxiliary whose
parameters become a new node's is replaced by a fresh draw, a new node gets fresh auxiliary
children, and a dead node's auxiliary children are dropped. So a sweep draws at most
``refresh (K + 1) n_aux`` node parameter sets, not ``I (K + 1) n_aux``.

Node parameters do not change during a sweep, so every refresh under the sweep's starting
nodes is drawn in one batch, and the likelihood table of the existing nodes is computed once;
dead nodes keep their slot until the end of the sweep, so labels stay fixed while it runs.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ...core import backend
from ...core import tree as _tree
from ...core.checks import check_int
from ...core.prior import TreePrior
from ..move import Move, MoveInfo
from ..nodes import add_nodes, keep_nodes
from ..protocols import BlockTables, implements
from ..registry import register
from .indicator_loop import draw_index, visit_data

__all__ = ["GibbsIndicators", "tables_per_block"]

_PAIRED_MAX = 4_000_000  # numbers in the per-datum copy of the pools scored in one call


def tables_per_block(model, state, data, params, order, ends) -> np.ndarray:
    """The indicator sweep's block tables (:class:`~bnptree.engine.protocols.BlockTables`)
    as one ``model.log_lik_table`` call per block, stacked."""
    width = len(next(iter(params.values()))) // (len(ends) - 1)  # parameter sets a block
    return np.concatenate([model.log_lik_table(
        state, data, {f: v[b * width:(b + 1) * width] for f, v in params.items()},
        markers=order[ends[b]:ends[b + 1]]) for b in range(len(ends) - 1)])


@register("indicators")
class GibbsIndicators(Move):
    """One Gibbs sweep over all node indicators (Algorithm 8 on the tree).

    Parameters
    ----------
    n_aux : int
        Auxiliary children per potential parent (Neal's m).
    refresh : int or None
        How many times per sweep the auxiliaries are drawn afresh, evenly over the data in
        visiting order (at most once per datum); between refreshes they are reused. ``None``:
        before every datum (Neal's Algorithm 8 exactly); ``1``: once per sweep (Favaro &
        Teh's ReUse). Fresh auxiliaries create new nodes more readily; reused ones cost less
        when I is large. The default, 32, is Algorithm 8 up to I = 32 and bounds the number
        of auxiliary draws per sweep above that.

    The info counts, under ``indicators``, one proposal per datum and an acceptance for each
    datum that changed node.
    """

    def __init__(self, n_aux: int = 2, refresh: int | None = 32):
        self.n_aux = check_int("n_aux", n_aux)
        if refresh is not None and (not isinstance(refresh, int | np.integer) or refresh < 1):
            raise ValueError(f"refresh must be a positive integer or None, got {refresh!r}")
        self.refresh = None if refresh is None else int(refresh)

    def __repr__(self) -> str:
        return f"GibbsIndicators(n_aux={self.n_aux}, refresh={self.refresh!r})"

    def log_prior_weights(self, parents, counts, alive, growth):
        """Log prior weights (existing (K+1,), new leaf per parent (K+1,)) on the live tree:
        the exact weights of docs/model.md section 1."""
        return TreePrior(growth).reduced_weights(parents, counts, alive)

    def step(self, state, model, data, rng):
        m = self.n_aux
        I = state.indicators.size
        K0 = state.parents.size - 1
        c = np.array(state.indicators)
        start = np.array(c)
        # likelihood of every datum under every existing node, in one batch
        lik = np.full((I, K0 + 1), -np.inf)
        if K0:
            lik[:, 1:] = model.log_lik_table(state, data)
        sweep = _Sweep(state=state, c=c, parents=np.array(state.parents),
                       counts=_tree.node_counts(c, K0 + 1),
                       alive=np.ones(K0 + 1, dtype=bool), lik=lik)
        order = rng.permutation(I)
        n_blocks = I if self.refresh is None else min(self.refresh, I)
        # the blocks of np.array_split(order, n_blocks): the first I % n_blocks one longer
        size, extra = divmod(I, n_blocks)
        ends = np.arange(n_blocks + 1) * size + np.minimum(np.arange(n_blocks + 1), extra)
        blocks = [order[ends[b]:ends[b + 1]] for b in range(n_blocks)]
        # every block's auxiliaries under the sweep's starting nodes, drawn in one batch
        # (node parameters do not change in a sweep); nodes born later get theirs on demand
        pre_parent = np.arange(n_blocks * (K0 + 1) * m) // m % (K0 + 1)  # (0^m 1^m ..)^n_blocks
        pre = model.sample_base(state, pre_parent, rng)
        width = (K0 + 1) * m
        log_m = np.log(m)
        # every datum against its block's auxiliaries (rows in visiting order), in batches
        if n_blocks == I:  # a pool per datum
            paired = {f: v.reshape((I, width) + v.shape[1:]) for f, v in pre.items()}
            pre_lik = model.log_lik_table(state, data, paired, markers=order, paired=True)
        elif I <= 2 * n_blocks and sum(v.size for v in pre.values()) * 2 <= _PAIRED_MAX:
            # blocks of one or two data: each datum paired with its block's pool, in one
            # call instead of one per block (larger blocks are scored per block, where a
            # pool's rotations are evaluated once for the whole block)
            rows = np.repeat(np.arange(n_blocks), [b.size for b in blocks])[:, None] * width
            rows = rows + np.arange(width)
            paired = {f: v[rows] for f, v in pre.items()}
            pre_lik = model.log_lik_table(state, data, paired, markers=order, paired=True)
        elif implements(model, BlockTables):  # the blocks in one call
            pre_lik = model.log_lik_blocks(state, data, pre, order, ends)
        else:
            pre_lik = tables_per_block(model, state, data, pre, order, ends)
        first, choice = 0, -1  # (choice: the compiled loop's draw, -1 for none)
        compiled = self._compiled_loop()
        log_growth = math.log(state.growth)
        if compiled:
            # the compiled loop visits the data up to the first birth or death
            first, choice = visit_data(order, c, sweep.parents, sweep.counts, sweep.alive,
                                         lik, pre_parent[:width], pre_lik, log_m, log_growth,
                                         backend.generator(rng))
        first_block = int(np.searchsorted(ends, first, side="right")) - 1
        for b in range(first_block, n_blocks):
            block = blocks[b]
            parent, block_lik = pre_parent[:width], pre_lik[ends[b]:ends[b + 1]]
            drawn = {f: v[b * width:(b + 1) * width] for f, v in pre.items()}
            alive = sweep.alive
            if not alive[:K0 + 1].all():  # without the auxiliaries of nodes dead so far
                keep = alive[parent]
                parent, block_lik = parent[keep], block_lik[:, keep]
                drawn = {f: v[keep] for f, v in drawn.items()}
            pool = _AuxPool(model, sweep.state, data, rng, m, block, parent, drawn, block_lik)
            if alive.size > K0 + 1:  # and with fresh ones for the nodes born so far
                pool.extend(sweep.state, np.flatnonzero(alive[K0 + 1:]) + K0 + 1)
            # in the first block, the datum where the first compiled loop stopped is next
            pos, stopped = (first - ends[b], True) if b == first_block else (0, False)
            while pos < block.size:
                if compiled and not stopped:  # the compiled loop up to the next birth or death
                    n, choice = visit_data(block[pos:], c, sweep.parents, sweep.counts,
                                           sweep.alive, sweep.lik, pool.parent,
                                           pool.lik[pos:], log_m, log_growth,
                                           backend.generator(rng))
                    pos += n
                    if pos == block.size:
                        break
                # a birth or death in Python (the model draws and scores the new node's
                # parameters and auxiliaries)
                self._datum(block[pos], model, sweep, pool, log_m,
                            None if choice < 0 else choice)
                pos, choice, stopped = pos + 1, -1, False
        moved = np.flatnonzero(c != start)
        state = sweep.state.replace(indicators=c)
        if not sweep.alive.all():
            state = keep_nodes(model, state, sweep.alive)
        if moved.size:  # y redrawn for every datum that changed node
            state = model.sample_latents(state, data, moved, rng)
        return state, MoveInfo.single(self.name, I, moved.size)

    def _compiled_loop(self) -> bool:
        """Whether the compiled datum loop may run: compiled kernels in use and the
        exact tree weights of this class (a subclass may replace them)."""
        return (backend.compiled()
                and type(self).log_prior_weights is GibbsIndicators.log_prior_weights)

    def _datum(self, i, model, sweep, pool, log_m, choice=None) -> None:
        """The update of datum i's node, in ``sweep`` (changed in place); ``choice``: the
        draw already made by the compiled loop (the datum removed, no node dead)."""
        state, c, parents, counts, alive, lik = (sweep.state, sweep.c, sweep.parents,
                                                 sweep.counts, sweep.alive, sweep.lik)
        dead = None
        if choice is None:
            k = c[i]
            counts[k] -= 1
            if counts[k] == 0 and np.any(parents[alive] == k):
                counts[k] += 1  # internal singleton: stays put (docs/model.md section 1)
                return
            if counts[k] == 0:
                # leaf singleton: its node dies, its parameters take the place of one of
                # its parent's auxiliaries (chosen uniformly), and its own auxiliaries go
                alive[k] = False
                pool.drop_parents([k])
                dead = (pool.absorb(state, k, parents[k], lik[pool.markers, k]), k)
            existing, new = self.log_prior_weights(parents, counts, alive, state.growth)
            logits = np.concatenate([existing + lik[i], new[pool.parent] - log_m
                                     + pool.lik[pool.row[i]]])
            choice = (draw_index(logits, pool.rng.random()) if backend.compiled()
                      else _draw(logits, pool.rng))
        K_now = parents.size - 1
        if choice <= K_now:
            c[i] = choice
        else:
            j = choice - K_now - 1
            if dead is not None and j == dead[0]:
                alive[dead[1]] = True  # back into its own node
                c[i] = dead[1]
            else:
                chosen = {f: v[j][None] for f, v in pool.params.items()}
                state = add_nodes(model, state, [int(pool.parent[j])], chosen)
                parents = np.append(parents, pool.parent[j])
                counts = np.append(counts, 0)
                alive = np.append(alive, True)
                lik = np.concatenate([lik, model.log_lik_table(state, pool.data, chosen)],
                                     axis=1)
                c[i] = parents.size - 1
            # the chosen auxiliary is now a node's: its slot gets a fresh draw, and the
            # node gets auxiliary children of its own
            pool.refresh(state, j)
            pool.extend(state, [c[i]])
        counts[c[i]] += 1
        sweep.state, sweep.parents, sweep.counts, sweep.alive, sweep.lik = (
            state, parents, counts, alive, lik)


@dataclasses.dataclass
class _Sweep:
    """What one Gibbs sweep changes as it visits the data: the state (with nodes born in the
    sweep), the indicators ``c``, the live tree (``parents``, ``counts``, ``alive``; dead
    nodes keep their slot until the sweep ends) and the likelihood table ``lik`` (I, K+1)."""

    state: object
    c: np.ndarray
    parents: np.ndarray
    counts: np.ndarray
    alive: np.ndarray
    lik: np.ndarray


def _draw(logits, rng) -> int:
    """An index with probabilities proportional to exp(logits) (one uniform, as
    ``Generator.choice`` with ``p`` draws it)."""
    cdf = np.cumsum(np.exp(logits - logits.max()))
    return int(np.searchsorted(cdf / cdf[-1], rng.random(), side="right"))


class _AuxPool:
    """The auxiliary children of every potential parent while one block of data is visited
    (Favaro & Teh 2013, "ReUse"): ``m`` draws from G(. | phi_p) per live node p, with the log
    likelihood of each datum of the block under each. A slot is redrawn only when its
    parameters become a node's; a dying leaf's parameters replace a uniformly chosen
    auxiliary of its parent; a dead node's auxiliaries are dropped."""

    def __init__(self, model, state, data, rng, m, markers, parent, params, lik=None):
        self.model, self.data, self.rng, self.m = model, data, rng, m
        self.markers = np.asarray(markers)
        self.row = {int(i): r for r, i in enumerate(self.markers)}
        self.parent = np.asarray(parent, dtype=np.int64)
        self.params = dict(params)  # the caller's arrays, changed in place (used once)
        # C order throughout (a column selection is F-ordered): the compiled datum loop
        # takes the pool's likelihoods in one layout
        self.lik = np.array(self._lik(state, self.params) if lik is None else lik, order="C")

    def _lik(self, state, params):
        return self.model.log_lik_table(state, self.data, params, markers=self.markers)

    def extend(self, state, under):
        """Fresh auxiliaries for the nodes ``under``."""
        under = np.asarray(under, dtype=np.int64)
        if not under.size:
            return
        par = np.repeat(under, self.m)
        params = self.model.sample_base(state, par, self.rng)
        self.parent = np.concatenate([self.parent, par])
        self.params = {f: np.concatenate([self.params[f], params[f]]) for f in params}
        self.lik = np.concatenate([self.lik, self._lik(state, params)], axis=1)

    def refresh(self, state, j):
        """A fresh draw in slot j."""
        params = self.model.sample_base(state, self.parent[j:j + 1], self.rng)
        self._set(j, params, self._lik(state, params)[:, 0])

    def _set(self, j, params, lik):
        for f in self.params:
            self.params[f][j] = params[f][0]
        self.lik[:, j] = lik

    def absorb(self, state, k, parent, lik_k) -> int:
        """Node k's parameters into a uniformly chosen slot under ``parent``; the slot."""
        slots = np.flatnonzero(self.parent == parent)
        j = int(slots[self.rng.integers(slots.size)])
        self._set(j, {f: getattr(state, f)[k][None] for f in self.params}, lik_k)
        return j

    def drop_parents(self, nodes):
        """Drop the auxiliaries of ``nodes`` (dead: no longer potential parents)."""
        keep = ~_tree.in_group(self.parent, nodes)
        if not keep.all():
            self.parent = self.parent[keep]
            self.params = {f: v[keep] for f, v in self.params.items()}
            self.lik = np.ascontiguousarray(self.lik[:, keep])
