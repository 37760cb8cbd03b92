"""The model-generic engine: what a move is, the registry, the combinators, the protocols
models implement, and the generic moves (indicators, split-merge, sub-tree, reversal,
conjugate, slice, growth)."""

from . import moves  # noqa: F401  (registers the generic moves)
from .blocks import Block
from .defaults import ModelDefaults
from .kernel import Mixture, Repeat, Sequence, Sometimes, as_move
from .move import Move, MoveInfo, metropolis_accept
from .protocols import (
    Flippable,
    LaunchRefinable,
    LaunchVariants,
    MovableAnchor,
    Observations,
    Reattachable,
    Skeletal,
    SplitMergeable,
    TreeModel,
    VectorParameters,
)
from .registry import make, names, register, registered
from .schedule import default_kernel, parameter_kernel, structure_moves

__all__ = [
    "Block",
    "Flippable",
    "LaunchRefinable",
    "LaunchVariants",
    "Mixture",
    "ModelDefaults",
    "MovableAnchor",
    "Move",
    "MoveInfo",
    "Observations",
    "Reattachable",
    "Repeat",
    "Sequence",
    "Skeletal",
    "Sometimes",
    "SplitMergeable",
    "TreeModel",
    "VectorParameters",
    "as_move",
    "default_kernel",
    "make",
    "metropolis_accept",
    "names",
    "parameter_kernel",
    "register",
    "registered",
    "structure_moves",
]
