"""Kernel combinators: Sequence, Mixture, Repeat, Sometimes, and the default schedule.

A combinator is itself a move (``step(state, model, data, rng) -> (state, MoveInfo)``), so
combinators nest (a closed algebra, like optax's ``chain``). The ``MoveInfo`` of a combinator
merges the counts of every move it ran, keyed by move name.
"""

from __future__ import annotations

import numpy as np

from .moves.base import Move, MoveInfo, make
from .utils import check_int

__all__ = ["Mixture", "Repeat", "Sequence", "Sometimes", "as_move", "default_kernel",
           "parameter_kernel"]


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

    name = "sequence"

    def __init__(self, *moves):
        if len(moves) == 1 and isinstance(moves[0], list | tuple):
            moves = tuple(moves[0])
        if not moves:
            raise ValueError("Sequence needs at least one move")
        self.moves = tuple(as_move(m) for m in moves)

    def step(self, state, model, data, rng):
        info = MoveInfo()
        for m in self.moves:
            state, i = m.step(state, model, data, rng)
            info = info.merge(i) if i is not None else info
        return state, info

    def __repr__(self) -> str:
        return f"Sequence({', '.join(map(repr, self.moves))})"


class Mixture(Move):
    """Run one move per step, drawn with the given weights (as emcee's move mixtures).

    Parameters
    ----------
    pairs : list of (move, weight)
        Weights must be non-negative and not all zero; they are normalised.
    """

    name = "mixture"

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

    name = "repeat"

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

    name = "sometimes"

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


PARAMETER_MOVES = ("y", "translations", "rotations", "s_x", "s_yv", "s_T", "s_yh", "growth")


def parameter_kernel(model) -> Sequence:
    """Every parameter move of the model, in the paper's order (section 3.2.4), tree fixed:
    local positions, translations, rotations, precisions, lengths, lambda (and imputed
    observations first in ``missing="impute"`` mode). A model may declare its own list
    (``model.parameter_moves()``)."""
    if hasattr(model, "parameter_moves"):
        return Sequence(*model.parameter_moves())
    names = list(PARAMETER_MOVES)
    if getattr(model, "missing", None) == "impute":
        names.insert(0, "impute")
    return Sequence(*names)


def default_kernel(model) -> Sequence:
    """The paper's schedule (section 3.2.4) and one addition: node indicators (Gibbs),
    split-merge, on a quarter of the sweeps a split-merge that also re-partitions a
    neighbouring node (:class:`bnptree.moves.NeighbourSplitMerge` with 5 launch scans; it
    takes chains out of local modes with shifted boundaries, docs/moves.md), sub-tree moves,
    then every parameter move (:func:`parameter_kernel`). For models that can turn a node
    end for end (``flip_node``), a chain reversal follows the sub-tree move
    (:class:`bnptree.moves.ChainReversal`)."""
    neighbour = Sometimes(make("split-merge-neighbour", n_scans=5), 0.25)
    structure = ["indicators", "split-merge", neighbour, "subtree"]
    if hasattr(model, "flip_node"):
        structure.append("reversal")
    return Sequence(*structure, *parameter_kernel(model).moves)
