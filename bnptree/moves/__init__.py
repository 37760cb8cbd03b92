"""Moves on the state: every one has ``step(state, model, data, rng) -> (state, MoveInfo)``."""

from . import (  # noqa: F401  (registers the built-ins)
    conjugate,
    growth,
    indicators,
    reversal,
    rotations,
    slice,
    splitmerge,
    splitmerge_neighbour,
    subtree,
)
from .base import Move, MoveInfo, make, names, register
from .conjugate import (
    Conjugate,
    Impute,
    JointPrecisions,
    LocalPositions,
    NoisePrecisions,
    Translations,
    VerticalPrecisions,
)
from .growth import Growth
from .indicators import GibbsIndicators
from .reversal import ChainReversal
from .rotations import Rotations
from .slice import LengthPrecisions, Slice
from .splitmerge import SplitMerge
from .splitmerge_neighbour import NeighbourSplitMerge
from .subtree import SubtreeMove

__all__ = [
    "ChainReversal",
    "Conjugate",
    "GibbsIndicators",
    "Growth",
    "Impute",
    "JointPrecisions",
    "LengthPrecisions",
    "LocalPositions",
    "Move",
    "MoveInfo",
    "NeighbourSplitMerge",
    "NoisePrecisions",
    "Rotations",
    "Slice",
    "SplitMerge",
    "SubtreeMove",
    "Translations",
    "VerticalPrecisions",
    "make",
    "names",
    "register",
]
