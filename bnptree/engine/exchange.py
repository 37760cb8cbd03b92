"""Replica exchange across tempered copies of a model (parallel tempering).

A chain's extended state holds one state per rung of a ladder of likelihood powers
1 = beta_0 > beta_1 > ... > beta_(R-1); the target is the product of the tempered
posteriors, whose first factor is the model's own. Each rung is stepped by its tempered
model's kernel, and adjacent rungs (i, i + 1) propose to exchange their states, even pairs
on even steps and odd pairs on odd ones. A state moves from power beta_i to beta_j through
the model's ``retemper`` map (the stick models: s_x times beta_j / beta_i), so the swap's
log acceptance ratio is

    log pi_j(a') + log pi_i(b') - log pi_i(a) - log pi_j(b) + log J_a + log J_b,

pi_r the log joint of rung r's model, a' and b' the mapped states and J their Jacobians. In
untempered coordinates this is the familiar (beta_i - beta_j) (l_b - l_a), l the
untempered log likelihood (``tests/test_exchange.py`` checks the identity).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .move import metropolis_accept
from .protocols import Temperable, implements

__all__ = ["ExchangeInfo", "Ladder", "geometric_ladder", "swap_log_ratio", "swap_step"]


class Ladder(NamedTuple):
    """The rungs: likelihood powers ``betas`` (decreasing from 1) and their models."""

    betas: np.ndarray
    models: tuple


class ExchangeInfo(NamedTuple):
    """Swap proposals and acceptances per adjacent pair (R - 1,)."""

    proposed: np.ndarray
    accepted: np.ndarray


def geometric_ladder(model, n_rungs: int, beta_min: float) -> Ladder:
    """``n_rungs`` powers spaced geometrically from 1 down to ``beta_min``, and the model
    tempered at each (rung 0 is ``model`` itself)."""
    if not implements(model, Temperable):
        raise ValueError(f"{type(model).__name__} has no tempered copies (the Temperable "
                         "protocol: tempered(beta) and retemper(state, factor))")
    if not isinstance(n_rungs, int | np.integer) or n_rungs < 2:
        raise ValueError(f"a ladder needs at least 2 rungs, got {n_rungs!r}")
    if not 0 < beta_min < 1:
        raise ValueError(f"beta_min must lie in (0, 1), got {beta_min!r}")
    betas = np.geomspace(1.0, beta_min, int(n_rungs))
    return Ladder(betas, (model,) + tuple(model.tempered(float(b)) for b in betas[1:]))


def swap_log_ratio(ladder: Ladder, i: int, j: int, a, b, data):
    """The log acceptance ratio of exchanging state ``a`` (rung i) with ``b`` (rung j), and
    the two states as they would arrive (``a`` in rung j's coordinates, ``b`` in i's)."""
    f = ladder.betas[j] / ladder.betas[i]
    mi, mj = ladder.models[i], ladder.models[j]
    a2, log_ja = mi.retemper(a, f)
    b2, log_jb = mj.retemper(b, 1.0 / f)
    log_r = (mj.log_joint(a2, data) + mi.log_joint(b2, data)
             - mi.log_joint(a, data) - mj.log_joint(b, data) + log_ja + log_jb)
    return float(log_r), a2, b2


def swap_step(ladder: Ladder, states, data, rng, parity: int):
    """Propose to exchange the states of rungs (r, r + 1) for r = parity, parity + 2, ...;
    returns the new list of states and an :class:`ExchangeInfo`."""
    states = list(states)
    n = len(states)
    proposed = np.zeros(n - 1, dtype=np.int64)
    accepted = np.zeros(n - 1, dtype=np.int64)
    for r in range(int(parity) % 2, n - 1, 2):
        log_r, a2, b2 = swap_log_ratio(ladder, r, r + 1, states[r], states[r + 1], data)
        proposed[r] += 1
        if metropolis_accept(log_r, rng):
            states[r], states[r + 1] = b2, a2
            accepted[r] += 1
    return states, ExchangeInfo(proposed, accepted)
