"""Models on the tree prior."""

from .base import Block, Model
from .gaussian import GaussianHyperparameters, GaussianTreeModel, GaussianTreeState, PointData
from .stickfigure import StickFigureModel, StickHyperparameters, StickState

__all__ = [
    "Block",
    "GaussianHyperparameters",
    "GaussianTreeModel",
    "GaussianTreeState",
    "Model",
    "PointData",
    "StickFigureModel",
    "StickHyperparameters",
    "StickState",
]
