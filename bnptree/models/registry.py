"""Models of marker trajectories by name: what ``bnptree fit --model NAME`` builds (each
imported only when built)."""

from __future__ import annotations

import importlib

__all__ = ["MARKER_MODELS", "make_model"]

# name -> (module, factory): a class or a "Class.method" that builds the model
MARKER_MODELS = {
    # learned scales and anchor (docs/model.md section 8): data in any units
    "stick2d": ("bnptree.models.stick2d", "StickFigureModel"),
    # the paper's fixed scales and root at the origin: data in the paper's units
    "stick2d-paper": ("bnptree.models.stick2d", "StickFigureModel.paper"),
    # the 3-D model (docs/model.md section 10): for recordings read with view="3d"
    "stick3d": ("bnptree.models.stick3d", "StickFigure3DModel"),
    "stick3d-paper": ("bnptree.models.stick3d", "StickFigure3DModel.paper"),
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
