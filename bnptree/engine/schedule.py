"""Schedules: the structure moves every model on the tree prior shares, and the entry points
``default_kernel(model)`` and ``parameter_kernel(model)`` (each model names its own
parameter moves and full schedule; :class:`~bnptree.engine.protocols.TreeModel`)."""

from __future__ import annotations

from .kernel import Sequence, Sometimes, as_move
from .protocols import Flippable, MovableAnchor, Reattachable, SplitMergeable, implements
from .registry import make

__all__ = ["default_kernel", "parameter_kernel", "structure_moves"]


def structure_moves(model) -> list:
    """The paper's structure moves (section 3.2.4) and one addition, each where the model
    has what it needs (docs/models.md): node indicators (Gibbs; every model); for
    :class:`~bnptree.engine.protocols.SplitMergeable` models split-merge and, on a quarter
    of the sweeps, a split-merge that also re-partitions a neighbouring node
    (:class:`~bnptree.engine.moves.NeighbourSplitMerge` with 5 launch scans; it takes chains
    out of local modes with shifted boundaries, docs/moves.md); for
    :class:`~bnptree.engine.protocols.Reattachable` models sub-tree moves; for
    :class:`~bnptree.engine.protocols.Flippable` ones a chain reversal
    (:class:`~bnptree.engine.moves.ChainReversal`), and when they learn the anchor
    (:class:`~bnptree.engine.protocols.MovableAnchor`) a re-rooting
    (:class:`~bnptree.engine.moves.ReRoot`): with the root free to move, the same figure
    hung from another joint is a local mode that no other move leaves."""
    structure = ["indicators"]
    if implements(model, SplitMergeable):
        structure += ["split-merge", Sometimes(make("split-merge-neighbour", n_scans=5), 0.25)]
    if implements(model, Reattachable):
        structure.append("subtree")
    if implements(model, Flippable):
        structure.append("reversal")
        if implements(model, MovableAnchor) and model.learns_anchor:
            structure.append("reroot")
    return [as_move(m) for m in structure]


def parameter_kernel(model) -> Sequence:
    """Every parameter move of the model for a fixed tree (``model.parameter_moves()``)."""
    return Sequence(*model.parameter_moves())


def default_kernel(model):
    """The model's full schedule (``model.default_kernel()``)."""
    return model.default_kernel()
