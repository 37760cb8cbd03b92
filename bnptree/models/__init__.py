"""Models on the tree prior."""

from .base import Block, Model
from .stickfigure import StickFigureModel, StickHyperparameters, StickState

__all__ = ["Block", "Model", "StickFigureModel", "StickHyperparameters", "StickState"]
