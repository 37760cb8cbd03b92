"""Models of marker trajectories by name: what ``bnptree fit --model NAME`` builds."""

from __future__ import annotations

from .stick2d import StickFigureModel

__all__ = ["MARKER_MODELS", "make_model"]

MARKER_MODELS = {"stick2d": StickFigureModel}


def make_model(name: str, **options):
    """The marker model registered as ``name``, built with ``options``."""
    if name not in MARKER_MODELS:
        raise ValueError(f"unknown model {name!r}; models of marker data: "
                         f"{', '.join(MARKER_MODELS)}")
    return MARKER_MODELS[name](**options)
