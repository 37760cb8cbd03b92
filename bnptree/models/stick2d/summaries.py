"""Label-invariant summaries of stick-model states: Geweke statistics, trace summaries,
and the continuous parameters of a fixed tree as one vector (the emcee cross-check)."""

from __future__ import annotations

import numpy as np

from ...core import tree as _tree
from ...core.markers import MarkerData
from .state import StickState, rotate, stick_lengths

__all__ = [
    "continuous_fields",
    "from_vector",
    "scale_anchor_fields",
    "scale_anchor_statistics",
    "statistics",
    "to_vector",
    "trace_dims",
    "trace_summaries",
]


# -- summaries ------------------------------------------------------------------------
def statistics(model, state, data: MarkerData) -> dict[str, np.ndarray]:
    """Label-invariant statistics of (state, data) for Geweke tests and traces.

    Global: K, depth, number of root children, largest node size, lambda, s_T of the root (and
    the anchor, when learned). Per marker i (with k = c_i): the precisions and length of its
    stick, its stick's joint per frame, cos/sin of its stick's angle, of the angle relative
    to the parent stick and of the frame-to-frame change, its local position y_i and x_i.
    """
    p, c = state.parents, state.indicators
    K = p.size - 1
    counts = _tree.node_counts(c, K + 1)
    th = state.theta
    rel = th - th[p.clip(0)]
    rel[0] = 0
    step = np.diff(th, axis=1)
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
        "cos_theta": np.cos(th[c]),
        "sin_theta": np.sin(th[c]),
        "cos_rel": np.cos(rel[c]),
        "sin_rel": np.sin(rel[c]),
        "cos_step": np.cos(step[c]),
        "mean_cos_rel": np.array(np.mean(np.cos(rel[1:]))) if K else np.array(1.0),
        "mean_cos_step": np.array(np.mean(np.cos(step[1:]))) if K else np.array(1.0),
        "y": state.y,
        "x_mean": np.nanmean(data.positions, axis=1),
    }
    out.update(scale_anchor_statistics(model, state))
    if state.x_missing is not None:
        out["x_missing"] = state.x_missing
    return out


def trace_summaries(model, state, data: MarkerData) -> dict[str, np.ndarray]:
    """Per-marker quantities comparable across draws (labels change between draws): the
    length and depth of each marker's stick, its stick's joint per frame, and the
    predictive mean ``R y + T`` at unobserved entries (NaN where observed)."""
    c = state.indicators
    out = {"marker_length": stick_lengths(state.s_yh)[c],
           "marker_depth": _tree.depths(state.parents)[c].astype(float),
           "marker_joint": state.T[c]}
    if data.has_missing:
        pred = rotate(state.theta[c], state.y[:, None, :]) + state.T[c]
        out["missing_predictive"] = np.where(data.mask[..., None], np.nan, pred)
    return out


def trace_dims(model, data) -> dict:
    """Dimension names of the trace's posterior arrays (after chain and draw); the
    coordinate dimension is named by the data (:attr:`MarkerData.coordinate_dim`)."""
    xy = data.coordinate_dim
    return {"node_T": ["node", "frame", xy], "node_theta": ["node", "frame"],
            "marker_length": ["marker"], "marker_depth": ["marker"],
            "marker_joint": ["marker", "frame", xy],
            "missing_predictive": ["marker", "frame", xy]}


def describe_nodes(model, state, data) -> list[str]:
    """``"length L"`` for every node (root first), L in the data's units."""
    return [f"length {v:.3g}" for v in stick_lengths(state.s_yh) * data.scale]


# -- continuous parameters as a vector (for emcee and optimisers) -----------------------
def continuous_fields(model, state) -> list[tuple[str, tuple, str]]:
    """The continuous parameters for a fixed tree: ``(field, index, transform)`` triples.

    Precisions are exposed as logs, angles as ``"angle"``, the anchor (the root's
    position, the same in every frame) as ``"frames"`` (one 2-vector), the rest unchanged.
    """
    nodes = slice(1, None)
    fields = [("s_x", (nodes,), "log"), ("s_yh", (nodes,), "log"),
              ("s_yv", (nodes,), "log"), ("s_T", (slice(None),), "log"),
              ("T", (nodes,), "identity"), ("theta", (nodes,), "angle"),
              ("y", (slice(None),), "identity")]
    return fields + scale_anchor_fields(model)


def scale_anchor_statistics(model, state) -> dict[str, np.ndarray]:
    """Geweke statistics of the scales (log omega, log nu) and, when learned, of the anchor
    and each marker's joint relative to it (either model)."""
    out = {"log_omega": np.array(np.log(state.omega)), "log_nu": np.array(np.log(state.nu))}
    if model.hyper.learns_anchor:
        out["anchor"] = state.T[0, 0]
        out["T_from_anchor"] = state.T[state.indicators] - state.T[0]
    return out


def scale_anchor_fields(model) -> list[tuple[str, tuple, str]]:
    """The continuous fields of the learned scales (logs) and anchor (``"frames"``: one
    vector, the same in every frame), each when learned (either model)."""
    fields = [("omega", (), "log"), ("nu", (), "log")] if model.hyper.learns_scale else []
    return fields + ([("T", (0, 0), "frames")] if model.hyper.learns_anchor else [])


def to_vector(model, state) -> np.ndarray:
    """Pack :meth:`continuous_fields` into one vector (logs of precisions)."""
    parts = []
    for field, idx, tr in continuous_fields(model, state):
        v = np.asarray(getattr(state, field), dtype=float)[idx].ravel()
        parts.append(np.log(v) if tr == "log" else v)
    return np.concatenate(parts)


def from_vector(model, state, vector) -> tuple[StickState, float]:
    """Unpack a vector into a state; returns it and the log Jacobian of the transform."""
    vector = np.asarray(vector, dtype=float)
    fields = continuous_fields(model, state)
    arrays = {f: np.array(getattr(state, f), dtype=float) for f, _, _ in fields}
    sizes = [arrays[f][idx].size for f, idx, _ in fields]
    if vector.shape != (sum(sizes),):
        raise ValueError(f"vector has {vector.size} entries, the state needs {sum(sizes)}")
    changes, pos, logjac = {}, 0, 0.0
    for (field, idx, tr), n in zip(fields, sizes, strict=True):
        arr = arrays[field]
        v = vector[pos: pos + n]
        pos += n
        if tr == "log":
            logjac += float(v.sum())
            v = np.exp(v)
        if tr == "frames":
            arr[idx[0]] = v
        else:
            arr[idx] = v.reshape(arr[idx].shape)
        changes[field] = arr
    # scalar fields (the scales) come back as floats
    changes = {f: (float(v) if np.ndim(v) == 0 else v) for f, v in changes.items()}
    return state.replace(**changes), logjac
