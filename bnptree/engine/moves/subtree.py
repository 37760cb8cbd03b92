"""Sub-tree moves: Metropolis-Hastings re-attachment of a subtree (docs/model.md section 7)."""

from __future__ import annotations

import numpy as np

from ...core import tree as _tree
from ...core.checks import check_int
from ..move import Move, MoveInfo, metropolis_accept
from ..protocols import Flippable, Reattachable, SplitMergeable, implements
from ..registry import register
from ..restricted import Restriction, propose

__all__ = ["SubtreeMove"]


@register("subtree")
class SubtreeMove(Move):
    """Move the subtree under a node to a new parent (paper section 3.1.3).

    A non-root node r is chosen with probability proportional to its number of data; the new
    parent is uniform over the root and the nodes outside r's subtree, other than r's current
    parent. The model's ``propose_attachment`` (:class:`~bnptree.engine.protocols.Reattachable`)
    redraws the parameters that tie r to its
    parent (for the stick model, T_r from its Gaussian full conditional under the proposed
    parent) and returns both proposal densities. The acceptance ratio is the exact joint
    ratio times the ratio of those densities; the choice probabilities cancel.

    For a :class:`~bnptree.engine.protocols.Flippable` model (the stick model: a stick turned
    end for end), the re-attachment also flips r with probability ``flip_probability``; the flip is
    its own inverse, so the reverse move flips back with the same probability. A stick
    that hangs from the root with its joint at the wrong end can then re-attach where its
    true joint is.

    With probability ``refit_probability`` (for
    :class:`~bnptree.engine.protocols.SplitMergeable` models) the proposal instead re-fits all
    of r's parameters under the new parent the way a merge proposes a node (a launch from
    the data, restricted scans, one final scan with its density), and the reverse density
    is that of the same procedure under the old parent. A stick that hangs from the wrong
    joint is usually also at the wrong angles and length for the right one; redrawing T
    alone cannot move it. These proposals are counted under ``subtree.refit``.

    Parameters
    ----------
    n_proposals : int
        Proposals per step.
    flip_probability : float
        Probability of also flipping r (ignored for models that are not Flippable).
    refit_probability : float
        Probability that a proposal re-fits r's parameters (ignored for models that are
        not SplitMergeable).
    n_scans : int
        Restricted scans that build each refit launch state.
    """

    def __init__(self, n_proposals: int = 1, flip_probability: float = 0.5,
                 refit_probability: float = 0.5, n_scans: int = 3):
        self.n_proposals = check_int("n_proposals", n_proposals)
        for name, v in (("flip_probability", flip_probability),
                        ("refit_probability", refit_probability)):
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {v!r}")
        self.n_scans = check_int("n_scans", n_scans, 0)
        self.flip_probability = float(flip_probability)
        self.refit_probability = float(refit_probability)

    def _refit(self, state, model, data, rng, r, q):
        """Re-attach r under q with its parameters re-proposed from a data launch; returns
        ``(proposal, log target ratio + log proposal ratio)`` on the y-marginal joint."""
        S = np.flatnonzero(state.indicators == r)
        rx = Restriction((r,), S, np.zeros(0, dtype=np.int64))
        moved = state.replace(parents=_tree.reattach(state.parents, r, q))
        proposal, log_fwd = propose(model, moved, data, rx, rng, self.n_scans)
        _, log_rev = propose(model, state, data, rx, rng, self.n_scans, target=state)
        ratio = (model.log_joint_marginal(proposal, data) - model.log_joint_marginal(state, data)
                 + log_rev - log_fwd)
        return proposal, ratio, S

    def step(self, state, model, data, rng):
        n_prop = n_acc = 0
        refit = [0, 0]
        if not implements(model, Reattachable):
            raise ValueError(f"subtree needs a model with propose_attachment (Reattachable, "
                             f"docs/models.md); {type(model).__name__} has not")
        can_refit = implements(model, SplitMergeable)
        can_flip = implements(model, Flippable)
        lp = None
        for _ in range(self.n_proposals):
            K = state.parents.size - 1
            if K < 2:
                break
            counts = _tree.node_counts(state.indicators, K + 1)
            r = int(rng.choice(np.arange(1, K + 1), p=counts[1:] / counts[1:].sum()))
            outside = ~_tree.in_subtree(state.parents, r)
            outside[state.parents[r]] = False
            candidates = np.flatnonzero(outside)
            if candidates.size == 0:
                continue
            q = int(rng.choice(candidates))
            if can_refit and rng.random() < self.refit_probability:
                proposal, ratio, moved = self._refit(state, model, data, rng, r, q)
                refit[0] += 1
                if metropolis_accept(ratio, rng):
                    state, lp = model.sample_latents(proposal, data, moved, rng), None
                    refit[1] += 1
                continue
            if can_flip and rng.random() < self.flip_probability:
                out = model.propose_attachment(state, data, r, q, rng, flip=True)
            else:
                out = model.propose_attachment(state, data, r, q, rng)
            proposal, log_fwd, log_rev = out
            if lp is None:
                lp = model.log_joint(state, data)
            lp_new = model.log_joint(proposal, data)
            n_prop += 1
            if metropolis_accept(lp_new - lp + log_rev - log_fwd, rng):
                state, lp = proposal, lp_new
                n_acc += 1
        info = MoveInfo.single(self.name, n_prop, n_acc)
        return state, info.merge(MoveInfo.single(f"{self.name}.refit", *refit))

    def __repr__(self) -> str:
        return (f"SubtreeMove(n_proposals={self.n_proposals}, "
                f"flip_probability={self.flip_probability}, "
                f"refit_probability={self.refit_probability})")
