"""Models on the tree prior, one package each; they reach the engine only through its
protocols (:mod:`bnptree.engine.protocols`). The packages are imported on first use."""

import importlib

from .registry import MARKER_MODELS, make_model

_NAMES = {
    "GaussianHyperparameters": "gaussian",
    "GaussianTreeModel": "gaussian",
    "GaussianTreeState": "gaussian",
    "PointData": "gaussian",
    "StickFigure3DModel": "stick3d",
    "StickFigureModel": "stick2d",
    "StickHyperparameters": "stick2d",
    "StickState": "stick2d",
}

__all__ = ["GaussianHyperparameters", "GaussianTreeModel", "GaussianTreeState", "MARKER_MODELS",
           "PointData", "StickFigure3DModel", "StickFigureModel", "StickHyperparameters",
           "StickState", "make_model"]


def __getattr__(name):
    if name in _NAMES:
        return getattr(importlib.import_module(f"{__name__}.{_NAMES[name]}"), name)
    if name in ("gaussian", "stick2d", "stick3d"):
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
