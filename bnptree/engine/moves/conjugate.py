"""Exact full-conditional updates of a model's declared blocks (a Gibbs step each).

``Conjugate(block)`` runs the block's exact conditional draw; models name their own
shortcuts (e.g. the stick model's ``translations``).
"""

from __future__ import annotations

from ..move import Move, MoveInfo
from ..registry import register

__all__ = ["Conjugate", "NamedBlock", "block_of"]


def block_of(model, name: str, kinds: tuple[str, ...]):
    blocks = model.blocks()
    if name not in blocks:
        raise ValueError(f"model {type(model).__name__} has no block {name!r}; "
                         f"it declares: {', '.join(blocks)}")
    b = blocks[name]
    if b.kind not in kinds:
        raise ValueError(f"block {name!r} is a {b.kind} block, not {' or '.join(kinds)}")
    return b


@register("conjugate")
class Conjugate(Move):
    """Draw a declared block from its exact full conditional (a Gibbs step).

    Parameters
    ----------
    block : str
        The name of a ``conjugate`` (or ``kernel``) block of the model, e.g. ``"T"``.

    Examples
    --------
    >>> import numpy as np
    >>> from bnptree import StickFigureModel
    >>> from bnptree.engine.moves import Conjugate
    >>> model = StickFigureModel()
    >>> state, data = model.sample_prior(5, 3, np.random.default_rng(0))
    >>> state, info = Conjugate("s_x").step(state, model, data, np.random.default_rng(1))
    """

    def __init__(self, block: str):
        if not isinstance(block, str):
            raise ValueError(f"block must be a block name, got {block!r}")
        self.block = block
        self.name = block

    def step(self, state, model, data, rng):
        b = block_of(model, self.block, ("conjugate", "kernel"))
        state, n_prop, n_acc = b.update(state, data, rng)
        return state, MoveInfo.single(self.name, n_prop, n_acc)

    def __repr__(self) -> str:
        return f"Conjugate({self.block!r})"


class NamedBlock(Conjugate):
    """A Conjugate move fixed to one block, reported under its registry name (subclasses
    set ``block_name``)."""

    block_name = ""

    def __init__(self):
        super().__init__(self.block_name)
        self.name = type(self).name  # report under the registry name

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"
