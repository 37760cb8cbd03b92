"""How the split-merge moves pick their pair of data (docs/moves.md, "Which pair").

A split-merge proposal starts from an ordered pair (i, j) of distinct data; the reverse
proposal starts from the same pair, so any distribution over pairs that depends on the data
alone (not on the state) cancels from the acceptance ratio and leaves the move exact.

- :class:`UniformPairs` (the default): i and j uniformly, as in Jain & Neal (2007).
- :class:`InformedPairs`: i uniformly, then j from a mixture of the uniform, of a
  distribution favouring data that move *unlike* i (candidates for a split, or for the
  anchors of a re-partition) and of one favouring data that move *like* i (candidates for
  a merge). How unlike two data move is their :func:`dissimilarity`: for trajectories the
  standard deviation over frames of their distance, zero for two markers on one rigid
  stick; for static points their distance.
"""

from __future__ import annotations

import numpy as np

from ..core.rigidity import frame_spread

__all__ = ["PAIRS", "InformedPairs", "UniformPairs", "dissimilarity", "pair_choice"]

PAIRS = ("uniform", "informed")
MAX_FRAMES = 128  # frames (evenly spread) the dissimilarity of trajectories looks at


def dissimilarity(data) -> np.ndarray:
    """(I, I) symmetric, zero on the diagonal: how unlike each pair of data move.

    For ``(I, F, D)`` positions with a mask (``MarkerData``): the standard deviation over
    the frames both observe (at most ``MAX_FRAMES`` of them, evenly spread) of the distance
    between the two, pairs sharing fewer than two frames getting the median of the others.
    For ``(I, D)`` positions: the Euclidean distance. In the data's units.
    """
    x = np.asarray(data.positions, dtype=float)
    if x.ndim == 2:
        diff = x[:, None, :] - x[None, :, :]
        return np.sqrt(np.sum(diff * diff, axis=-1))
    if x.ndim != 3:
        raise ValueError(f"positions must be (I, D) or (I, F, D), got shape {x.shape}")
    s = frame_spread(data, MAX_FRAMES)
    bad = np.isnan(s)
    if bad.any():
        off = s[~bad & ~np.eye(s.shape[0], dtype=bool)]
        s[bad] = float(np.median(off)) if off.size else 0.0
    return s


class UniformPairs:
    """i != j uniformly (one ``Generator.choice`` draw without replacement)."""

    def draw(self, data, n_data: int, rng) -> tuple[int, int]:
        i, j = rng.choice(n_data, 2, replace=False)
        return int(i), int(j)

    def __repr__(self) -> str:
        return "UniformPairs()"


class InformedPairs:
    """i uniformly, then j != i from the mixture ``uniform * 1 / (I - 1) + unlike * s_ij /
    sum_j s_ij + like * exp(-s_ij / h_i) / Z_i`` with s the :func:`dissimilarity` and
    h_i its 10% quantile over j != i (a scale-free temperature: the results do not depend
    on the data's units). A component with no mass for some i (all s_ij zero) gives its
    weight to the uniform one.

    Parameters
    ----------
    uniform, unlike, like : float
        The mixture weights (non-negative, summing to a positive number; normalised).
    """

    def __init__(self, uniform: float = 1.0 / 3.0, unlike: float = 1.0 / 3.0,
                 like: float = 1.0 / 3.0):
        w = np.array([uniform, unlike, like], dtype=float)
        if w.shape != (3,) or not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
            raise ValueError("the mixture weights must be finite, non-negative and not all "
                             f"zero, got {(uniform, unlike, like)!r}")
        self.weights = w / w.sum()
        self._data = None
        self._cdf = None

    def __repr__(self) -> str:
        u, a, b = (float(v) for v in self.weights)
        return f"InformedPairs(uniform={u:.4g}, unlike={a:.4g}, like={b:.4g})"

    def __getstate__(self):  # the cache stays behind (rebuilt from the data)
        return {"weights": self.weights, "_data": None, "_cdf": None}

    def probabilities(self, data) -> np.ndarray:
        """(I, I): P(j | i), each row summing to one, zero on the diagonal."""
        s = dissimilarity(data)
        n = s.shape[0]
        if n < 2:
            raise ValueError("a pair needs at least two data")
        off = ~np.eye(n, dtype=bool)
        uniform = off / (n - 1.0)
        s_off = np.where(off, s, np.nan)
        unlike = np.array(uniform)
        total = np.nansum(s_off, axis=1)
        ok = total > 0
        unlike[ok] = np.where(off, s, 0.0)[ok] / total[ok, None]
        like = np.array(uniform)
        h = np.nanquantile(s_off, 0.1, axis=1, method="lower")
        h = np.where(h > 0, h, np.nanmax(s_off, axis=1))
        ok = h > 0
        if ok.any():
            z = (s_off[ok] - np.nanmin(s_off[ok], axis=1, keepdims=True)) / h[ok, None]
            e = np.where(off[ok], np.exp(-np.nan_to_num(z, nan=np.inf)), 0.0)
            like[ok] = e / e.sum(axis=1, keepdims=True)
        out = self.weights[0] * uniform + self.weights[1] * unlike + self.weights[2] * like
        out[~off] = 0.0
        return out / out.sum(axis=1, keepdims=True)

    def _table(self, data, n_data: int) -> np.ndarray:
        """Cumulative rows of :meth:`probabilities`, each ending at exactly 1 from its last
        entry of positive mass on (so a uniform below 1 never lands on a zero-mass j)."""
        if self._data is not data:
            p = self.probabilities(data)
            if p.shape[0] != n_data:
                raise ValueError(f"the data hold {p.shape[0]} points, the state {n_data}")
            cdf = np.cumsum(p, axis=1)
            last = n_data - 1 - np.argmax(p[:, ::-1] > 0, axis=1)
            cdf[np.arange(n_data)[None, :] >= last[:, None]] = 1.0
            self._cdf, self._data = cdf, data
        return self._cdf

    def draw(self, data, n_data: int, rng) -> tuple[int, int]:
        cdf = self._table(data, n_data)
        i = int(rng.integers(n_data))
        j = int(np.searchsorted(cdf[i], rng.random(), side="right"))
        return i, j


def pair_choice(pairs) -> UniformPairs | InformedPairs:
    """A pair chooser from its name (:data:`PAIRS`) or an instance with ``draw``."""
    if isinstance(pairs, str):
        if pairs == "uniform":
            return UniformPairs()
        if pairs == "informed":
            return InformedPairs()
        raise ValueError(f"pairs must be one of {PAIRS} or a pair chooser, got {pairs!r}")
    if not callable(getattr(pairs, "draw", None)):
        raise ValueError(f"pairs must be one of {PAIRS} or have a draw(data, n, rng) method, "
                         f"got {pairs!r}")
    return pairs
