"""What both stick models (2-D and 3-D) do with learned scales and a learned anchor
(docs/model.md section 8): their trace fields, blocks, moves, staged warm-up and the
anchor's part in chain reversal. A mixin over a model with ``hyper`` and
``default_kernel()``."""

from __future__ import annotations

import dataclasses
from functools import partial

import numpy as np

from ...engine.blocks import Block
from ...engine.kernel import Sequence
from . import attachment
from . import updates as U
from .moves import Anchor, Scales

__all__ = ["LearnedScaleAnchor"]


class LearnedScaleAnchor:
    """The scales omega, nu and the anchor T_0, each fixed or learned as ``hyper`` says."""

    @property
    def scalar_fields(self) -> tuple[str, ...]:
        """lambda, and the scales when they are learned."""
        return ("growth", "omega", "nu") if self.hyper.learns_scale else ("growth",)

    @property
    def learns_anchor(self) -> bool:
        """Whether the root's position is a state variable (docs/model.md section 8)."""
        return self.hyper.learns_anchor

    def carry_anchor(self, before, after, old_child: int, new_child: int):
        """``after`` with the anchor moved with the root's new child (chain reversal)."""
        return attachment.carry_anchor(self, before, after, old_child, new_child)

    def scale_anchor_blocks(self) -> dict[str, Block]:
        """The ``scales`` and ``anchor`` blocks (Gibbs; no-ops when fixed), bound to this
        model."""
        return {"scales": Block("scales", "conjugate", update=partial(U.update_scales, self)),
                "anchor": Block("anchor", "conjugate", update=partial(U.update_anchor, self))}

    def scale_anchor_moves(self) -> list:
        """The moves of the learned scales and anchor (none when both are fixed)."""
        return ([Scales()] if self.hyper.learns_scale else []) + (
            [Anchor()] if self.hyper.learns_anchor else [])

    def tempered(self, beta: float):
        """This model with its likelihood power multiplied by ``beta`` (docs/model.md
        section 8, "Tempered models")."""
        power = self.hyper.likelihood_power * float(beta)
        return type(self)(dataclasses.replace(self.hyper, likelihood_power=power),
                          missing=self.missing)

    def retemper(self, state, factor: float):
        """``state`` in the coordinates of the model whose power is ``factor`` times this
        one's (s_x = beta s: every noise precision times ``factor``), and the log Jacobian
        K log(factor) of that map."""
        s_x = np.array(state.s_x)
        s_x[1:] *= factor
        return state.replace(s_x=s_x), (state.parents.size - 1) * float(np.log(factor))

    def warmup_kernel(self) -> Sequence | None:
        """With learned scales, the default kernel without the scales move: ``sample``
        runs it for the first half of the warm-up, so that a first tree forms at the
        scales' data-derived start before they move (docs/model.md section 8); None with
        fixed scales."""
        if not self.hyper.learns_scale:
            return None
        return Sequence(*(m for m in self.default_kernel().moves if not isinstance(m, Scales)))
