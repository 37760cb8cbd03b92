"""Models on the tree prior, one package each; they reach the engine only through its
protocols (:mod:`bnptree.engine.protocols`)."""

from .gaussian import GaussianHyperparameters, GaussianTreeModel, GaussianTreeState, PointData
from .registry import MARKER_MODELS, make_model
from .stick2d import StickFigureModel, StickHyperparameters, StickState

__all__ = [
    "GaussianHyperparameters",
    "GaussianTreeModel",
    "GaussianTreeState",
    "MARKER_MODELS",
    "PointData",
    "StickFigureModel",
    "StickHyperparameters",
    "StickState",
    "make_model",
]
