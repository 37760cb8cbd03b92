"""The growth parameter lambda (Escobar & West 1995; docs/model.md sections 1 and 4)."""

from __future__ import annotations

from ..move import Move, MoveInfo
from ..registry import register

__all__ = ["Growth"]


@register("growth")
class Growth(Move):
    """lambda | K by the Escobar-West auxiliary-variable update (when the model has a
    ``growth`` block that updates it; with no growth prior lambda stays fixed)."""

    def step(self, state, model, data, rng):
        blocks = model.blocks()
        if "growth" not in blocks:
            return state, MoveInfo.single(self.name, 0, 0)
        state, n_prop, n_acc = blocks["growth"].update(state, data, rng)
        return state, MoveInfo.single(self.name, n_prop, n_acc)
