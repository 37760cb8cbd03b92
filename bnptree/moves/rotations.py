"""The rotation update: paper eq. (19) as a proposal, made exact by the I0 correction."""

from __future__ import annotations

from .base import Move, MoveInfo, register

__all__ = ["Rotations"]


@register("rotations")
class Rotations(Move):
    """theta_kf for every stick and frame (MODEL.md section 4).

    Eq. (19) draws theta_kf from vM(atan2(b, a), sqrt(a^2 + b^2)); under the normalised
    angle prior the exact conditional has the extra factor exp(g(theta)), so the draw is an
    independence proposal accepted with min(1, exp(g(new) - g(old))). Sites are updated in
    four vectorised blocks (depth parity x frame parity) that are conditionally independent.

    Parameters
    ----------
    correction : bool
        ``False`` gives the paper's uncorrected update, which does *not* leave the joint
        invariant; it exists to show that the Geweke test catches it.
    """

    name = "rotations"

    def __init__(self, correction: bool = True):
        self.correction = bool(correction)

    def step(self, state, model, data, rng):
        from ..models.stick_updates import update_theta

        state, n_prop, n_acc = update_theta(model, state, data, rng, correction=self.correction)
        return state, MoveInfo.single(self.name, n_prop, n_acc)

    def __repr__(self) -> str:
        return f"Rotations(correction={self.correction})"
