"""A second model on the tree prior: a Gaussian diffusion tree for points in R^D (hierarchical
clustering with a learned number of clusters and their hierarchy)."""

from .data import PointData
from .model import GaussianTreeModel
from .state import GaussianHyperparameters, GaussianTreeState

__all__ = ["GaussianHyperparameters", "GaussianTreeModel", "GaussianTreeState", "PointData"]
