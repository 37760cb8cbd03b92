"""Gibbs sampling of node indicators: Neal (2000) Algorithm 8 on the tree (MODEL.md sec. 5).

For each datum i: remove it (an internal singleton stays put; a leaf singleton's node dies
and its parameters become one of its parent's auxiliary children); every potential parent p
(the root and every live node) gets ``n_aux`` auxiliary children drawn from G(. | phi_p),
each with prior weight ``lambda / (K + 1) * A(p) / n_aux``; existing nodes have the exact
weights ``(n_k + 1) N_k / (N_k + 1) A(rho_k)`` (MODEL.md section 1). The datum's node is drawn
with those weights times its likelihood with the datum latents integrated out. Datum latents
are redrawn for every datum that moved.

Node parameters do not change during a sweep, so the likelihood table of the existing nodes
and the auxiliary draws under them are computed in one batch; dead nodes keep their slot
until the end of the sweep, so labels stay fixed while it runs.
"""

from __future__ import annotations

import numpy as np

from .. import tree as _tree
from ..models.base import add_nodes, keep_nodes
from ..prior import TreePrior
from .base import Move, MoveInfo, register

__all__ = ["GibbsIndicators"]

WEIGHTS = ("exact", "paper")


def _take(params, idx):
    return {f: v[idx] for f, v in params.items()}


@register("indicators")
class GibbsIndicators(Move):
    """One Gibbs sweep over all node indicators (Algorithm 8 on the tree).

    Parameters
    ----------
    n_aux : int
        Auxiliary children per potential parent (Neal's m).
    weights : {"exact", "paper"}
        ``"paper"`` uses the paper's approximate prior weights (n_k, and lambda / (K + 1)
        per parent), which do not leave the tree prior invariant; it exists to show that the
        Geweke test catches it.

    The info counts, under ``indicators``, one proposal per datum and an acceptance for each
    datum that changed node.
    """

    name = "indicators"

    def __init__(self, n_aux: int = 2, weights: str = "exact"):
        if not isinstance(n_aux, int | np.integer) or n_aux < 1:
            raise ValueError(f"n_aux must be a positive integer, got {n_aux!r}")
        if weights not in WEIGHTS:
            raise ValueError(f"weights must be one of {WEIGHTS}, got {weights!r}")
        self.n_aux = int(n_aux)
        self.weights = weights

    def __repr__(self) -> str:
        return f"GibbsIndicators(n_aux={self.n_aux}, weights={self.weights!r})"

    def _log_weights(self, parents, counts, alive, growth):
        """Log prior weights (existing (K+1,), new-leaf per parent (K+1,)) on the live tree."""
        K = int(alive.sum()) - 1
        existing = np.full(parents.size, -np.inf)
        new = np.full(parents.size, -np.inf)
        live = np.flatnonzero(alive)
        if self.weights == "paper":
            existing[live[1:]] = np.log(counts[live[1:]])
            new[live] = np.log(growth) - np.log(K + 1.0)
            return existing, new
        return TreePrior(growth).reduced_weights(parents, counts, alive)

    def step(self, state, model, data, rng):
        m = self.n_aux
        I = state.indicators.size
        K0 = state.parents.size - 1
        c = np.array(state.indicators)
        parents = np.array(state.parents)
        counts = _tree.node_counts(c, K0 + 1)
        alive = np.ones(K0 + 1, dtype=bool)
        start = np.array(c)
        # batch: likelihood of every datum under every existing node, and auxiliaries under
        # every existing potential parent for every datum (fresh draws per datum)
        lik = np.zeros((I, K0 + 1))
        lik[:, 0] = -np.inf
        if K0:
            lik[:, 1:] = model.log_lik_table(state, data)
        aux_par = np.tile(np.repeat(np.arange(K0 + 1), m), I)
        aux = model.sample_base(state, aux_par, rng)
        aux = {f: v.reshape((I, (K0 + 1) * m) + v.shape[1:]) for f, v in aux.items()}
        aux_lik = model.log_lik_table(state, data, aux, paired=True)  # (I, (K0+1) m)
        order = rng.permutation(I)
        for i in order:
            k = c[i]
            counts[k] -= 1
            if counts[k] == 0 and np.any(parents[alive] == k):
                counts[k] += 1  # internal singleton: stays put (MODEL.md section 1)
                continue
            a_params = _take(aux, i)
            a_lik = aux_lik[i].copy()
            a_parent = np.repeat(np.arange(K0 + 1), m)
            dead_reuse = None
            if counts[k] == 0:
                alive[k] = False  # leaf singleton: its node dies, params become an auxiliary
                slot = int(np.flatnonzero(a_parent == parents[k])[0])
                for f in a_params:
                    a_params[f] = np.array(a_params[f])
                    a_params[f][slot] = getattr(state, f)[k]
                a_lik[slot] = lik[i, k]
                dead_reuse = (slot, k)
            K_now = parents.size - 1
            if K_now > K0:
                # auxiliaries under nodes created earlier in this sweep
                extra_par = np.repeat(np.arange(K0 + 1, K_now + 1), m)
                extra = model.sample_base(state, extra_par, rng)
                extra_lik = model.log_lik_table(state, data, extra, markers=[i])[0]
                a_params = {f: np.concatenate([a_params[f], extra[f]]) for f in a_params}
                a_lik = np.concatenate([a_lik, extra_lik])
                a_parent = np.concatenate([a_parent, extra_par])
            existing, new = self._log_weights(parents, counts, alive, state.growth)
            logits = np.concatenate([existing + lik[i], new[a_parent] - np.log(m) + a_lik])
            logits -= logits.max()
            prob = np.exp(logits)
            choice = int(rng.choice(prob.size, p=prob / prob.sum()))
            if choice <= K_now:
                c[i] = choice
            else:
                j = choice - K_now - 1
                if dead_reuse is not None and j == dead_reuse[0]:
                    alive[dead_reuse[1]] = True  # back into its own node
                    c[i] = dead_reuse[1]
                else:
                    p_new = int(a_parent[j])
                    chosen = {f: v[j][None] for f, v in a_params.items()}
                    state = add_nodes(model, state, [p_new], chosen)
                    parents = np.append(parents, p_new)
                    counts = np.append(counts, 0)
                    alive = np.append(alive, True)
                    lik = np.concatenate([lik, model.log_lik_table(state, data, chosen)], axis=1)
                    c[i] = parents.size - 1
            counts[c[i]] += 1
        moved = np.flatnonzero(c != start)
        state = state.replace(indicators=c)
        if not alive.all():
            state = keep_nodes(model, state, alive)
        if moved.size:  # y redrawn for every datum that changed node
            state = model.sample_latents(state, data, moved, rng)
        return state, MoveInfo.single(self.name, I, moved.size)
