"""Exact full-conditional updates of a model's declared blocks (MODEL.md section 4).

``Conjugate(block)`` is generic: it runs the block's exact conditional draw. Named shortcuts
register the stick-figure model's blocks under short names.
"""

from __future__ import annotations

from .base import Move, MoveInfo, register

__all__ = [
    "Conjugate",
    "Impute",
    "JointPrecisions",
    "LocalPositions",
    "NoisePrecisions",
    "Translations",
    "VerticalPrecisions",
]


def _block(model, name: str, kinds: tuple[str, ...]):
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
        b = _block(model, self.block, ("conjugate", "kernel"))
        state, n_prop, n_acc = b.update(state, data, rng)
        return state, MoveInfo.single(self.name, n_prop, n_acc)

    def __repr__(self) -> str:
        return f"Conjugate({self.block!r})"


class _NamedBlock(Conjugate):
    """A Conjugate move fixed to one block (subclasses set ``block_name``)."""

    block_name = ""

    def __init__(self):
        super().__init__(self.block_name)
        self.name = type(self).name  # report under the registry name

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


@register("y")
class LocalPositions(_NamedBlock):
    """y_i | x_i, phi: Gaussian, for every marker (MODEL.md section 4)."""

    block_name = "y"
    name = "y"


@register("translations")
class Translations(_NamedBlock):
    """T_k | rest, all frames at once, in depth-parity blocks (paper eqs. 15-17, exact form)."""

    block_name = "T"
    name = "translations"


@register("s_x")
class NoisePrecisions(_NamedBlock):
    """s_x,k | data: Gamma (MODEL.md section 4)."""

    block_name = "s_x"
    name = "s_x"


@register("s_yv")
class VerticalPrecisions(_NamedBlock):
    """s_yv,k | y: Gamma (MODEL.md section 4)."""

    block_name = "s_yv"
    name = "s_yv"


@register("s_T")
class JointPrecisions(_NamedBlock):
    """s_T,k | the children's joints: Gamma (MODEL.md section 4), the root included."""

    block_name = "s_T"
    name = "s_T"


@register("impute")
class Impute(_NamedBlock):
    """Unobserved x_if ~ N(R y_i + T, I / s_x) in ``missing="impute"`` mode (the paper)."""

    block_name = "x_missing"
    name = "impute"
