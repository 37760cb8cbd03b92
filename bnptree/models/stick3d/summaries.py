"""Label-invariant summaries of 3-D stick states: Geweke statistics and trace summaries."""

from __future__ import annotations

import numpy as np

from ...core import tree as _tree
from ...core.markers import MarkerData
from .state import stick_lengths

__all__ = ["describe_nodes", "statistics", "trace_dims", "trace_summaries"]


def _cos_angle(A, B) -> np.ndarray:
    """cos of the angle of ``A^T B`` for rotation arrays (..., 3, 3): (tr - 1) / 2."""
    return 0.5 * (np.einsum("...ab,...ab->...", A, B) - 1.0)


def statistics(model, state, data: MarkerData) -> dict[str, np.ndarray]:
    """Label-invariant statistics for Geweke tests: K, depth, root children, largest node,
    lambda, the root's s_T; per marker its stick's precisions, length, joint and direction
    per frame (and one off-diagonal rotation entry), cos of the angle relative to the parent
    stick and of the frame-to-frame turn; y and the mean of x."""
    p, c = state.parents, state.indicators
    K = p.size - 1
    counts = _tree.node_counts(c, K + 1)
    R = state.R
    rel = _cos_angle(R[p.clip(0)], R)
    step = _cos_angle(R[:, :-1], R[:, 1:])
    return {
        "K": np.array(float(K)),
        "depth": np.array(float(_tree.tree_depth(p))),
        "root_children": np.array(float(np.sum(p[1:] == 0))),
        "largest_node": np.array(float(counts.max())),
        "growth": np.array(float(state.growth)),
        "s_T_root": np.array(float(state.s_T[0])),
        "s_x": state.s_x[c],
        "log_s_yh": np.log(state.s_yh[c]),
        "s_yv": state.s_yv[c],
        "s_T": state.s_T[c],
        "length": stick_lengths(state.s_yh)[c],
        "T": state.T[c],
        "direction": R[c][..., :, 0],
        "R_23": R[c][..., 1, 2],
        "cos_rel": rel[c],
        "cos_step": step[c],
        "mean_cos_rel": np.array(np.mean(rel[1:])) if K else np.array(1.0),
        "mean_cos_step": np.array(np.mean(step[1:])) if K else np.array(1.0),
        "y": state.y,
        "x_mean": np.nanmean(data.positions, axis=1),
    }


def trace_summaries(model, state, data: MarkerData) -> dict[str, np.ndarray]:
    """Per marker: its stick's length and depth and its stick's joint per frame."""
    c = state.indicators
    return {"marker_length": stick_lengths(state.s_yh)[c],
            "marker_depth": _tree.depths(state.parents)[c].astype(float),
            "marker_joint": state.T[c]}


def trace_dims(model, data) -> dict:
    """Dimension names of the trace's posterior arrays (after chain and draw)."""
    xyz = data.coordinate_dim
    return {"node_T": ["node", "frame", xyz], "node_R": ["node", "frame", "row", "column"],
            "marker_length": ["marker"], "marker_depth": ["marker"],
            "marker_joint": ["marker", "frame", xyz]}


def describe_nodes(model, state, data) -> list[str]:
    """``"length L"`` for every node (root first), L in the data's units."""
    return [f"length {v:.3g}" for v in stick_lengths(state.s_yh) * data.scale]
