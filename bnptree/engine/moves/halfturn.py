"""Half-turns: a stick turned half a turn about its own joint.

A stick can settle pointing backwards from its joint, its markers behind the joint at
negative local positions: the data are fitted as well as the right way round (turning the
stick by pi and negating its markers' local positions leaves every fitted position where
it was), only the prior of the local positions and the joints hung from its end disagree.
No continuous move crosses the half-turn, and while the stick points backwards its end is
nowhere near the joint of the stick that should hang from it, so re-attachments fail too.
This move proposes the half-turn itself, deterministically.
"""

from __future__ import annotations

from ...core.checks import check_int
from ..move import Move, MoveInfo, metropolis_accept
from ..protocols import HalfTurnable, implements
from ..registry import register

__all__ = ["HalfTurn"]


@register("half-turn")
class HalfTurn(Move):
    """Metropolis-Hastings half-turns of single sticks about their joints (docs/model.md
    section 7).

    Choose a non-root node k uniformly and propose ``model.half_turn(state, k)``
    (:class:`~bnptree.engine.protocols.HalfTurnable`: the stick turned by pi about its
    joint, its markers' local positions turned with it, so the data term is unchanged). The
    map is an involution with unit Jacobian and the reverse move chooses k with the same
    probability, so the acceptance ratio is the joint ratio. Models that are not
    HalfTurnable are left unchanged.

    Parameters
    ----------
    n_proposals : int
        Proposals per step.
    """

    def __init__(self, n_proposals: int = 1):
        self.n_proposals = check_int("n_proposals", n_proposals)

    def __repr__(self) -> str:
        return f"HalfTurn(n_proposals={self.n_proposals})"

    def step(self, state, model, data, rng):
        K = state.parents.size - 1
        if K == 0 or not implements(model, HalfTurnable):
            return state, MoveInfo.single(self.name, 0, 0)
        n_acc = 0
        lp = model.log_joint(state, data)
        for _ in range(self.n_proposals):
            proposal = model.half_turn(state, 1 + int(rng.integers(K)))
            lp_new = model.log_joint(proposal, data)
            if metropolis_accept(lp_new - lp, rng):
                state, lp = proposal, lp_new
                n_acc += 1
        return state, MoveInfo.single(self.name, self.n_proposals, n_acc)
