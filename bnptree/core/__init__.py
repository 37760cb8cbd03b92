"""The bottom layer: trees as arrays, the tree prior, distributions, the marker data every
layer shares, and argument checks. Nothing here imports another bnptree layer.

Its modules are imported on first use (``bnptree.core.tree`` and the others), so that
``MarkerData`` does not wait for scipy."""

import importlib

_MODULES = ("backend", "checks", "distributions", "markers", "matrix_fisher", "prior",
            "rotations", "skeleton", "special", "state", "tree", "vonmises")
_NAMES = {"MarkerData": "markers", "Skeleton": "skeleton", "TreePrior": "prior"}

__all__ = sorted([*_MODULES, *_NAMES])


def __getattr__(name):
    if name in _MODULES:
        return importlib.import_module(f"{__name__}.{name}")
    if name in _NAMES:
        return getattr(importlib.import_module(f"{__name__}.{_NAMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
