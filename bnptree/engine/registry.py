"""The registry of named moves: ``register(name)``, ``make(name, **options)``, ``names()``.

Moves register themselves when their module is imported; ``import bnptree`` imports every
built-in move, generic (:mod:`bnptree.engine.moves`) and model-specific (each model's
``moves`` module).
"""

from __future__ import annotations

import inspect

__all__ = ["make", "names", "register", "registered"]

_REGISTRY: dict[str, type] = {}


def register(name: str):
    """Class decorator registering a move under ``name`` (usable in ``make`` and schedules)."""
    if not isinstance(name, str) or not name:
        raise ValueError("a move's registry name must be a non-empty string")

    def deco(cls):
        if not callable(getattr(cls, "step", None)):
            raise ValueError(f"{cls!r} has no step(state, model, data, rng) method")
        cls.name = name  # the registry name is the name its counts are reported under
        _REGISTRY[name] = cls
        return cls

    return deco


def names() -> list[str]:
    """The names of all registered moves, sorted."""
    return sorted(_REGISTRY)


def registered(name: str) -> type:
    """The move class registered under ``name``; ValueError listing the names otherwise."""
    if name not in _REGISTRY:
        raise ValueError(f"unknown move {name!r}; registered moves: {', '.join(names())}")
    return _REGISTRY[name]


def make(name: str, **options):
    """Build the registered move ``name`` with ``options``.

    Raises
    ------
    ValueError
        For an unknown name (listing the registered ones) or options the move does not
        take (listing the ones it does).
    """
    cls = registered(name)
    sig = inspect.signature(cls)
    params = sig.parameters
    takes_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())
    bad = [k for k in options if k not in params and not takes_any]
    if bad:
        allowed = [k for k, p in params.items()
                   if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
        raise ValueError(f"move {name!r} does not take option(s) {', '.join(bad)}; "
                         f"it takes: {', '.join(allowed) or 'no options'}")
    try:
        return cls(**options)
    except TypeError as exc:
        raise ValueError(f"bad options for move {name!r}: {exc}") from None
