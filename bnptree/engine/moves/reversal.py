"""Chain reversal: turn a path of sticks that hangs from the root upside down.

A stick figure grown from the wrong end (the root's child at the free end of a limb, the
limb's real base at the bottom of the chain) is a poor local mode that single re-attachments
cannot leave: every stick of the path would have to flip and re-attach at once. This move
does exactly that, deterministically, so it needs no proposal density.
"""

from __future__ import annotations

import numpy as np

from ...core import tree as _tree
from ...core.checks import check_int
from ..move import Move, MoveInfo, metropolis_accept
from ..protocols import Flippable, MovableAnchor, implements
from ..registry import register

__all__ = ["ChainReversal", "PathFlipMove"]


def reverse_path(parents, path) -> np.ndarray:
    """Parents with ``path`` (a root child first, then descendants, each the parent of the
    next) hung from the root in reverse order; subtrees off the path keep their parents."""
    p = np.array(parents)
    path = [int(v) for v in path]
    p[path[-1]] = p[path[0]]
    for upper, lower in zip(path[:-1], path[1:], strict=True):
        p[upper] = lower
    return p


def reverse_chain(model, state, path, carry: bool = False):
    """The state with ``path`` re-hung in reverse (:func:`reverse_path`) and every stick on
    it turned end for end (``model.flip_node``): the move's deterministic map. With
    ``carry`` the anchor moves with the path's first joint (``model.carry_anchor``): by the
    new root child's mean joint minus the old one's, which the reverse map undoes."""
    out = state.replace(parents=reverse_path(state.parents, path))
    for u in path:
        out = model.flip_node(out, int(u))
    if carry:
        out = model.carry_anchor(state, out, int(path[0]), int(path[-1]))
    return out


def carry_probability(model, n_root_children: int) -> float:
    """How often a reversal takes a learned anchor along: always when the path's root child
    is the root's only child, else half the time (the root's number of children is the
    same after the move, so the reverse move uses the same probability); never when the
    anchor is fixed."""
    if not (implements(model, MovableAnchor) and model.learns_anchor):
        return 0.0
    return 1.0 if n_root_children == 1 else 0.5


class PathFlipMove(Move):
    """Metropolis-Hastings with a deterministic map along a path of sticks (the chain
    reversal, :class:`~bnptree.engine.moves.ReRoot`): ``choose`` picks the path and whether
    the anchor is carried, ``reverse`` is the map (an involution with unit Jacobian), and
    the acceptance ratio is the joint ratio times ``log_choice_ratio`` (0 where the reverse
    move makes the same choices with the same probabilities). Models that are not
    Flippable are left unchanged."""

    def __init__(self, n_proposals: int = 1):
        self.n_proposals = check_int("n_proposals", n_proposals)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n_proposals={self.n_proposals})"

    def choose(self, state, model, rng) -> tuple[list[int], bool]:
        """``(path, carry)``: the path, a root child first, and whether the anchor moves."""
        raise NotImplementedError

    def reverse(self, model, state, path, carry: bool):
        """The move's deterministic map."""
        raise NotImplementedError

    def log_choice_ratio(self, state, proposal, path) -> float:
        """log q(reverse choice) - log q(forward choice)."""
        return 0.0

    def step(self, state, model, data, rng):
        if not implements(model, Flippable):
            return state, MoveInfo.single(self.name, 0, 0)
        n_prop = n_acc = 0
        lp = None
        for _ in range(self.n_proposals):
            if not np.any(state.parents == 0):
                break
            path, carry = self.choose(state, model, rng)
            proposal = self.reverse(model, state, path, carry)
            if lp is None:
                lp = model.log_joint(state, data)
            lp_new = model.log_joint(proposal, data)
            n_prop += 1
            if metropolis_accept(lp_new - lp + self.log_choice_ratio(state, proposal, path),
                                 rng):
                state, lp = proposal, lp_new
                n_acc += 1
        return state, MoveInfo.single(self.name, n_prop, n_acc)


@register("reversal")
class ChainReversal(PathFlipMove):
    """Metropolis-Hastings reversal of a root-anchored path (docs/model.md section 7,
    extended).

    Choose a root child r uniformly and a node v uniformly from r's subtree (v = r is a
    pure flip of r); the path r -> ... -> v is re-hung from the root in reverse order
    (v under the root, each node under its old child) and every stick on it is turned end
    for end with the model's ``flip_node`` (:class:`~bnptree.engine.protocols.Flippable`).
    Off-path subtrees keep their parents. The map is an involution with unit Jacobian and
    the reverse move makes the same choices with the same probabilities (v is a root child
    afterwards, and its subtree holds the same nodes), so the acceptance ratio is the joint
    ratio alone. Models that are not Flippable are left unchanged.

    With a learned anchor (:class:`~bnptree.engine.protocols.MovableAnchor`) the root would
    keep its position while the path's new first joint lies at the old path's far end; so
    the anchor is carried along (shifted by the new root child's mean joint minus the old
    one's, a shear with unit Jacobian that the reverse map undoes) always when r is the
    root's only child and with probability 1/2 otherwise.

    Parameters
    ----------
    n_proposals : int
        Proposals per step.
    """

    def choose(self, state, model, rng):
        p = state.parents
        roots = np.flatnonzero(p == 0)
        r = int(rng.choice(roots))
        v = int(rng.choice(np.flatnonzero(_tree.in_subtree(p, r))))
        path = _tree.path_to_root(p, v)  # v, ..., r (the root excluded or not)
        path = [int(u) for u in path if u != 0][::-1]
        q = carry_probability(model, roots.size)
        return path, q == 1.0 or (q > 0.0 and rng.random() < q)

    def reverse(self, model, state, path, carry: bool):
        """The move's deterministic map (:func:`reverse_chain`)."""
        return reverse_chain(model, state, path, carry)
