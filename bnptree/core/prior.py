"""The nonparametric prior over trees (paper section 2.2, docs/model.md section 1).

The paper defines the prior by a sequential process: a Chinese restaurant process with growth
``lambda`` whose new tables become nodes attached uniformly below the root or an existing node,
with the data permuted at random at the end. Marginalising that order gives the closed form

    P(c, rho | lambda) = lambda^K Gamma(lambda) / Gamma(lambda + I) / K! * prod_k n_k! / N_k

which :meth:`TreePrior.log_prob` evaluates in O(K). :meth:`TreePrior.gibbs_weights` are the
exact ratios of that density for moving one datum (docs/model.md section 1, "Consequences").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.special import gammaln

from . import backend
from . import tree as _tree

__all__ = ["GibbsWeights", "TreePrior", "growth_log_posterior"]


def _check_growth(growth) -> float:
    g = float(growth)
    if not np.isfinite(g) or g <= 0:
        raise ValueError(f"growth (lambda) must be a positive finite number, got {growth!r}")
    return g


@dataclass(frozen=True)
class GibbsWeights:
    """Log prior weights for re-assigning one datum (docs/model.md section 1).

    Attributes
    ----------
    existing : (K+1,) array
        Log weight of joining node k (``-inf`` for the root, which holds no data).
    new : (K+1,) array
        Log weight of a new leaf under parent p (p = 0 is the root).
    parents, counts : arrays
        The reduced tree the weights refer to: the datum removed, and its node removed too
        when it was a leaf singleton.
    fixed : bool
        True when the datum is the only member of an internal node and cannot move; then
        ``existing`` is 0 at its node and ``-inf`` elsewhere, and ``new`` is all ``-inf``.
    removed : int or None
        The label of the node that was removed (a leaf singleton), or None. Labels above it
        are shifted down by one in ``parents``.
    """

    existing: np.ndarray
    new: np.ndarray
    parents: np.ndarray
    counts: np.ndarray
    fixed: bool
    removed: int | None


class TreePrior:
    """The tree prior with growth parameter ``lambda`` (paper section 2.2).

    Parameters
    ----------
    growth : float
        The growth parameter lambda > 0 (the CRP concentration).

    Examples
    --------
    >>> import numpy as np
    >>> prior = TreePrior(1.0)
    >>> parents, indicators = prior.sample(10, np.random.default_rng(0))
    >>> float(prior.log_prob(parents, indicators)) < 0
    True
    """

    def __init__(self, growth: float = 1.0):
        self.growth = _check_growth(growth)

    def __repr__(self) -> str:
        return f"TreePrior(growth={self.growth!r})"

    # -- sampling -------------------------------------------------------------------------
    def sample(self, n_data: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Draw ``(parents, indicators)`` by the paper's sequential process (section 2.2.1).

        Datum i joins existing node k with probability ``n_k / (lambda + i)`` or starts a new
        node with probability ``lambda / (lambda + i)`` whose parent is uniform over the root
        and the existing nodes; the data are permuted at random at the end. Nodes are labelled
        in order of creation, so ``parents[k] < k``.
        """
        n = _check_n_data(n_data)
        _check_rng(rng)
        lam = self.growth
        counts = [0]
        parents = [-1]
        c = np.empty(n, dtype=np.int64)
        u = rng.random(n)
        for i in range(n):
            K = len(parents) - 1
            t = u[i] * (lam + i)
            if t < i:
                # an existing node, chosen proportionally to its count
                k = int(np.searchsorted(np.cumsum(counts[1:]), t, side="right")) + 1
                counts[k] += 1
            else:
                parents.append(int(rng.integers(K + 1)))
                counts.append(1)
                k = K + 1
            c[i] = k
        c = c[rng.permutation(n)]
        return np.asarray(parents, dtype=np.int64), c

    # -- density --------------------------------------------------------------------------
    def log_prob(self, parents, indicators, growth: float | None = None) -> float:
        """Exact log P(c, rho | lambda) of docs/model.md section 1, O(K + I).

        ``growth`` overrides ``self.growth`` (useful when updating lambda).
        """
        lam = self.growth if growth is None else _check_growth(growth)
        if backend.compiled():
            p = np.asarray(parents)
            c = np.asarray(indicators)
            if (p.ndim == 1 and c.ndim == 1 and p.size and p.dtype.kind in "iu"
                    and c.dtype.kind in "iu"):  # integer arrays
                value = _log_prob(np.ascontiguousarray(p, dtype=np.int64),
                                  np.ascontiguousarray(c, dtype=np.int64), math.log(lam),
                                  float(gammaln(lam) - gammaln(lam + c.size)))
                if not math.isnan(value):
                    return value
            # not a valid tree: validate says why
        p, c = _tree.validate(parents, indicators)
        K = p.size - 1
        counts = _tree.node_counts(c, K + 1)
        N = _tree.subtree_sizes(p, counts)
        return float(
            K * np.log(lam)
            + gammaln(lam)
            - gammaln(lam + c.size)
            - gammaln(K + 1)
            + np.sum(gammaln(counts[1:] + 1.0) - np.log(N[1:]))
        )

    # -- Gibbs weights --------------------------------------------------------------------
    @staticmethod
    def path_factors(parents, N) -> np.ndarray:
        """``A(p) = prod over a on the path from p up to (not including) the root of N_a/(N_a+1)``.

        Returned as logs for every node p (``A(root) = 1``). ``N`` are subtree sizes; a node
        with ``N = 0`` (an empty leaf, e.g. one that died during a Gibbs sweep) contributes
        nothing, and only its own entry is then meaningless.
        """
        p = np.asarray(parents, dtype=np.int64)
        N = np.asarray(N, dtype=float)
        logA = np.zeros(p.size)
        step = np.zeros(p.size)
        nz = N > 0
        nz[0] = False
        step[nz] = np.log(N[nz]) - np.log1p(N[nz])
        for k in _tree.topological_order(p)[1:]:
            logA[k] = logA[p[k]] + step[k]
        return logA

    def reduced_weights(self, parents, counts, alive=None) -> tuple[np.ndarray, np.ndarray]:
        """Exact log weights for adding one datum to a tree with node ``counts``.

        Returns ``(existing, new)``: joining node k has weight
        ``(n_k + 1) N_k / (N_k + 1) A(rho_k)``; a new leaf under p has ``lambda / (K + 1) A(p)``.
        ``alive`` (boolean, root included) marks the nodes of the tree; the others are empty
        leaves that get weight zero (``-inf``) both ways and do not count in K. Every live
        non-root node must have a count >= 1.
        """
        p = np.ascontiguousarray(parents, dtype=np.int64)
        counts = np.ascontiguousarray(counts, dtype=np.int64)
        alive = (np.ones(p.size, dtype=bool) if alive is None
                 else np.ascontiguousarray(alive, dtype=bool))
        if backend.compiled():
            return reduced_log_weights(p, counts, alive, math.log(self.growth))
        live = np.flatnonzero(alive)
        K = live.size - 1
        anc = _tree.ancestor_matrix(p)  # cached per tree: the sweep's hot path
        N = anc.T @ counts
        N[0] = counts.sum()
        step = np.zeros(p.size)
        nz = N > 0
        nz[0] = False
        step[nz] = np.log(N[nz]) - np.log1p(N[nz])
        logA = anc @ step  # = path_factors(p, N)
        existing = np.full(p.size, -np.inf)
        new = np.full(p.size, -np.inf)
        nodes = live[1:]
        if nodes.size:
            Nk = N[nodes].astype(float)
            existing[nodes] = (np.log(counts[nodes] + 1.0) + np.log(Nk) - np.log1p(Nk)
                               + logA[p[nodes]])
        new[live] = np.log(self.growth) - np.log(K + 1.0) + logA[live]
        return existing, new

    def gibbs_weights(self, parents, indicators, i: int) -> GibbsWeights:
        """Exact log prior weights for re-assigning datum ``i`` (docs/model.md section 1).

        The datum is removed first (all counts are taken without it). If it was the only
        member of a leaf, that leaf is removed and the weights refer to the reduced tree
        (``result.removed`` gives its old label). If it was the only member of an internal
        node it cannot move, and ``result.fixed`` is True.
        """
        p, c = _tree.validate(parents, indicators)
        if not 0 <= i < c.size:
            raise ValueError(f"datum {i} does not exist (0..{c.size - 1})")
        K = p.size - 1
        counts = _tree.node_counts(c, K + 1)
        k = int(c[i])
        counts[k] -= 1
        if counts[k] == 0 and np.any(p == k):
            existing = np.full(K + 1, -np.inf)
            existing[k] = 0.0
            return GibbsWeights(existing, np.full(K + 1, -np.inf), p, counts, True, None)
        removed = None
        if counts[k] == 0:
            keep = np.arange(K + 1) != k
            p = p[keep]
            p[p > k] -= 1
            counts = counts[keep]
            removed = k
        existing, new = self.reduced_weights(p, counts)
        return GibbsWeights(existing, new, p, counts, False, removed)

    # -- growth ---------------------------------------------------------------------------
    def update_growth(
        self, K: int, n_data: int, rng: np.random.Generator, a: float, b: float, growth=None
    ) -> float:
        """One Escobar & West (1995) auxiliary-variable update of lambda ~ Gamma(a, rate b).

        lambda enters the prior only through ``lambda^K Gamma(lambda) / Gamma(lambda + I)``
        (docs/model.md section 1), so the Dirichlet-process update applies unchanged: draw
        ``eta ~ Beta(lambda + 1, I)``, then lambda from the two-component Gamma mixture.
        Returns the new value (``self.growth`` is not changed); ``growth`` overrides the
        current value.
        """
        _check_rng(rng)
        lam = self.growth if growth is None else _check_growth(growth)
        a = float(a)
        b = float(b)
        if not (a > 0 and b > 0 and np.isfinite(a) and np.isfinite(b)):
            raise ValueError(f"the Gamma prior on lambda needs a > 0 and b > 0, got a={a}, b={b}")
        K = int(K)
        n = _check_n_data(n_data)
        if not 1 <= K <= n:
            raise ValueError(f"K must lie in 1..n_data, got K={K}, n_data={n}")
        eta = rng.beta(lam + 1.0, n)
        rate = b - np.log(eta)
        odds = (a + K - 1.0) / (n * rate)
        shape = a + K if rng.random() < odds / (1.0 + odds) else a + K - 1.0
        return float(rng.gamma(shape, 1.0 / rate))


def growth_log_posterior(lam, K: int, n_data: int, a: float, b: float):
    """Unnormalised log p(lambda | K) under a Gamma(a, rate b) prior (vectorised in lambda)."""
    lam = np.asarray(lam, dtype=float)
    return (a - 1.0 + K) * np.log(lam) - b * lam + gammaln(lam) - gammaln(lam + n_data)


def _check_n_data(n_data) -> int:
    n = int(n_data)
    if n != n_data or n < 1:
        raise ValueError(f"n_data must be a positive integer, got {n_data!r}")
    return n


def _check_rng(rng) -> None:
    if not isinstance(rng, np.random.Generator):
        raise ValueError(
            f"rng must be a numpy.random.Generator (np.random.default_rng(seed)), got {type(rng)!r}"
        )


@njit(cache=True)
def reduced_log_weights(parents, counts, alive, log_growth):
    """:meth:`TreePrior.reduced_weights` as a compiled kernel (the numpy body is its
    oracle): subtree counts and path factors by walking each node's path to the root."""
    K1 = parents.size
    N = subtree_counts(parents, counts)
    n_live = 0
    for k in range(K1):
        n_live += alive[k]
    step = np.zeros(K1)
    for k in range(1, K1):
        if N[k] > 0:
            step[k] = math.log(N[k]) - math.log1p(N[k])
    logA = np.zeros(K1)
    for k in range(1, K1):
        j = k
        while j > 0:
            logA[k] += step[j]
            j = parents[j]
    existing = np.full(K1, -np.inf)
    new = np.full(K1, -np.inf)
    log_new = log_growth - math.log(n_live)  # n_live = K + 1
    for k in range(K1):
        if not alive[k]:
            continue
        new[k] = log_new + logA[k]
        if k > 0:
            existing[k] = (math.log(counts[k] + 1.0) + math.log(N[k]) - math.log1p(N[k])
                           + logA[parents[k]])
    return existing, new


@njit(cache=True)
def _log_prob(parents, indicators, log_lam, lgamma_ratio):
    """:meth:`TreePrior.log_prob` as a compiled kernel, from ``log lambda`` and
    ``log Gamma(lambda) - log Gamma(lambda + I)``; NaN for anything that is not a valid tree
    with data (the caller then lets ``validate`` raise)."""
    K1 = parents.size
    K = K1 - 1
    if parents[0] != -1:
        return math.nan
    for k in range(1, K1):
        if parents[k] < 0 or parents[k] >= K1 or parents[k] == k:
            return math.nan
        j, steps = parents[k], 0
        while j > 0:  # a path must reach the root in fewer than K1 steps
            j = parents[j]
            steps += 1
            if steps > K1:
                return math.nan
    counts = np.zeros(K1)
    for i in range(indicators.size):
        k = indicators[i]
        if k < 1 or k > K:
            return math.nan
        counts[k] += 1.0
    for k in range(1, K1):
        if counts[k] == 0.0:
            return math.nan
    N = subtree_counts(parents, counts)
    out = K * log_lam + lgamma_ratio - math.lgamma(K + 1.0)
    for k in range(1, K1):
        out += math.lgamma(counts[k] + 1.0) - math.log(N[k])
    return out


@njit(cache=True)
def subtree_counts(parents, counts):
    """N_k (as floats): the data in the subtree under each non-root node k, k included
    (N_0 = 0), by walking each node's path to the root; parents need not be in tree order."""
    N = np.zeros(parents.size)
    for k in range(1, parents.size):
        j = k
        while j > 0:
            N[j] += counts[k]
            j = parents[j]
    return N
