"""Groups of markers that move as rigid bodies, found from the data alone: two markers on
one rigid segment keep their distance in every frame, so the spread over frames of their
distance (:func:`distance_spread`) is a dissimilarity, and average-linkage clustering of it
(:func:`rigid_groups`) gives candidate segments. The stick models start chains from such
groups with ``init="rigid"`` (docs/sampling.md)."""

from __future__ import annotations

import numpy as np

from .markers import MarkerData

__all__ = ["distance_spread", "rigid_groups", "rigid_start"]


def distance_spread(data: MarkerData, max_frames: int = 200) -> np.ndarray:
    """(I, I): the standard deviation over frames of each pair's distance, over the frames
    where both are observed (at most ``max_frames`` of them, spread evenly over the
    recording); pairs seen together in fewer than two frames get the largest spread found
    (they cannot be told rigid). Memory O(I F), time O(I^2 F)."""
    x = np.asarray(data.positions, dtype=float)  # (I, F, D), NaN where unobserved
    F = x.shape[1]
    if F > max_frames:
        x = x[:, np.linspace(0, F - 1, max_frames).round().astype(int)]
    I = x.shape[0]
    spread = np.zeros((I, I))
    n = np.zeros((I, I), dtype=np.int64)
    for i in range(I):
        d = np.linalg.norm(x - x[i], axis=-1)  # (I, F)
        seen = np.isfinite(d)
        n[i] = seen.sum(axis=-1)
        filled = np.where(seen, d, 0.0)
        mean = filled.sum(axis=-1) / np.maximum(n[i], 1)
        dev = np.where(seen, filled - mean[:, None], 0.0)
        spread[i] = np.sqrt((dev**2).sum(axis=-1) / np.maximum(n[i], 1))
    ok = n >= 2
    spread[~ok] = spread[ok].max() if ok.any() else 1.0
    np.fill_diagonal(spread, 0.0)
    return spread


def rigid_groups(data: MarkerData, n_groups: int) -> np.ndarray:
    """Labels 1..n (I,) of ``n_groups`` groups of markers (fewer when markers coincide):
    average-linkage clustering of :func:`distance_spread`."""
    from scipy.cluster.hierarchy import fcluster, linkage
    from scipy.spatial.distance import squareform

    I = data.n_markers
    if not 1 <= int(n_groups) <= I:
        raise ValueError(f"n_groups must be between 1 and the {I} markers, got {n_groups!r}")
    if I == 1:
        return np.ones(1, dtype=np.int64)
    tree = linkage(squareform(distance_spread(data), checks=False), method="average")
    labels = fcluster(tree, int(n_groups), criterion="maxclust").astype(np.int64)
    _, labels = np.unique(labels, return_inverse=True)  # consecutive labels
    return labels.astype(np.int64) + 1


def rigid_start(data: MarkerData, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A tree for a chain's start, ``(parents, indicators)``: :func:`rigid_groups` with a
    number of groups drawn uniformly between I/4 and I/2 (more segments than a body has,
    so that the chain merges rather than splits, and a different number per chain), every
    group a stick under the root."""
    I = data.n_markers
    lo = max(1, -(-I // 4))
    k = int(rng.integers(lo, max(lo, -(-I // 2)) + 1))
    labels = rigid_groups(data, k)
    return np.concatenate([[-1], np.zeros(int(labels.max()), dtype=np.int64)]), labels
