"""Moves on the state: every one has ``step(state, model, data, rng) -> (state, MoveInfo)``."""

from . import conjugate, growth, rotations, slice  # noqa: F401  (register the built-ins)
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
from .rotations import Rotations
from .slice import LengthPrecisions, Slice

__all__ = [
    "Conjugate",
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
    "Translations",
    "VerticalPrecisions",
    "make",
    "names",
    "register",
]
