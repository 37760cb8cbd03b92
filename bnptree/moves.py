"""Every built-in move class in one namespace: the generic ones
(:mod:`bnptree.engine.moves`) and the stick model's parameter moves
(:mod:`bnptree.models.stick2d.moves`), with the registry's ``make``, ``names`` and
``register``."""

from .engine.move import Move, MoveInfo
from .engine.moves import (
    ChainReversal,
    Conjugate,
    GibbsIndicators,
    Growth,
    HalfTurn,
    NeighbourSplitMerge,
    ReRoot,
    Slice,
    SplitMerge,
    SubtreeMove,
)
from .engine.registry import make, names, register
from .models.stick2d.moves import (
    Anchor,
    Impute,
    JointPrecisions,
    LengthPrecisions,
    LocalPositions,
    NoisePrecisions,
    Rotations,
    Scales,
    Translations,
    VerticalPrecisions,
)

__all__ = [
    "ChainReversal",
    "Conjugate",
    "GibbsIndicators",
    "Growth",
    "HalfTurn",
    "Impute",
    "JointPrecisions",
    "LengthPrecisions",
    "LocalPositions",
    "Move",
    "MoveInfo",
    "NeighbourSplitMerge",
    "NoisePrecisions",
    "ReRoot",
    "Rotations",
    "Scales",
    "Anchor",
    "Slice",
    "SplitMerge",
    "SubtreeMove",
    "Translations",
    "VerticalPrecisions",
    "make",
    "names",
    "register",
]
