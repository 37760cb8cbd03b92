"""The generic moves: they work on any model through the protocols of
:mod:`bnptree.engine.protocols` (one small class a module)."""

from .conjugate import Conjugate, NamedBlock
from .growth import Growth
from .halfturn import HalfTurn
from .indicators import GibbsIndicators
from .reroot import ReRoot
from .reversal import ChainReversal
from .slice import Slice
from .splitmerge import SplitMerge, SplitMergeBase
from .splitmerge_neighbour import NeighbourSplitMerge
from .subtree import SubtreeMove

__all__ = [
    "ChainReversal",
    "Conjugate",
    "GibbsIndicators",
    "Growth",
    "HalfTurn",
    "NamedBlock",
    "NeighbourSplitMerge",
    "ReRoot",
    "Slice",
    "SplitMerge",
    "SplitMergeBase",
    "SubtreeMove",
]
