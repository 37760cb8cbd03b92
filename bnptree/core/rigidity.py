"""Groups of markers that move as rigid bodies, found from the data alone: two markers on
one rigid segment keep their distance in every frame, so the spread over frames of their
distance (:func:`distance_spread`) is a dissimilarity, and average-linkage clustering of it
(:func:`rigid_groups`) gives candidate segments. The stick models start chains from such
groups with ``init="rigid"`` (docs/sampling.md)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import backend
from .markers import MarkerData

__all__ = ["distance_spread", "frame_spread", "pair_distance_spread", "rigid_groups",
           "rigid_start"]


@njit(cache=True)
def pair_distance_spread(x, m):
    """(I, I): the standard deviation over the frames both observe of the distance between
    each pair of trajectories ``x`` (I, F, D) with mask ``m`` (I, F); NaN where fewer than
    two frames are shared (the compiled kernel; :func:`_pair_distance_spread_numpy` is its
    oracle)."""
    n_data, n_frames, n_dims = x.shape
    out = np.full((n_data, n_data), np.nan)
    for i in range(n_data):
        out[i, i] = 0.0
        for j in range(i + 1, n_data):
            n, total, sq = 0, 0.0, 0.0
            for f in range(n_frames):
                if m[i, f] and m[j, f]:
                    d2 = 0.0
                    for e in range(n_dims):
                        diff = x[i, f, e] - x[j, f, e]
                        d2 += diff * diff
                    d = math.sqrt(d2)
                    n += 1
                    total += d
                    sq += d * d
            if n >= 2:
                mean = total / n
                out[i, j] = out[j, i] = math.sqrt(max(sq / n - mean * mean, 0.0))
    return out


def _pair_distance_spread_numpy(x, m) -> np.ndarray:
    """:func:`pair_distance_spread` in numpy, a marker at a time (memory O(I F))."""
    I = x.shape[0]
    out = np.full((I, I), np.nan)
    for i in range(I):
        d = np.linalg.norm(x - x[i], axis=-1)  # (I, F)
        seen = m & m[i]
        n = seen.sum(axis=-1)
        filled = np.where(seen, d, 0.0)
        mean = filled.sum(axis=-1) / np.maximum(n, 1)
        dev = np.where(seen, filled - mean[:, None], 0.0)
        row = np.sqrt((dev**2).sum(axis=-1) / np.maximum(n, 1))
        out[i] = np.where(n >= 2, row, np.nan)
        out[i, i] = 0.0
    return out


def frame_spread(data, max_frames: int) -> np.ndarray:
    """(I, I): :func:`pair_distance_spread` of ``data``'s trajectories over at most
    ``max_frames`` frames spread evenly over the recording (NaN for pairs sharing fewer than
    two of them); the numpy loop under the numpy backend."""
    x = np.asarray(data.positions, dtype=float)  # (I, F, D), NaN where unobserved
    frames = np.unique(np.linspace(0, x.shape[1] - 1, min(x.shape[1], max_frames)).round()
                       .astype(np.int64))
    m = np.ascontiguousarray(np.asarray(data.mask, dtype=bool)[:, frames])
    x = np.ascontiguousarray(np.where(m[..., None], x[:, frames], 0.0))
    return (pair_distance_spread(x, m) if backend.compiled()
            else _pair_distance_spread_numpy(x, m))


def distance_spread(data: MarkerData, max_frames: int = 200) -> np.ndarray:
    """(I, I): the standard deviation over frames of each pair's distance, over the frames
    where both are observed (at most ``max_frames`` of them, spread evenly over the
    recording); pairs seen together in fewer than two frames get the largest spread found
    (they cannot be told rigid). Time O(I^2 F), compiled (:func:`frame_spread`)."""
    spread = frame_spread(data, max_frames)
    ok = np.isfinite(spread)  # (the diagonal's zeros among them)
    spread[~ok] = spread[ok].max()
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
