"""Tree operations keep trees valid; invalid trees raise clear errors."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bnptree import TreePrior
from bnptree.core import tree as T


def brute_subtree_sizes(parents, counts):
    N = np.zeros(len(parents), dtype=int)
    for k in range(len(parents)):
        a = k
        while a != -1:
            N[a] += counts[k]
            a = parents[a]
    return N


def random_state(seed, n):
    rng = np.random.default_rng(seed)
    parents, c = TreePrior(2.0).sample(n, rng)
    return rng, parents, c


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 30))
def test_derived_quantities_agree_with_brute_force(seed, n):
    rng, p, c = random_state(seed, n)
    K = p.size - 1
    counts = T.node_counts(c, K + 1)
    assert np.array_equal(T.subtree_sizes(p, counts), brute_subtree_sizes(p, counts))
    ch = T.children(p)
    for k in range(K + 1):
        assert set(ch[k].tolist()) == set(np.flatnonzero(p == k).tolist()) - {0}
    d = T.depths(p)
    for k in range(K + 1):
        path = T.path_to_root(p, k)
        assert path[0] == k and path[-1] == 0 and len(path) == d[k] + 1
        mask = T.in_subtree(p, k)
        for j in range(K + 1):
            assert mask[j] == (k in T.path_to_root(p, j).tolist())
    sets = T.node_sets(c, K + 1)
    assert sets[0].size == 0
    for k in range(1, K + 1):
        assert np.array_equal(sets[k], np.flatnonzero(c == k))
    order = T.topological_order(p)
    pos = np.empty(K + 1, dtype=int)
    pos[order] = np.arange(K + 1)
    assert np.all(pos[p[1:]] < pos[1:])
    assert T.tree_depth(p) == d.max()


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 30))
def test_add_remove_reattach_keep_the_tree_valid(seed, n):
    rng, p, c = random_state(seed, n)
    K = p.size - 1
    # add a leaf under a random node and move one datum there
    parent = int(rng.integers(K + 1))
    p2, leaf = T.add_leaf(p, parent)
    assert leaf == K + 1 and p2[leaf] == parent
    i = int(rng.integers(n))
    old = c[i]
    c2 = c.copy()
    c2[i] = leaf
    if np.sum(c == old) > 1:
        T.validate(p2, c2)
        counts = T.node_counts(c2, K + 2)
        assert np.array_equal(T.subtree_sizes(p2, counts), brute_subtree_sizes(p2, counts))
        # put the datum back and remove the now-empty leaf
        p3, c3 = T.remove_leaf(p2, c, leaf)
        assert np.array_equal(p3, p) and np.array_equal(c3, c)
    # remove a real leaf after emptying it into its parent (or another node)
    leaves = [k for k in range(1, K + 1) if not np.any(p == k)]
    k = int(rng.choice(leaves))
    if K > 1:
        target = p[k] if p[k] != 0 else next(j for j in range(1, K + 1) if j != k)
        c4 = np.where(c == k, target, c)
        p4, c4 = T.remove_leaf(p, c4, k)
        T.validate(p4, c4)
        assert p4.size == K
        counts = T.node_counts(c4, K)
        assert np.array_equal(T.subtree_sizes(p4, counts), brute_subtree_sizes(p4, counts))
    # re-attach a random subtree to a node outside it
    r = int(rng.integers(1, K + 1))
    outside = np.flatnonzero(~T.in_subtree(p, r))
    q = int(rng.choice(outside))
    p5 = T.reattach(p, r, q)
    T.validate(p5, c)
    counts = T.node_counts(c, K + 1)
    assert np.array_equal(T.subtree_sizes(p5, counts), brute_subtree_sizes(p5, counts))
    inside = np.flatnonzero(T.in_subtree(p, r))
    bad = int(rng.choice(inside))
    with pytest.raises(ValueError, match="cycle|subtree"):
        T.reattach(p, r, bad)


def test_joint_form_ignores_where_a_chain_is_hung():
    c = np.repeat([1, 2, 3, 4], 2)
    from_end = np.array([-1, 0, 1, 2, 3])           # root -> 1 -> 2 -> 3 -> 4
    from_middle = np.array([-1, 2, 0, 0, 3])        # root -> 2 -> 1 and root -> 3 -> 4
    assert T.canonical_form(from_end, c) != T.canonical_form(from_middle, c)
    assert T.joint_form(from_end, c) == T.joint_form(from_middle, c)
    # relabelled nodes: the same form
    assert T.joint_form(np.array([-1, 2, 3, 0, 1]), np.repeat([3, 2, 1, 4], 2)) == \
        T.joint_form(from_end, c)
    # a branch where the chain had a joint, or a marker moved, is another figure
    star = np.array([-1, 0, 1, 1, 3])               # 2 and 3 both hang from 1's end
    assert T.joint_form(star, c) != T.joint_form(from_end, c)
    moved = c.copy()
    moved[1] = 2
    assert T.joint_form(from_end, moved) != T.joint_form(from_end, c)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 25))
def test_relabel_and_canonical_form(seed, n):
    rng, p, c = random_state(seed, n)
    K = p.size - 1
    perm = np.concatenate([[0], rng.permutation(K) + 1])
    pp = np.full(K + 1, -1)
    pp[perm[1:]] = perm[p[1:]]
    cp = perm[c]
    assert T.canonical_form(p, c) == T.canonical_form(pp, cp)
    r1 = T.relabel(p, c)
    r2 = T.relabel(pp, cp)
    assert np.array_equal(r1[0], r2[0]) and np.array_equal(r1[1], r2[1])
    assert np.all(r1[0][1:] < np.arange(1, K + 1))
    assert np.array_equal(r1[2][r1[1]], c)
    if K >= 2:
        # moving a whole node's data elsewhere (when possible) changes the form
        j = int(rng.integers(n))
        for k in range(1, K + 1):
            if k != c[j]:
                c2 = c.copy()
                c2[j] = k
                try:
                    T.validate(p, c2)
                except ValueError:
                    continue
                assert T.canonical_form(p, c2) != T.canonical_form(p, c)
                break


@pytest.mark.parametrize(
    "parents, indicators, message",
    [
        ([0, 0], [1], "parents\\[0\\] must be -1"),
        ([-1, 5], [1], "does not exist"),
        ([-1, 1], [1], "own parent"),
        ([-1, 2, 3, 1], [1, 2, 3], "cycle"),
        ([-1, 0, 0], [1, 1], "node 2 holds no data"),
        ([-1, 0], [0], "indicators must lie"),
        ([-1, 0], [2], "indicators must lie"),
        ([], None, "non-empty"),
        ([[-1, 0]], None, "1-D"),
        ([-1, 0.5], None, "integers"),
    ],
)
def test_invalid_trees_raise(parents, indicators, message):
    with pytest.raises(ValueError, match=message):
        T.validate(parents, indicators)


def test_bad_operations_raise():
    p = np.array([-1, 0, 1])
    c = np.array([1, 2])
    with pytest.raises(ValueError, match="children"):
        T.remove_leaf(p, c, 1)
    with pytest.raises(ValueError, match="still holds data"):
        T.remove_leaf(p, c, 2)
    with pytest.raises(ValueError, match="root"):
        T.reattach(p, 0, 1)
    with pytest.raises(ValueError, match="does not exist"):
        T.add_leaf(p, 7)


@settings(max_examples=100, deadline=None)
@given(labels=st.lists(st.integers(-1, 6), max_size=20),
       group=st.one_of(st.integers(-1, 6), st.lists(st.integers(-1, 6), max_size=4)))
def test_in_group_is_isin(labels, group):
    labels = np.array(labels, dtype=np.int64)
    np.testing.assert_array_equal(T.in_group(labels, group), np.isin(labels, group))
