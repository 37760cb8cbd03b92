"""Models of marker trajectories by name: what ``bnptree fit --model NAME`` builds (each
imported only when built)."""

from __future__ import annotations

import importlib

__all__ = ["MARKER_MODELS", "make_model"]

MARKER_MODELS = {"stick2d": ("bnptree.models.stick2d", "StickFigureModel")}


def make_model(name: str, **options):
    """The marker model registered as ``name``, built with ``options``."""
    if name not in MARKER_MODELS:
        raise ValueError(f"unknown model {name!r}; models of marker data: "
                         f"{', '.join(MARKER_MODELS)}")
    module, cls = MARKER_MODELS[name]
    return getattr(importlib.import_module(module), cls)(**options)
