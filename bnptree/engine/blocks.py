"""Parameter blocks: how a model declares its parameter updates to the generic moves
(:class:`~bnptree.engine.moves.Conjugate`, :class:`~bnptree.engine.moves.Slice`)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

__all__ = ["Block", "DeclaredBlocks"]


@dataclasses.dataclass(frozen=True)
class Block:
    """A parameter block a model exposes to generic moves.

    Attributes
    ----------
    name : str
        The block's name (e.g. ``"T"``).
    kind : {"conjugate", "mh", "slice", "kernel"}
        ``conjugate``: ``update`` draws from the exact full conditional, and ``log_density``
        (when given) evaluates that draw's density; ``mh``: ``update`` is a
        Metropolis-Hastings update that reports its proposals and acceptances; ``slice``:
        ``elements``/``log_conditional``/``get``/``set`` describe scalar targets for a slice
        sampler; ``kernel``: any other invariant update (e.g. auxiliary-variable schemes).
    update : callable
        ``update(state, data, rng) -> (state, n_proposed, n_accepted)`` for conjugate, mh
        and kernel blocks.
    elements, log_conditional, get, set : callables
        For slice blocks: ``elements(state)`` lists the scalar sites,
        ``log_conditional(state, data, e)`` returns a function of the site's value (its
        unnormalised log full conditional), ``get(state, e)`` and ``set(state, e, v)`` read
        and write it. ``lower``/``upper``/``width`` configure the slice sampler.
    log_density : callable, optional
        ``log_density(new_state, old_state, data)`` for conjugate blocks.
    """

    name: str
    kind: str
    update: Any = None
    elements: Any = None
    log_conditional: Any = None
    get: Any = None
    set: Any = None
    log_density: Any = None
    lower: float = -np.inf
    upper: float = np.inf
    width: float = 1.0

    def __post_init__(self):
        if self.kind not in ("conjugate", "mh", "slice", "kernel"):
            raise ValueError(f"unknown block kind {self.kind!r}")
        if self.kind == "slice":
            missing = [f for f in ("elements", "log_conditional", "get", "set")
                       if getattr(self, f) is None]
            if missing:
                raise ValueError(f"slice block {self.name!r} needs {', '.join(missing)}")
        elif self.update is None:
            raise ValueError(f"{self.kind} block {self.name!r} needs an update function")


class DeclaredBlocks:
    """A model's ``blocks()`` from its ``_declare_blocks()``, built on the first call and
    handed out as copies (the parameter moves look them up at every step); pickles leave
    them out (a copy declares its own, bound to itself)."""

    _blocks = None

    def blocks(self) -> dict[str, Block]:
        """The parameter blocks, each bound to this model."""
        if self._blocks is None:
            self._blocks = self._declare_blocks()
        return dict(self._blocks)

    def _declare_blocks(self) -> dict[str, Block]:  # pragma: no cover - abstract
        raise NotImplementedError

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "_blocks"}
