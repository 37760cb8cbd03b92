"""Schedules: the structure moves every model on the tree prior shares, and the entry points
``default_kernel(model)`` and ``parameter_kernel(model)`` (each model names its own
parameter moves and full schedule; :class:`~bnptree.engine.protocols.TreeModel`)."""

from __future__ import annotations

from .kernel import Sequence, Sometimes, as_move
from .protocols import Flippable
from .registry import make

__all__ = ["default_kernel", "parameter_kernel", "structure_moves"]


def structure_moves(model) -> list:
    """The paper's structure moves (section 3.2.4) and one addition: node indicators
    (Gibbs), split-merge, on a quarter of the sweeps a split-merge that also re-partitions a
    neighbouring node (:class:`~bnptree.engine.moves.NeighbourSplitMerge` with 5 launch
    scans; it takes chains out of local modes with shifted boundaries, docs/moves.md), and
    sub-tree moves; for :class:`~bnptree.engine.protocols.Flippable` models a chain
    reversal follows (:class:`~bnptree.engine.moves.ChainReversal`)."""
    neighbour = Sometimes(make("split-merge-neighbour", n_scans=5), 0.25)
    structure = ["indicators", "split-merge", neighbour, "subtree"]
    if isinstance(model, Flippable):
        structure.append("reversal")
    return [as_move(m) for m in structure]


def parameter_kernel(model) -> Sequence:
    """Every parameter move of the model for a fixed tree (``model.parameter_moves()``)."""
    return Sequence(*model.parameter_moves())


def default_kernel(model):
    """The model's full schedule (``model.default_kernel()``)."""
    return model.default_kernel()
