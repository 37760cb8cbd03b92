"""The 3-D stick model's state as a :class:`~bnptree.core.skeleton.Skeleton` (BVH export)."""

from __future__ import annotations

from ...core.skeleton import Skeleton, tree_skeleton
from .state import stick_lengths

__all__ = ["skeleton"]

UNITS = ("data", "model")


def skeleton(state, data, units: str = "data") -> Skeleton:
    """Joint ``stick<k>`` (node k; ``root`` for node 0) at T_k with rotation R_k, parents
    before children; ``units="data"`` maps back to the data's units (docs/data.md)."""
    if units not in UNITS:
        raise ValueError(f"units must be one of {UNITS}, got {units!r}")
    if units == "data":
        return tree_skeleton(state.parents, stick_lengths(state.s_yh), state.T, state.R,
                             data.scale, data.offset)
    return tree_skeleton(state.parents, stick_lengths(state.s_yh), state.T, state.R)
