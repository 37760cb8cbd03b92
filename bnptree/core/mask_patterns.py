"""Markers grouped by their mask rows (which frames observe them), in order of first
appearance: the markers of one group contribute proportional columns to a stick's
y-marginal translation precision ``diag(D) - W W^T`` (docs/model.md section 3), so that
precision has one column per group and coordinate, not one per marker."""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["mask_patterns", "mask_patterns_numpy"]


@njit(cache=True)
def mask_patterns(M, members):
    """``(group, first)``: for each of ``members`` (rows of the (I, F) mask ``M``) the index
    of its group, and the first member of each group (as a row of M)."""
    n, F = members.size, M.shape[1]
    group = np.empty(n, dtype=np.int64)
    first = np.empty(n, dtype=np.int64)
    P = 0
    for a in range(n):
        i = members[a]
        g = -1
        for p in range(P):
            j = first[p]
            same = True
            for f in range(F):
                if M[i, f] != M[j, f]:
                    same = False
                    break
            if same:
                g = p
                break
        if g < 0:
            first[P] = i
            g = P
            P += 1
        group[a] = g
    return group, first[:P].copy()


def mask_patterns_numpy(M, members):
    """The oracle of :func:`mask_patterns`."""
    rows = np.asarray(M)[np.asarray(members, dtype=np.int64)]
    if rows.shape[0] == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    _, start, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(start)  # groups in order of first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return rank[inverse.ravel()].astype(np.int64), np.asarray(members)[start[order]]
