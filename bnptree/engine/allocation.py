"""Compiled kernels of the generic structure moves: the restricted scan's allocation of free
data among a group of nodes with the exact tree-prior weights (the oracle is the loop over
:class:`~bnptree.engine.restricted.GroupPrior` in
:func:`~bnptree.engine.restricted.restricted_scan`)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..core.prior import subtree_counts
from ..core.rng_handle import as_generator

__all__ = ["allocate"]


@njit(cache=True)
def allocate(lik, free, c, nodes, parents, counts, rng, has_target, target_c):
    """Visit the data ``free`` in order; each leaves its node and joins one of ``nodes``
    with probability proportional to the exact tree-prior weight ``(n_k + 1)
    prod_j N_j / (N_j + 1)`` (j over k and its non-root ancestors, N the subtree counts)
    times ``exp(lik[n, m])``. Changes ``c`` and ``counts`` in place; returns log q. With
    ``has_target`` the choices are ``target_c``'s."""
    rng = as_generator(rng)
    K1 = parents.size
    G = nodes.size
    N = subtree_counts(parents, counts)
    position = np.full(K1, -1)
    for m in range(G):
        position[nodes[m]] = m
    w = np.empty(G)
    logq = 0.0
    for n in range(free.size):
        i = free[n]
        k = c[i]
        counts[k] -= 1
        j = k
        while j > 0:
            N[j] -= 1.0
            j = parents[j]
        top = -math.inf
        for m in range(G):
            k = nodes[m]
            if N[k] == 0.0:
                w[m] = -math.inf
            else:
                v = math.log(counts[k] + 1.0)
                j = k
                while j > 0:
                    if N[j] > 0.0:
                        v += math.log(N[j]) - math.log1p(N[j])
                    j = parents[j]
                w[m] = v + lik[n, m]
            top = max(top, w[m])
        total = 0.0
        for m in range(G):
            total += math.exp(w[m] - top)
        norm = top + math.log(total)
        if has_target:
            choice = position[target_c[i]]
        else:
            u = rng.random()
            choice = 0
            cum = math.exp(w[0] - norm)
            while choice < G - 1 and u >= cum:
                choice += 1
                cum += math.exp(w[choice] - norm)
        logq += w[choice] - norm
        k = nodes[choice]
        c[i] = k
        counts[k] += 1
        j = k
        while j > 0:
            N[j] += 1.0
            j = parents[j]
    return logq
