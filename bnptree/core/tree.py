"""Trees over nodes, held as arrays (docs/model.md notation).

A tree with K non-root nodes is a ``parents`` array of length K+1 with ``parents[0] == -1``
(node 0 is the root, which holds no data) and ``parents[k]`` in 0..K for k >= 1. Data are
attached to nodes by an ``indicators`` array of length I with values in 1..K. Every non-root
node must hold at least one datum (the tree prior puts no mass elsewhere).

All functions are pure: they take arrays and return new arrays. Labels carry no meaning;
:func:`canonical_form` compares two trees up to relabelling.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = [
    "add_leaf",
    "as_parents",
    "canonical_form",
    "children",
    "depths",
    "in_group",
    "in_subtree",
    "joint_form",
    "ancestor_matrix",
    "node_counts",
    "node_sets",
    "path_to_root",
    "reattach",
    "relabel",
    "remove_leaf",
    "subtree_sizes",
    "topological_order",
    "tree_depth",
    "validate",
]


def as_parents(parents) -> np.ndarray:
    """Return ``parents`` as a 1-D int64 array after checking it is a valid tree.

    Raises
    ------
    ValueError
        If the array is not 1-D, ``parents[0] != -1``, a parent does not exist, a node is
        its own parent, or the parent links contain a cycle.
    """
    p = np.asarray(parents)
    if p.ndim != 1 or p.size == 0:
        raise ValueError(f"parents must be a non-empty 1-D array, got shape {p.shape}")
    if not np.issubdtype(p.dtype, np.integer):
        if not np.all(np.isfinite(p)) or not np.all(p == np.round(p)):
            raise ValueError("parents must hold integers")
    p = p.astype(np.int64)
    if p[0] != -1:
        raise ValueError(f"parents[0] must be -1 (node 0 is the root), got {p[0]}")
    n = p.size
    rest = p[1:]
    bad = np.flatnonzero((rest < 0) | (rest >= n)) + 1
    if bad.size:
        k = int(bad[0])
        raise ValueError(
            f"node {k} has parent {int(p[k])}, which does not exist (nodes 0..{n - 1})"
        )
    selfp = np.flatnonzero(rest == np.arange(1, n)) + 1
    if selfp.size:
        raise ValueError(f"node {int(selfp[0])} is its own parent")
    # every node must reach the root: iterate the parent map K times
    anc = p.copy()
    anc[0] = 0
    for _ in range(int(np.ceil(np.log2(max(n, 2)))) + 1):
        anc = anc[anc]
    cyc = np.flatnonzero(anc != 0)
    if cyc.size:
        raise ValueError(f"the parent links contain a cycle through node {int(cyc[0])}")
    return p


def node_counts(indicators, n_nodes: int) -> np.ndarray:
    """Number of data at each node, length ``n_nodes`` (``counts[0] == 0``)."""
    return np.bincount(np.asarray(indicators, dtype=np.int64), minlength=n_nodes)


def validate(parents, indicators=None) -> tuple[np.ndarray, np.ndarray | None]:
    """Check a tree (and optionally its data indicators); return them as int64 arrays.

    Raises
    ------
    ValueError
        For an invalid tree (see :func:`as_parents`), indicators outside 1..K, or a non-root
        node that holds no data.
    """
    p = as_parents(parents)
    if indicators is None:
        return p, None
    c = np.asarray(indicators)
    if c.ndim != 1:
        raise ValueError(f"indicators must be 1-D, got shape {c.shape}")
    if c.size and not np.issubdtype(c.dtype, np.integer):
        raise ValueError("indicators must hold integers")
    c = c.astype(np.int64)
    K = p.size - 1
    bad = np.flatnonzero((c < 1) | (c > K))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"datum {i} is at node {int(c[i])}; indicators must lie in 1..{K}")
    counts = node_counts(c, K + 1)
    empty = np.flatnonzero(counts[1:] == 0) + 1
    if empty.size:
        raise ValueError(f"node {int(empty[0])} holds no data; every non-root node needs one")
    return p, c


def children(parents) -> list[np.ndarray]:
    """Children of every node: ``children(parents)[k]`` is an int array (sorted)."""
    p = np.asarray(parents, dtype=np.int64)
    order = np.argsort(p[1:], kind="stable") + 1
    bounds = np.searchsorted(p[order], np.arange(p.size + 1))
    return [order[bounds[k] : bounds[k + 1]] for k in range(p.size)]


def topological_order(parents) -> np.ndarray:
    """Nodes in breadth-first order from the root (every parent before its children)."""
    p = np.asarray(parents, dtype=np.int64)
    ch = children(p)
    order = [0]
    head = 0
    while head < len(order):
        order.extend(ch[order[head]].tolist())
        head += 1
    return np.asarray(order, dtype=np.int64)


@lru_cache(maxsize=512)
def _depths_cached(key: bytes) -> np.ndarray:
    p = np.frombuffer(key, dtype=np.int64)
    d = np.zeros(p.size, dtype=np.int64)
    for k in topological_order(p)[1:]:
        d[k] = d[p[k]] + 1
    d.setflags(write=False)
    return d


def depths(parents) -> np.ndarray:
    """Depth of every node (root 0, its children 1, ...): a read-only array, shared by
    calls on the same tree (the parameter moves ask for it every sweep)."""
    return _depths_cached(np.ascontiguousarray(parents, dtype=np.int64).tobytes())


def tree_depth(parents) -> int:
    """Largest node depth (0 for a tree with only the root)."""
    return int(depths(parents).max())


@lru_cache(maxsize=512)
def _ancestors_cached(key: bytes) -> np.ndarray:
    p = np.frombuffer(key, dtype=np.int64)
    n = p.size
    anc = np.zeros((n, n))
    for k in topological_order(p)[1:]:
        anc[k] = anc[p[k]]
        anc[k, k] = 1.0
    anc.setflags(write=False)
    return anc


def ancestor_matrix(parents) -> np.ndarray:
    """``M[k, a] = 1`` when a is k or one of its ancestors, the root excluded (read-only,
    cached per tree). ``M.T @ counts`` gives the subtree sizes of the non-root nodes and
    ``M @ v`` sums v along every path to the root: the vectorised form of the Gibbs path
    factors (docs/model.md section 1)."""
    p = np.ascontiguousarray(parents, dtype=np.int64)
    return _ancestors_cached(p.tobytes())


def subtree_sizes(parents, counts) -> np.ndarray:
    """``N_k``: the number of data in the subtree under each node, node included."""
    p = np.asarray(parents, dtype=np.int64)
    N = np.asarray(counts, dtype=np.int64).copy()
    for k in topological_order(p)[:0:-1]:
        N[p[k]] += N[k]
    return N


def node_sets(indicators, n_nodes: int) -> list[np.ndarray]:
    """``C_k``: the indices of the data at each node (a list of int arrays, root first)."""
    c = np.asarray(indicators, dtype=np.int64)
    order = np.argsort(c, kind="stable")
    bounds = np.searchsorted(c[order], np.arange(n_nodes + 1))
    return [order[bounds[k] : bounds[k + 1]] for k in range(n_nodes)]


def path_to_root(parents, k: int) -> np.ndarray:
    """Nodes from ``k`` up to and including the root: ``[k, rho_k, ..., 0]``."""
    p = np.asarray(parents, dtype=np.int64)
    path = [int(k)]
    while path[-1] != 0:
        path.append(int(p[path[-1]]))
        if len(path) > p.size:
            raise ValueError("the parent links contain a cycle")
    return np.asarray(path, dtype=np.int64)


def in_group(labels, group) -> np.ndarray:
    """``np.isin(labels, group)`` for a group of a few labels (a node pair, say), at a
    fraction of its cost."""
    labels = np.asarray(labels)
    out = np.zeros(labels.shape, dtype=bool)
    for g in np.atleast_1d(group).tolist():
        out |= labels == g
    return out


def in_subtree(parents, r: int) -> np.ndarray:
    """Boolean mask of the nodes in the subtree under ``r`` (``r`` included)."""
    p = np.asarray(parents, dtype=np.int64)
    mask = np.zeros(p.size, dtype=bool)
    mask[r] = True
    for k in topological_order(p):
        if k != r and k != 0 and mask[p[k]]:
            mask[k] = True
    return mask


def add_leaf(parents, parent: int) -> tuple[np.ndarray, int]:
    """Append a new leaf under ``parent``; return the new parents array and the leaf's label."""
    p = np.asarray(parents, dtype=np.int64)
    if not 0 <= parent < p.size:
        raise ValueError(f"parent {parent} does not exist (nodes 0..{p.size - 1})")
    return np.append(p, parent), p.size


def remove_leaf(parents, indicators, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Remove leaf ``k`` (which must hold no data) and close the gap in the labels.

    Labels above ``k`` move down by one, in ``parents`` and in ``indicators``.
    """
    p = np.asarray(parents, dtype=np.int64)
    c = np.asarray(indicators, dtype=np.int64)
    if not 1 <= k < p.size:
        raise ValueError(f"node {k} is not a removable node (nodes 1..{p.size - 1})")
    if np.any(p == k):
        raise ValueError(f"node {k} has children; only a leaf can be removed")
    if np.any(c == k):
        raise ValueError(f"node {k} still holds data; move them before removing it")
    newp = np.delete(p, k)
    newp[newp > k] -= 1
    newc = c.copy()
    newc[newc > k] -= 1
    return newp, newc


def reattach(parents, r: int, new_parent: int) -> np.ndarray:
    """Move the subtree under ``r`` so that its top hangs from ``new_parent``."""
    p = np.asarray(parents, dtype=np.int64)
    if not 1 <= r < p.size:
        raise ValueError(f"node {r} cannot be moved (nodes 1..{p.size - 1}; the root is fixed)")
    if not 0 <= new_parent < p.size:
        raise ValueError(f"parent {new_parent} does not exist (nodes 0..{p.size - 1})")
    if in_subtree(p, r)[new_parent]:
        raise ValueError(f"node {new_parent} lies in the subtree of {r}; that would make a cycle")
    newp = p.copy()
    newp[r] = new_parent
    return newp


def relabel(parents, indicators) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Relabel nodes to 0..K in breadth-first order (every parent labelled before its children).

    Returns ``(parents, indicators, old_of_new)`` where ``old_of_new[j]`` is the old label of
    new node ``j``. Children are visited in the order of their smallest datum, so the result
    depends only on the tree and the data, not on the old labels.
    """
    p, c = validate(parents, indicators)
    K = p.size - 1
    first = np.full(K + 1, np.iinfo(np.int64).max)
    np.minimum.at(first, c, np.arange(c.size))
    ch = children(p)
    order = [0]
    head = 0
    while head < len(order):
        kids = ch[order[head]]
        order.extend(kids[np.argsort(first[kids], kind="stable")].tolist())
        head += 1
    old_of_new = np.asarray(order, dtype=np.int64)
    new_of_old = np.empty(K + 1, dtype=np.int64)
    new_of_old[old_of_new] = np.arange(K + 1)
    newp = np.full(K + 1, -1, dtype=np.int64)
    newp[1:] = new_of_old[p[old_of_new[1:]]]
    return newp, new_of_old[c], old_of_new


def joint_form(parents, indicators) -> tuple[tuple[int, ...], frozenset]:
    """A hashable form of a stick figure that does not say which joint is the root: the
    partition (as in :func:`canonical_form`) and the set of joints, each the set of sticks
    meeting there (a stick and its children at its end; the root's children at the
    anchor), joints of one stick left out.

    A chain hung from its end and the same chain hung from a joint in its middle have the
    same form; per-frame centring removes what tells them apart (docs/model.md section 8).
    """
    p, c = validate(parents, indicators)
    name = np.full(p.size, np.iinfo(np.int64).max)
    np.minimum.at(name, c, np.arange(c.size))
    name[0] = -1
    joints = []
    for k in range(p.size):
        members = [int(name[j]) for j in np.flatnonzero(p == k)] + ([int(name[k])] if k else [])
        if len(members) >= 2:
            joints.append(frozenset(members))
    return tuple(int(v) for v in name[c]), frozenset(joints)


def canonical_form(parents, indicators) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """A hashable form of (partition, tree) that is equal exactly for relabelled copies.

    Each node is named by the smallest datum it holds (the root by -1). The form is the node
    name of every datum and the parent name of every node, in order of node name.
    """
    p, c = validate(parents, indicators)
    K = p.size - 1
    name = np.full(K + 1, np.iinfo(np.int64).max)
    np.minimum.at(name, c, np.arange(c.size))
    name[0] = -1
    of_datum = tuple(int(v) for v in name[c])
    order = np.argsort(name[1:]) + 1
    parent_names = tuple(int(name[p[k]]) for k in order)
    return of_datum, parent_names
