"""The 3-D model's own move: the rotations (docs/model.md section 10). Its other parameter
moves are the stick model's, which run the blocks of the same names."""

from __future__ import annotations

from ...engine.move import Move, MoveInfo
from ...engine.registry import register
from .conditionals import rotation_correction
from .updates import update_R

__all__ = ["Rotations3D"]


@register("rotations-3d")
class Rotations3D(Move):
    """R_kf for every stick and frame: proposed from the matrix Fisher MF(A_kf) and accepted
    with min(1, exp(g(new) - g(old))) (:meth:`log_correction`), in depth-parity x
    frame-parity blocks."""

    def log_correction(self, model, R, parents, rows, cols):
        """g(R_kf) at the sites ``rows`` x ``cols``
        (:func:`~bnptree.models.stick3d.conditionals.rotation_correction`)."""
        return rotation_correction(model, R, parents, rows, cols)

    def step(self, state, model, data, rng):
        # the exact g as the function itself, so that update_R can run its compiled kernel
        # (a subclass that replaces log_correction runs the numpy loop with its own g)
        own = type(self).log_correction is not Rotations3D.log_correction
        state, n_prop, n_acc = update_R(model, state, data, rng,
                                        self.log_correction if own else rotation_correction)
        return state, MoveInfo.single(self.name, n_prop, n_acc)

    def __repr__(self) -> str:
        return "Rotations3D()"
