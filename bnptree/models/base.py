"""The Model protocol: what a model on the tree prior declares so that generic moves drive it.

A model's state is a frozen dataclass of arrays (structure of arrays, node 0 the root) with at
least ``parents`` (K+1,), ``indicators`` (I,) and ``growth``. The model names its per-node
fields (``node_fields``: arrays whose first axis has length K+1) and its per-datum latent
fields (``datum_fields``: first axis of length I), so that generic code can add, remove and
relabel nodes without knowing what they hold.

The parts of the protocol (MODEL.md sections 1-5):

- ``sample_base(state, parents, rng)`` draws one child's parameters under each given parent
  (the base distribution G(phi_child | phi_parent)) and ``log_base(state, nodes)`` evaluates
  log G for nodes of the state;
- ``log_lik_table(state, data, params, markers)`` is the log likelihood of each datum under
  each node-parameter set, with datum-level latents integrated out (vectorised);
- ``sample_latents(state, data, markers, rng)`` draws the datum latents given their nodes;
- ``blocks()`` declares the parameter blocks (:class:`Block`): each with an exact conditional
  (``kind="conjugate"``), a Metropolis-Hastings update (``"mh"``) or elements to slice-sample
  (``"slice"``);
- ``sample_prior``, ``sample_data`` and ``log_joint`` make Geweke tests and simulation
  studies possible.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = [
    "Block",
    "Model",
    "NodeArrays",
    "add_nodes",
    "draw_nodes_in_tree_order",
    "keep_nodes",
    "node_params",
    "remove_node",
]

NodeArrays = dict[str, np.ndarray]


@runtime_checkable
class Model(Protocol):
    """The protocol every model on the tree prior implements (see the module docstring)."""

    node_fields: tuple[str, ...]
    datum_fields: tuple[str, ...]

    def sample_base(self, state, parents, rng) -> NodeArrays: ...

    def log_base(self, state, nodes=None) -> np.ndarray: ...

    def log_lik_table(self, state, data, params: NodeArrays | None = None,
                      markers=None) -> np.ndarray: ...

    def sample_latents(self, state, data, markers, rng): ...

    def blocks(self) -> dict[str, Block]: ...

    def sample_prior(self, n_data: int, n_frames: int, rng, tree=None): ...

    def sample_data(self, state, rng, latents: bool = True): ...

    def log_joint(self, state, data) -> float: ...


@dataclasses.dataclass(frozen=True)
class Block:
    """A parameter block a model exposes to generic moves.

    Attributes
    ----------
    name : str
        The block's name (e.g. ``"T"``).
    kind : {"conjugate", "mh", "slice", "kernel"}
        ``conjugate``: ``update`` draws from the exact full conditional, and ``log_density``
        (when given) evaluates that draw's density; ``mh``: ``update`` is a
        Metropolis-Hastings update that reports its proposals and acceptances; ``slice``:
        ``elements``/``log_conditional``/``get``/``set`` describe scalar targets for a slice
        sampler; ``kernel``: any other invariant update (e.g. auxiliary-variable schemes).
    update : callable
        ``update(state, data, rng) -> (state, n_proposed, n_accepted)`` for conjugate, mh
        and kernel blocks.
    elements, log_conditional, get, set : callables
        For slice blocks: ``elements(state)`` lists the scalar sites,
        ``log_conditional(state, data, e)`` returns a function of the site's value (its
        unnormalised log full conditional), ``get(state, e)`` and ``set(state, e, v)`` read
        and write it. ``lower``/``upper``/``width`` configure the slice sampler.
    log_density : callable, optional
        ``log_density(new_state, old_state, data)`` for conjugate blocks.
    """

    name: str
    kind: str
    update: Any = None
    elements: Any = None
    log_conditional: Any = None
    get: Any = None
    set: Any = None
    log_density: Any = None
    lower: float = -np.inf
    upper: float = np.inf
    width: float = 1.0

    def __post_init__(self):
        if self.kind not in ("conjugate", "mh", "slice", "kernel"):
            raise ValueError(f"unknown block kind {self.kind!r}")
        if self.kind == "slice":
            missing = [f for f in ("elements", "log_conditional", "get", "set")
                       if getattr(self, f) is None]
            if missing:
                raise ValueError(f"slice block {self.name!r} needs {', '.join(missing)}")
        elif self.update is None:
            raise ValueError(f"{self.kind} block {self.name!r} needs an update function")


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
    return dataclasses.replace(state, **changes)


def remove_node(model, state, k: int):
    """Remove node ``k`` (a leaf holding no data); labels above ``k`` move down by one."""
    from ..tree import remove_leaf

    parents, indicators = remove_leaf(state.parents, state.indicators, k)
    changes = {"parents": parents, "indicators": indicators}
    for f in model.node_fields:
        changes[f] = np.delete(getattr(state, f), k, axis=0)
    return dataclasses.replace(state, **changes)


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
    return dataclasses.replace(state, **changes)


def draw_nodes_in_tree_order(model, state, rng):
    """Draw every non-root node's parameters from the base distribution, level by level
    from the root (each level in one ``sample_base`` call), as ``sample_prior`` needs."""
    from ..tree import depths

    d = depths(state.parents)
    for level in range(1, int(d.max()) + 1):
        nodes = np.flatnonzero(d == level)
        draw = model.sample_base(state, state.parents[nodes], rng)
        changes = {}
        for f in model.node_fields:
            arr = np.array(getattr(state, f))
            arr[nodes] = draw[f]
            changes[f] = arr
        state = dataclasses.replace(state, **changes)
    return state
