"""bnptree: stick-figure models with a nonparametric Bayesian prior over trees.

An exact implementation of Meeds, Ross, Zemel & Roweis (CVPR 2008); see docs/ and
MODEL.md for the model and its corrections to the paper.
"""

from . import moves
from .markers import MarkerData
from .models import StickFigureModel, StickHyperparameters, StickState
from .prior import TreePrior

__version__ = "0.1.0"

__all__ = [
    "MarkerData",
    "StickFigureModel",
    "StickHyperparameters",
    "StickState",
    "TreePrior",
    "__version__",
    "moves",
]
