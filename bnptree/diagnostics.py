"""Checks of correctness that users can run on their own models and moves.

- :func:`batch_means_se`: Monte Carlo standard error of a chain's mean (batch means).
"""

from __future__ import annotations

import numpy as np

__all__ = ["batch_means_se"]


def batch_means_se(x, n_batches: int = 50) -> np.ndarray:
    """Standard error of the mean of a correlated chain by non-overlapping batch means.

    ``x`` has draws along axis 0 (further axes are separate statistics). The chain is cut into
    ``n_batches`` equal batches (the remainder at the start is dropped); the standard error is
    the standard deviation of the batch means over ``sqrt(n_batches)``.
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    if n < 2 * n_batches:
        raise ValueError(f"need at least {2 * n_batches} draws for {n_batches} batches, got {n}")
    size = n // n_batches
    xb = x[n - size * n_batches :].reshape((n_batches, size) + x.shape[1:]).mean(axis=1)
    return xb.std(axis=0, ddof=1) / np.sqrt(n_batches)
