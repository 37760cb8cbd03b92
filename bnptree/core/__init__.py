"""The bottom layer: trees as arrays, the tree prior, distributions, the marker data every
layer shares, and argument checks. Nothing here imports another bnptree layer."""

from . import distributions, tree
from .markers import MarkerData
from .prior import TreePrior

__all__ = ["MarkerData", "TreePrior", "distributions", "tree"]
