"""Models of marker trajectories by name: what ``bnptree fit --model NAME`` builds (each
imported only when built)."""

from __future__ import annotations

import importlib

__all__ = ["MARKER_MODELS", "make_model"]

# name -> (module, factory): a class or a "Class.method" that builds the model
MARKER_MODELS = {
    "stick2d": ("bnptree.models.stick2d", "StickFigureModel"),
    # learned scales and anchor (docs/model.md section 8): for data in their own units
    "stick2d-free": ("bnptree.models.stick2d", "StickFigureModel.unit_free"),
    # the 3-D model (docs/model.md section 10): for recordings read with view="3d"
    "stick3d": ("bnptree.models.stick3d", "StickFigure3DModel"),
    "stick3d-free": ("bnptree.models.stick3d", "StickFigure3DModel.unit_free"),
}


def make_model(name: str, **options):
    """The marker model registered as ``name``, built with ``options``."""
    if name not in MARKER_MODELS:
        raise ValueError(f"unknown model {name!r}; models of marker data: "
                         f"{', '.join(MARKER_MODELS)}")
    module, path = MARKER_MODELS[name]
    factory = importlib.import_module(module)
    for part in path.split("."):
        factory = getattr(factory, part)
    return factory(**options)
