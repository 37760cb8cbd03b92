"""Re-attaching and turning 3-D sticks: the sub-tree move and chain reversal (docs/model.md
sections 7 and 10)."""

from __future__ import annotations

import numpy as np

from ..stick2d import attachment as _attachment
from .conditionals import T_conditional
from .state import stick_lengths

__all__ = ["flip_node", "half_turn", "propose_attachment"]

# a half turn about the stick's local z axis: x -> -x, y -> -y
HALF_TURN = np.diag([-1.0, -1.0, 1.0])


def flip_node(model, state, r: int):
    """Turn stick r end for end: R -> R diag(-1, -1, 1), the joint moved to the old distal
    end, y -> (l - y_1, -y_2, y_3) for its markers. Every fitted position R y + T is
    unchanged; an involution with unit Jacobian."""
    L = stick_lengths(state.s_yh)
    R, T, y = np.array(state.R), np.array(state.T), np.array(state.y)
    T[r] += L[r] * R[r][..., :, 0]
    R[r] = R[r] @ HALF_TURN
    members = state.indicators == r
    y[members, 0] = L[r] - y[members, 0]
    y[members, 1] = -y[members, 1]
    return state.replace(R=R, T=T, y=y)


def half_turn(model, state, k: int):
    """Turn stick k half a turn about its joint (about its local third axis): R -> R
    diag(-1, -1, 1) and y -> (-y_1, -y_2, y_3) for its markers, so every fitted position
    R y + T is unchanged; an involution with unit Jacobian (the Haar measure is invariant
    under the turn)."""
    R, y = np.array(state.R), np.array(state.y)
    R[k] = R[k] @ HALF_TURN
    members = state.indicators == k
    y[members, :2] = -y[members, :2]
    return state.replace(R=R, y=y)


def propose_attachment(model, state, data, r: int, new_parent: int, rng, *,
                       flip: bool = False):
    """Re-attach stick r under ``new_parent`` with T_r redrawn from its Gaussian conditional
    there (turned end for end first with ``flip``); returns ``(proposal, log q forward,
    log q reverse)``."""
    return _attachment.propose_attachment(model, state, data, r, new_parent, rng, flip=flip,
                                          conditional=T_conditional, flipper=flip_node)
