"""Kernel combinators: Sequence, Mixture, Repeat, Sometimes.

A combinator is itself a move (``step(state, model, data, rng) -> (state, MoveInfo)``), so
combinators nest (a closed algebra, like optax's ``chain``). The ``MoveInfo`` of a combinator
merges the counts of every move it ran, keyed by move name.
"""

from __future__ import annotations

import numpy as np

from ..core.checks import check_int
from .move import Move, MoveInfo
from .registry import make

__all__ = ["Mixture", "Repeat", "Sequence", "Sometimes", "as_move"]


def as_move(move):
    """A move object from a move or a registered move name; raises ValueError otherwise."""
    if isinstance(move, str):
        return make(move)
    if not callable(getattr(move, "step", None)):
        raise ValueError(f"{move!r} is not a move: it has no step(state, model, data, rng)")
    return move


class Sequence(Move):
    """Run moves one after the other (a deterministic scan).

    Examples
    --------
    >>> from bnptree import moves
    >>> kernel = Sequence(moves.Translations(), "rotations", Repeat("s_yh", 2))
    """

    def __init__(self, *moves):
        if len(moves) == 1 and isinstance(moves[0], list | tuple):
            moves = tuple(moves[0])
        if not moves:
            raise ValueError("Sequence needs at least one move")
        self.moves = tuple(as_move(m) for m in moves)

    def step(self, state, model, data, rng):
        infos = []
        for m in self.moves:
            state, i = m.step(state, model, data, rng)
            infos.append(i)
        return state, MoveInfo.combine(infos)

    def __repr__(self) -> str:
        return f"Sequence({', '.join(map(repr, self.moves))})"


class Mixture(Move):
    """Run one move per step, drawn with the given weights (as emcee's move mixtures).

    Parameters
    ----------
    pairs : list of (move, weight)
        Weights must be non-negative and not all zero; they are normalised.
    """

    def __init__(self, pairs):
        pairs = list(pairs)
        if not pairs:
            raise ValueError("Mixture needs at least one (move, weight) pair")
        try:
            moves, weights = zip(*pairs, strict=True)
        except (TypeError, ValueError):
            raise ValueError("Mixture takes a list of (move, weight) pairs") from None
        w = np.asarray(weights, dtype=float)
        if np.any(~np.isfinite(w)) or np.any(w < 0) or not w.sum() > 0:
            raise ValueError(f"Mixture weights must be non-negative and not all zero, got {w}")
        self.moves = tuple(as_move(m) for m in moves)
        self.weights = w / w.sum()

    def step(self, state, model, data, rng):
        j = int(rng.choice(len(self.moves), p=self.weights))
        state, info = self.moves[j].step(state, model, data, rng)
        return state, info if info is not None else MoveInfo()

    def __repr__(self) -> str:
        inner = ", ".join(f"({m!r}, {w:.3g})" for m, w in zip(self.moves, self.weights,
                                                               strict=True))
        return f"Mixture([{inner}])"


class Repeat(Move):
    """Run a move ``n`` times in a row."""

    def __init__(self, move, n: int):
        self.n = check_int("Repeat count", n)
        self.move = as_move(move)

    def step(self, state, model, data, rng):
        info = MoveInfo()
        for _ in range(self.n):
            state, i = self.move.step(state, model, data, rng)
            info = info.merge(i) if i is not None else info
        return state, info

    def __repr__(self) -> str:
        return f"Repeat({self.move!r}, {self.n})"


class Sometimes(Move):
    """Run a move with probability ``probability`` per step, else leave the state as it is.

    A mixture of the move and the identity, so it leaves whatever the move leaves invariant
    invariant; it spends an expensive move's time on a fraction of the sweeps.
    """

    def __init__(self, move, probability: float):
        p = float(probability)
        if not 0.0 < p <= 1.0:
            raise ValueError(f"Sometimes probability must be in (0, 1], got {probability!r}")
        self.move = as_move(move)
        self.probability = p

    def step(self, state, model, data, rng):
        if rng.random() >= self.probability:
            return state, MoveInfo()
        state, info = self.move.step(state, model, data, rng)
        return state, info if info is not None else MoveInfo()

    def __repr__(self) -> str:
        return f"Sometimes({self.move!r}, {self.probability:.3g})"
