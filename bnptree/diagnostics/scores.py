"""Scores of a segmentation against labels: adjusted Rand index and purity."""

from __future__ import annotations

import numpy as np

__all__ = ["adjusted_rand_index", "purity"]


def adjusted_rand_index(labels_a, labels_b) -> float:
    """Adjusted Rand index (Hubert & Arabie 1985) between two segmentations of the same data.

    1 for identical partitions (up to relabelling), about 0 for independent ones.
    """
    from scipy.special import comb

    a = np.unique(np.asarray(labels_a), return_inverse=True)[1]
    b = np.unique(np.asarray(labels_b), return_inverse=True)[1]
    if a.size != b.size:
        raise ValueError(f"segmentations have {a.size} and {b.size} data")
    table = np.zeros((a.max() + 1, b.max() + 1))
    np.add.at(table, (a, b), 1)
    sum_ij = comb(table, 2).sum()
    sum_a = comb(table.sum(1), 2).sum()
    sum_b = comb(table.sum(0), 2).sum()
    expected = sum_a * sum_b / comb(a.size, 2) if a.size > 1 else 0.0
    top = 0.5 * (sum_a + sum_b)
    if top == expected:
        return 1.0
    return float((sum_ij - expected) / (top - expected))


def purity(labels, truth) -> float:
    """Fraction of data whose segment's majority true label is their own."""
    labels = np.unique(np.asarray(labels), return_inverse=True)[1]
    truth = np.unique(np.asarray(truth), return_inverse=True)[1]
    table = np.zeros((labels.max() + 1, truth.max() + 1))
    np.add.at(table, (labels, truth), 1)
    return float(table.max(axis=1).sum() / labels.size)
