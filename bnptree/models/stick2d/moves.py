"""The stick model's parameter moves, registered under short names (docs/model.md section 4).

Each runs one of the model's declared blocks (:meth:`StickFigureModel.blocks`): exact Gibbs
draws of y, T and the Gamma precisions, the I0-corrected rotation update, slice sampling of
log s_yh, and the imputed observations in ``missing="impute"`` mode.
"""

from __future__ import annotations

import numpy as np

from ...core import backend
from ...engine.move import Move, MoveInfo
from ...engine.moves import NamedBlock, Slice
from ...engine.registry import register
from .conditionals import s_yh_log_conditional, theta_correction
from .hyper import rates
from .update_kernels import length_slice
from .updates import update_theta

__all__ = [
    "Impute",
    "JointPrecisions",
    "LengthPrecisions",
    "LocalPositions",
    "NoisePrecisions",
    "Rotations",
    "Scales",
    "Anchor",
    "Translations",
    "VerticalPrecisions",
]


@register("rotations")
class Rotations(Move):
    """theta_kf for every stick and frame (docs/model.md section 4).

    Eq. (19) draws theta_kf from vM(atan2(b, a), sqrt(a^2 + b^2)); under the normalised
    angle prior the exact conditional has the extra factor exp(g(theta)), so the draw is an
    independence proposal accepted with min(1, exp(g(new) - g(old))) (:meth:`log_correction`).
    Sites are updated in four vectorised blocks (depth parity x frame parity) that are
    conditionally independent.
    """

    def log_correction(self, model, theta, parents):
        """g(theta_kf) at every (node, frame)
        (:func:`~bnptree.models.stick2d.conditionals.theta_correction`)."""
        return theta_correction(model, theta, parents)

    def step(self, state, model, data, rng):
        # the exact g runs in the compiled kernel; an overridden g in the numpy code
        exact = type(self).log_correction is Rotations.log_correction
        state, n_prop, n_acc = update_theta(model, state, data, rng,
                                            log_correction=None if exact
                                            else self.log_correction)
        return state, MoveInfo.single(self.name, n_prop, n_acc)

    def __repr__(self) -> str:
        return "Rotations()"


@register("y")
class LocalPositions(NamedBlock):
    """y_i | x_i, phi: Gaussian, for every marker (docs/model.md section 4)."""

    block_name = "y"


@register("translations")
class Translations(NamedBlock):
    """T_k | rest, all frames at once, in depth-parity blocks (paper eqs. 15-17, exact form)."""

    block_name = "T"


@register("s_x")
class NoisePrecisions(NamedBlock):
    """s_x,k | data: Gamma (docs/model.md section 4)."""

    block_name = "s_x"


@register("s_yv")
class VerticalPrecisions(NamedBlock):
    """s_yv,k | y: Gamma (docs/model.md section 4)."""

    block_name = "s_yv"


@register("s_T")
class JointPrecisions(NamedBlock):
    """s_T,k | the children's joints: Gamma (docs/model.md section 4), the root included."""

    block_name = "s_T"


@register("scales")
class Scales(NamedBlock):
    """The learned scales omega and nu: Gamma conditionals (docs/model.md section 8)."""

    block_name = "scales"


@register("anchor")
class Anchor(NamedBlock):
    """The learned anchor T_0 (the root's position): Gaussian conditional (docs/model.md
    section 8)."""

    block_name = "anchor"


@register("impute")
class Impute(NamedBlock):
    """Unobserved x_if ~ N(R y_i + T, I / s_x) in ``missing="impute"`` mode (the paper)."""

    block_name = "x_missing"


@register("s_yh")
class LengthPrecisions(Slice):
    """s_yh (which sets each stick's length) by slice sampling on log s_yh (docs/model.md
    section 4)."""

    def __init__(self, width: float | None = None, max_steps: int = 32):
        super().__init__("s_yh", width=width, max_steps=max_steps)

    def step(self, state, model, data, rng):
        # the 2-D model's own conditional runs in the compiled kernel (the same draws)
        b = model.blocks().get(self.block)
        if not (backend.compiled() and b is not None
                and getattr(b.log_conditional, "func", None) is s_yh_log_conditional):
            return super().step(state, model, data, rng)
        h = model.hyper
        s_yh = np.array(state.s_yh, dtype=float)
        self.last_evaluations = int(length_slice(
            *backend.ints(state.parents, state.indicators),
            *backend.fields(state, ("theta", "T", "s_T", "y")), s_yh, float(h.a_syh),
            float(rates(h, state).s_yh), float(b.width if self.width is None else self.width),
            self.max_steps, backend.generator(rng)))
        n = state.parents.size - 1
        return state.replace(s_yh=s_yh), MoveInfo.single(self.name, n, n)

    def __repr__(self) -> str:
        return "LengthPrecisions()"
