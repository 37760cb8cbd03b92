"""Label-invariant summaries of 3-D stick states: Geweke statistics and trace summaries."""

from __future__ import annotations

import math

import numpy as np

from ...core import tree as _tree
from ...core.markers import MarkerData
from ...core.rotations import haar_log_density, matrix_to_rotvec, rotvec_to_matrix
from ..stick2d.summaries import scale_anchor_fields, scale_anchor_statistics
from .base import cos_angle
from .state import stick_lengths

__all__ = ["continuous_fields", "describe_nodes", "from_vector", "statistics", "to_vector",
           "trace_dims", "trace_summaries"]


def statistics(model, state, data: MarkerData) -> dict[str, np.ndarray]:
    """Label-invariant statistics for Geweke tests: K, depth, root children, largest node,
    lambda, the scales, the root's s_T (and the anchor, when learned); per marker its
    stick's precisions, length, joint and direction per frame (and one off-diagonal
    rotation entry), cos of the angle relative to the parent stick and of the frame-to-frame
    turn; y and the mean of x."""
    p, c = state.parents, state.indicators
    K = p.size - 1
    counts = _tree.node_counts(c, K + 1)
    R = state.R
    rel = cos_angle(R[p.clip(0)], R)
    step = cos_angle(R[:, :-1], R[:, 1:])
    out = {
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
    out.update(scale_anchor_statistics(model, state))
    return out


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


# -- continuous parameters as a vector (the emcee cross-check) --------------------------
def continuous_fields(model, state) -> list[tuple[str, tuple, str]]:
    """The continuous parameters of a fixed tree: ``(field, index, transform)`` triples;
    precisions and scales as logs, rotations as rotation vectors (``"rotation"``), the
    anchor as ``"frames"`` (one 3-vector, the same in every frame), the rest as they are."""
    nodes = slice(1, None)
    fields = [("s_x", (nodes,), "log"), ("s_yh", (nodes,), "log"), ("s_yv", (nodes,), "log"),
              ("s_T", (slice(None),), "log"), ("T", (nodes,), "identity"),
              ("R", (nodes,), "rotation"), ("y", (slice(None),), "identity")]
    return fields + scale_anchor_fields(model)


def to_vector(model, state) -> np.ndarray:
    """Pack :func:`continuous_fields` into one vector."""
    parts = []
    for field, idx, tr in continuous_fields(model, state):
        v = np.asarray(getattr(state, field), dtype=float)[idx]
        if tr == "rotation":
            v = matrix_to_rotvec(v)
        parts.append((np.log(v) if tr == "log" else v).ravel())
    return np.concatenate(parts)


def from_vector(model, state, vector) -> tuple:
    """Unpack a vector into a state; returns it and the log Jacobian: the logs of the
    precisions, and for each rotation the Haar density in rotation-vector coordinates (the
    log joint's rotation densities are with respect to the Haar measure); a rotation
    vector longer than pi gives -inf."""
    vector = np.asarray(vector, dtype=float)
    fields = continuous_fields(model, state)
    arrays = {f: np.array(getattr(state, f), dtype=float) for f, _, _ in fields}
    shapes = [arrays[f][idx].shape[:-2] + (3,) if tr == "rotation" else arrays[f][idx].shape
              for f, idx, tr in fields]
    sizes = [math.prod(s) for s in shapes]
    if vector.shape != (sum(sizes),):
        raise ValueError(f"vector has {vector.size} entries, the state needs {sum(sizes)}")
    pos, logjac = 0, 0.0
    for (field, idx, tr), shape, n in zip(fields, shapes, sizes, strict=True):
        v = vector[pos: pos + n].reshape(shape)
        pos += n
        if tr == "log":
            logjac += float(v.sum())
            v = np.exp(v)
        elif tr == "rotation":
            logjac += float(haar_log_density(v).sum())
            v = rotvec_to_matrix(v)
        if tr == "frames":
            arrays[field][idx[0]] = v
        else:
            arrays[field][idx] = v
    # scalar fields (the scales) come back as floats
    return state.replace(**{f: (float(v) if np.ndim(v) == 0 else v)
                            for f, v in arrays.items()}), logjac
