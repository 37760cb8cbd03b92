"""bnptree: stick-figure models with a nonparametric Bayesian prior over trees.

An exact implementation of Meeds, Ross, Zemel & Roweis (CVPR 2008); docs/model.md has the
model and its corrections to the paper, docs/architecture.md the layout of the package.

``import bnptree`` is cheap; the first use of any public name loads the whole public
surface (every subpackage, and with it every built-in move's registration), so the command
line's ``--help`` does not wait for numerical libraries.
"""

import importlib

__version__ = "0.1.0"

_PUBLIC = {
    "GaussianTreeModel": "bnptree.models",
    "MarkerData": "bnptree.core.markers",
    "Mixture": "bnptree.engine.kernel",
    "PointData": "bnptree.models",
    "Repeat": "bnptree.engine.kernel",
    "Sequence": "bnptree.engine.kernel",
    "Sometimes": "bnptree.engine.kernel",
    "StickFigure3DModel": "bnptree.models",
    "StickFigureModel": "bnptree.models",
    "StickHyperparameters": "bnptree.models",
    "StickState": "bnptree.models",
    "Trace": "bnptree.sampling",
    "TreePrior": "bnptree.core.prior",
    "default_kernel": "bnptree.engine.schedule",
    "export_bvh": "bnptree.sampling",
    "load_trace": "bnptree.sampling",
    "parameter_kernel": "bnptree.engine.schedule",
    "resume": "bnptree.sampling",
    "sample": "bnptree.sampling",
}
_SUBPACKAGES = ("core", "data", "diagnostics", "engine", "models", "moves", "plot", "sampling")

__all__ = sorted([*_PUBLIC, *_SUBPACKAGES, "__version__"])


def _load_all() -> None:
    """Import every subpackage and bind the public names (once)."""
    for sub in _SUBPACKAGES:
        globals()[sub] = importlib.import_module(f"{__name__}.{sub}")
    for name, module in _PUBLIC.items():
        globals()[name] = getattr(importlib.import_module(module), name)


def __getattr__(name):
    if name in _PUBLIC or name in _SUBPACKAGES:
        _load_all()
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return __all__
