"""bnptree: stick-figure models with a nonparametric Bayesian prior over trees.

An exact implementation of Meeds, Ross, Zemel & Roweis (CVPR 2008); see docs/ and
MODEL.md for the model and its corrections to the paper.
"""

from . import moves
from .kernel import Mixture, Repeat, Sequence, Sometimes, default_kernel
from .markers import MarkerData
from .models import StickFigureModel, StickHyperparameters, StickState
from .prior import TreePrior
from .sampling import resume, sample
from .trace import Trace, load_trace

__version__ = "0.1.0"

__all__ = [
    "MarkerData",
    "Mixture",
    "Repeat",
    "Sequence",
    "Trace",
    "Sometimes",
    "default_kernel",
    "load_trace",
    "resume",
    "sample",
    "StickFigureModel",
    "StickHyperparameters",
    "StickState",
    "TreePrior",
    "__version__",
    "moves",
]
