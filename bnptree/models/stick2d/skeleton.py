"""The stick model's state as a :class:`~bnptree.core.skeleton.Skeleton` (for BVH export):
2-D sticks in the z = 0 plane, rotations about z, in model or data units."""

from __future__ import annotations

import numpy as np

from ...core.skeleton import Skeleton, tree_skeleton
from .state import stick_lengths

__all__ = ["skeleton"]

UNITS = ("data", "model")


def skeleton(state, data, units: str = "data") -> Skeleton:
    """Joint ``stick<k>`` (node k of the state; ``root`` for node 0) at T_k with angle
    theta_k, parents before children. ``units="data"`` maps positions and lengths back to
    the data's own units (``data.scale`` and per-frame ``data.offset``, docs/data.md)."""
    if units not in UNITS:
        raise ValueError(f"units must be one of {UNITS}, got {units!r}")
    K1, F = state.theta.shape
    pos = np.zeros((K1, F, 3))
    pos[..., :2] = state.T
    c, s = np.cos(state.theta), np.sin(state.theta)
    rot = np.zeros((K1, F, 3, 3))
    rot[..., 0, 0], rot[..., 0, 1], rot[..., 1, 0], rot[..., 1, 1] = c, -s, s, c
    rot[..., 2, 2] = 1.0
    if units == "data":
        offset = np.zeros((F, 3))
        offset[:, :2] = data.offset
        return tree_skeleton(state.parents, stick_lengths(state.s_yh), pos, rot, data.scale,
                             offset)
    return tree_skeleton(state.parents, stick_lengths(state.s_yh), pos, rot)
