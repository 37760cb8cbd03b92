"""Moves on the state: every one has ``step(state, model, data, rng) -> (state, MoveInfo)``."""

from . import conjugate, growth, indicators, rotations, slice, splitmerge, subtree  # noqa: F401  (registers the built-ins)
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
from .rotations import Rotations
from .slice import LengthPrecisions, Slice
from .splitmerge import SplitMerge
from .subtree import SubtreeMove

__all__ = [
    "Conjugate",
    "GibbsIndicators",
    "Growth",
    "Impute",
    "JointPrecisions",
    "LengthPrecisions",
    "LocalPositions",
    "Move",
    "MoveInfo",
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
