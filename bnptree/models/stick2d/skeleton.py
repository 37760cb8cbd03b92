"""The stick model's state as a :class:`~bnptree.core.skeleton.Skeleton` (for BVH export):
2-D sticks in the z = 0 plane, rotations about z, in model or data units."""

from __future__ import annotations

import numpy as np

from ...core import tree as _tree
from ...core.skeleton import Skeleton
from .state import stick_lengths

__all__ = ["skeleton"]

UNITS = ("data", "model")


def skeleton(state, data, units: str = "data") -> Skeleton:
    """Joint ``stick<k>`` (node k of the state; ``root`` for node 0) at T_k with angle
    theta_k, parents before children. ``units="data"`` maps positions and lengths back to
    the data's own units (``data.scale`` and per-frame ``data.offset``, docs/data.md)."""
    if units not in UNITS:
        raise ValueError(f"units must be one of {UNITS}, got {units!r}")
    order = _tree.topological_order(state.parents)
    index = np.empty(order.size, dtype=int)
    index[order] = np.arange(order.size)
    parents = np.array([-1 if k == 0 else index[state.parents[k]] for k in order])
    F = state.T.shape[1]
    pos = np.zeros((F, order.size, 3))
    pos[..., :2] = np.swapaxes(state.T[order], 0, 1)
    lengths = stick_lengths(state.s_yh)[order]
    if units == "data":
        pos[..., :2] = pos[..., :2] * data.scale + data.offset[:, None, :]
        lengths = lengths * data.scale
    theta = np.swapaxes(state.theta[order], 0, 1)  # (F, J)
    c, s = np.cos(theta), np.sin(theta)
    rot = np.zeros((F, order.size, 3, 3))
    rot[..., 0, 0], rot[..., 0, 1], rot[..., 1, 0], rot[..., 1, 1] = c, -s, s, c
    rot[..., 2, 2] = 1.0
    names = tuple("root" if k == 0 else f"stick{k}" for k in order)
    return Skeleton(names, parents, lengths, pos, rot)
