"""Slice-sampling updates of a model's declared slice blocks (Neal 2003)."""

from __future__ import annotations

from ...core.distributions import slice_sample
from ..move import Move, MoveInfo
from ..registry import register

__all__ = ["Slice"]


@register("slice")
class Slice(Move):
    """One stepping-out-and-shrinkage slice update of every element of a slice block.

    Parameters
    ----------
    block : str
        A ``slice`` block of the model (the stick model's is ``"s_yh"``, sampled as
        ``u = log s_yh``; docs/model.md section 4).
    width : float, optional
        Initial interval width (default: the block's).
    max_steps : int
        Stepping-out limit.

    The info counts one proposal per element (the slice sampler always moves, so it accepts
    every proposal); ``last_evaluations`` holds the number of log-density evaluations of the
    latest step.
    """

    def __init__(self, block: str, width: float | None = None, max_steps: int = 32):
        if not isinstance(block, str):
            raise ValueError(f"block must be a block name, got {block!r}")
        if width is not None and not width > 0:
            raise ValueError(f"width must be positive, got {width}")
        self.block = block
        self.width = width
        self.max_steps = int(max_steps)
        self.name = block

    def step(self, state, model, data, rng):
        blocks = model.blocks()
        if self.block not in blocks or blocks[self.block].kind != "slice":
            slices = [n for n, b in blocks.items() if b.kind == "slice"]
            raise ValueError(f"{self.block!r} is not a slice block of {type(model).__name__}; "
                             f"its slice blocks: {', '.join(slices) or 'none'}")
        b = blocks[self.block]
        width = b.width if self.width is None else self.width
        n = evals = 0
        for e in list(b.elements(state)):
            logf = b.log_conditional(state, data, e)
            x1, _, ne = slice_sample(b.get(state, e), logf, rng, width=width,
                                     max_steps=self.max_steps, lower=b.lower, upper=b.upper)
            state = b.set(state, e, x1)
            n += 1
            evals += ne
        self.last_evaluations = evals
        return state, MoveInfo.single(self.name, n, n)

    def __repr__(self) -> str:
        return f"Slice({self.block!r})"
