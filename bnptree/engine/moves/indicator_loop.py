"""The indicator sweep's datum loop as a compiled kernel (numba), up to the next datum
whose update makes or removes a node.

:meth:`.indicators.GibbsIndicators.step` runs it and hands the datum it stops at to its
Python loop (the kernel's oracle: same draws from the same Generator), which does what
needs the model: a leaf singleton whose node would die, or a draw that picks an
auxiliary; then it runs the kernel again from the next datum.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ...core.prior import reduced_log_weights
from ...core.rng_handle import as_generator, handle

__all__ = ["draw_index", "visit_data", "warm_up"]


@njit(cache=True)
def draw_index(logits, u):
    """The index with probabilities proportional to ``exp(logits)`` that the uniform ``u``
    picks (:func:`.indicators._draw` is its oracle)."""
    cdf = np.cumsum(np.exp(logits - logits.max()))
    return int(np.searchsorted(cdf / cdf[-1], u, side="right"))


@njit(cache=True)
def visit_data(order, c, parents, counts, alive, lik, pool_parent, pool_lik, log_m,
                 log_growth, rng):
    """Visit the data in ``order``, datum ``order[b]`` against its pool of auxiliaries (its
    log likelihoods: row b of ``pool_lik``; their parents: ``pool_parent``, the same for
    every pool), updating ``c`` and ``counts`` in place, until one needs the model.

    Returns ``(b, choice)``: ``b == order.size`` when every datum was visited; otherwise
    ``order[b]`` is next and untouched, with ``choice = -1`` when its node would die
    (nothing drawn), or with its removal done and the auxiliary ``choice`` drawn (an index
    into ``[existing nodes, pool]``, one uniform from ``rng``, as
    :func:`.indicators._draw`).
    """
    rng = as_generator(rng)
    K1 = parents.size
    width = pool_parent.size
    logits = np.empty(K1 + width)
    for b in range(order.size):
        i = order[b]
        k = c[i]
        if counts[k] == 1:
            internal = False
            for j in range(K1):
                if alive[j] and parents[j] == k:
                    internal = True
                    break
            if internal:
                continue  # an internal singleton stays put
            return b, -1
        counts[k] -= 1
        existing, new = reduced_log_weights(parents, counts, alive, log_growth)
        for j in range(K1):
            logits[j] = existing[j] + lik[i, j]
        for j in range(width):
            logits[K1 + j] = new[pool_parent[j]] - log_m + pool_lik[b, j]
        choice = draw_index(logits, rng.random())
        if choice >= K1:
            return b, choice
        c[i] = choice
        counts[choice] += 1
    return order.size, -1


def warm_up() -> None:
    """Compile :func:`visit_data` and :func:`draw_index` (or load them from the on-disk
    cache) with a run's argument types, on a one-datum toy sweep (scratch Generator)."""
    draw_index(np.zeros(2), 0.5)
    lik = np.array([[-np.inf, 0.0]])
    visit_data(np.zeros(1, dtype=np.int64), np.ones(1, dtype=np.int64),
                 np.array([-1, 0]), np.array([0, 2]), np.ones(2, dtype=bool), lik,
                 np.zeros(2, dtype=np.int64), np.zeros((1, 2)), 0.0, 0.0,
                 handle(np.random.default_rng(0)))
