"""Adding, removing and relabelling nodes of any model's state.

A model names its per-node fields (``node_fields``: arrays whose first axis has length K+1),
so generic code can change the tree without knowing what the nodes hold.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..core import tree as _tree
from ..core.state import TreeState

__all__ = ["NodeArrays", "add_nodes", "draw_nodes_in_tree_order", "keep_nodes", "node_params",
           "remove_node"]

NodeArrays = dict[str, np.ndarray]


def node_params(model, state, nodes) -> NodeArrays:
    """The node parameters of ``nodes`` (an int array) as a dict of arrays."""
    nodes = np.asarray(nodes, dtype=np.int64)
    return {f: getattr(state, f)[nodes] for f in model.node_fields}


def add_nodes(model, state, parents, params: NodeArrays):
    """Append new nodes under ``parents`` with the given parameters (labels K+1, K+2, ...)."""
    parents = np.atleast_1d(np.asarray(parents, dtype=np.int64))
    changes = {"parents": np.concatenate([state.parents, parents])}
    for f in model.node_fields:
        changes[f] = np.concatenate([getattr(state, f), params[f]], axis=0)
    return _replace(state, changes)


def remove_node(model, state, k: int):
    """Remove node ``k`` (a leaf holding no data); labels above ``k`` move down by one."""
    parents, indicators = _tree.remove_leaf(state.parents, state.indicators, k)
    changes = {"parents": parents, "indicators": indicators}
    for f in model.node_fields:
        changes[f] = np.delete(getattr(state, f), k, axis=0)
    return _replace(state, changes)


def keep_nodes(model, state, keep):
    """Drop the nodes where ``keep`` is False (each must hold no data, and every kept node's
    parent must be kept); the kept nodes are relabelled 0..K' in their old order."""
    keep = np.asarray(keep, dtype=bool)
    if not keep[0]:
        raise ValueError("the root cannot be dropped")
    new_label = np.cumsum(keep) - 1
    parents = state.parents[keep]
    if np.any(~keep[parents[1:]]):
        raise ValueError("a kept node's parent is dropped")
    if np.any(~keep[state.indicators]):
        raise ValueError("a dropped node still holds data")
    changes = {"parents": np.concatenate([[-1], new_label[parents[1:]]]),
               "indicators": new_label[state.indicators]}
    for f in model.node_fields:
        changes[f] = getattr(state, f)[keep]
    return _replace(state, changes)


def draw_nodes_in_tree_order(model, state, rng):
    """Draw every non-root node's parameters from the base distribution, level by level
    from the root (each level in one ``sample_base`` call), as ``sample_prior`` needs."""
    d = _tree.depths(state.parents)
    for level in range(1, int(d.max()) + 1):
        nodes = np.flatnonzero(d == level)
        draw = model.sample_base(state, state.parents[nodes], rng)
        changes = {}
        for f in model.node_fields:
            arr = np.array(getattr(state, f))
            arr[nodes] = draw[f]
            changes[f] = arr
        state = _replace(state, changes)
    return state


def _replace(state, changes):
    """``dataclasses.replace(state, **changes)``; a :class:`~bnptree.core.state.TreeState`
    by its cheaper ``replace`` (the same fields)."""
    if isinstance(state, TreeState):
        return state.replace(**changes)
    return dataclasses.replace(state, **changes)
