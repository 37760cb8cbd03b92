"""Re-attaching and turning sticks: the stick model's support for the sub-tree move, chain
reversal and split-merge launches (docs/model.md sections 6-7)."""

from __future__ import annotations

import numpy as np

from ...core import tree as _tree
from ...core.distributions import LOG_2PI
from .conditionals import T_conditional
from .state import stick_lengths

__all__ = ["carry_anchor", "flip_node", "gauss_iso", "half_turn", "launch_variants",
           "propose_attachment"]


def propose_attachment(model, state, data, r: int, new_parent: int, rng, *,
                       flip: bool = False, conditional=T_conditional, flipper=None):
    """Re-attach node r under ``new_parent`` with T_r redrawn from its Gaussian full
    conditional there (docs/model.md section 7); with ``flip``, the stick is also turned end
    for end first (:meth:`flip_node`). ``conditional`` and ``flipper`` are the model's T
    conditional and flip (the 3-D model passes its own).

    Returns ``(proposal, log q(T_new | new parent), log q(T_old | old parent))``.
    """
    mean_old, prec_old = conditional(model, state, data, [r])
    moved = state.replace(parents=_tree.reattach(state.parents, r, new_parent))
    if flip:
        moved = (flip_node if flipper is None else flipper)(model, moved, r)
    mean_new, prec_new = conditional(model, moved, data, [r])
    sd = 1.0 / np.sqrt(prec_new[0])[:, None]
    T_r = mean_new[0] + sd * rng.standard_normal(mean_new[0].shape)
    T = np.array(moved.T)
    T[r] = T_r
    return (moved.replace(T=T), gauss_iso(T_r, mean_new[0], prec_new[0]),
            gauss_iso(state.T[r], mean_old[0], prec_old[0]))


def flip_node(model, state, r: int):
    """Turn stick r end for end: theta + pi, y -> (l - y_1, -y_2) for its markers, the
    joint moved to the old distal end. The data's fitted positions are unchanged; it is
    an involution with unit Jacobian (up to the 2 pi wrap of theta), so a move may
    propose it with a fixed probability. Subtree moves use it (docs/model.md section 7)."""
    L = stick_lengths(state.s_yh)[r]
    theta, T, y = np.array(state.theta), np.array(state.T), np.array(state.y)
    T[r, :, 0] += L * np.cos(theta[r])  # R(theta) (L, 0)
    T[r, :, 1] += L * np.sin(theta[r])
    theta[r] = np.angle(np.exp(1j * (theta[r] + np.pi)))
    members = state.indicators == r
    y[members, 0] = L - y[members, 0]
    y[members, 1] = -y[members, 1]
    return state.replace(theta=theta, T=T, y=y)


def half_turn(model, state, k: int):
    """Turn stick k half a turn about its joint: theta + pi and y -> -y for its markers,
    so every fitted position R(theta) y + T is unchanged; an involution with unit Jacobian
    (up to the 2 pi wrap of theta). The half-turn move proposes it (docs/model.md
    section 7)."""
    theta, y = np.array(state.theta), np.array(state.y)
    theta[k] = np.angle(np.exp(1j * (theta[k] + np.pi)))
    members = state.indicators == k
    y[members] = -y[members]
    return state.replace(theta=theta, y=y)


def carry_anchor(model, before, after, old_child: int, new_child: int):
    """``after`` with the anchor T_0 moved by the mean over frames of ``new_child``'s joint
    in ``after`` minus that of ``old_child``'s in ``before`` (any D); unchanged when the
    anchor is fixed at the origin (docs/model.md section 7)."""
    if not model.hyper.learns_anchor:
        return after
    T = np.array(after.T)
    T[0] += after.T[new_child].mean(axis=0) - before.T[old_child].mean(axis=0)
    return after.replace(T=T)


def launch_variants(model, state, data, nodes) -> list:
    """Alternative launch states for split-merge: the rigid fit as given, and, when one
    of ``nodes`` hangs from the root, the same sticks turned end for end (theta + pi,
    the joint moved to the old distal end).

    A stick whose parent holds its joint only loosely (a root child when the root's
    s_T is small) has a posterior mode for each orientation; a proposal that mixes
    both launches reaches either (docs/model.md section 6). Deeper sticks have their joint
    pinned at the parent's end, where the flipped launch adds nothing but cost. The
    choice depends only on the launch's tree, which the move builds from the parts of
    the state it leaves unchanged, so forward and reverse densities use the same rule.
    """
    if not np.any(state.parents[np.asarray(nodes, dtype=np.int64)] == 0):
        return [state]
    flipped = state
    for k in nodes:
        flipped = flip_node(model, flipped, int(k))
    return [state, flipped]


def gauss_iso(v, mean, prec) -> float:
    """log density of independent isotropic D-dimensional Gaussians, v and mean (F, D),
    prec (F,)."""
    half_d = 0.5 * v.shape[-1]
    return float(np.sum(half_d * (np.log(prec) - LOG_2PI)
                        - 0.5 * prec * np.sum((v - mean) ** 2, -1)))
