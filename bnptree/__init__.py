"""bnptree: stick-figure models with a nonparametric Bayesian prior over trees.

An exact implementation of Meeds, Ross, Zemel & Roweis (CVPR 2008); see docs/ and
MODEL.md for the model and its corrections to the paper.
"""

from .prior import TreePrior

__version__ = "0.1.0"

__all__ = ["TreePrior", "__version__"]
