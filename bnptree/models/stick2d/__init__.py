"""The paper's 2-D stick-figure model: state, hyperparameters, base distribution, likelihood,
conditionals, parameter moves, split-merge support, simulation and summaries."""

from . import moves
from .hyper import StickHyperparameters
from .model import MISSING_MODES, StickFigureModel
from .state import StickState, rotate, rotate_t, stick_lengths

__all__ = ["MISSING_MODES", "StickFigureModel", "StickHyperparameters", "StickState", "moves",
           "rotate", "rotate_t", "stick_lengths"]
