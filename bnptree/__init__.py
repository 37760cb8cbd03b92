"""bnptree: stick-figure models with a nonparametric Bayesian prior over trees.

An exact implementation of Meeds, Ross, Zemel & Roweis (CVPR 2008); docs/model.md has the
model and its corrections to the paper, docs/architecture.md the layout of the package.
"""

from . import data, diagnostics, engine, models, moves, plot
from .core.markers import MarkerData
from .core.prior import TreePrior
from .engine.kernel import Mixture, Repeat, Sequence, Sometimes
from .engine.schedule import default_kernel, parameter_kernel
from .models import (
    GaussianTreeModel,
    PointData,
    StickFigureModel,
    StickHyperparameters,
    StickState,
)
from .sampling import Trace, load_trace, resume, sample

__version__ = "0.1.0"

__all__ = [
    "GaussianTreeModel",
    "MarkerData",
    "Mixture",
    "PointData",
    "Repeat",
    "Sequence",
    "Sometimes",
    "StickFigureModel",
    "StickHyperparameters",
    "StickState",
    "Trace",
    "TreePrior",
    "__version__",
    "data",
    "default_kernel",
    "diagnostics",
    "engine",
    "load_trace",
    "models",
    "moves",
    "parameter_kernel",
    "plot",
    "resume",
    "sample",
]
