"""Checks of correctness that users can run on their own models and moves.

- :func:`batch_means_se`: Monte Carlo standard error of a chain's mean (batch means);
- :func:`geweke_test`: the joint-distribution test of a move (MODEL.md section 9);
- :func:`emcee_crosscheck`: a move schedule against emcee on a fixed tree.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = [
    "CrossCheckResult",
    "GewekeResult",
    "adjusted_rand_index",
    "batch_means_se",
    "emcee_crosscheck",
    "geweke_test",
    "purity",
]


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


@dataclasses.dataclass
class GewekeResult:
    """The outcome of :func:`geweke_test`: one z-score per scalar statistic.

    ``z = (chain mean - forward mean) / sqrt(se_chain^2 + se_forward^2)``; a correct move gives
    z-scores that are standard normal, so ``max |z|`` beyond about 4 flags an error.
    """

    names: list[str]
    forward_mean: np.ndarray
    forward_se: np.ndarray
    chain_mean: np.ndarray
    chain_se: np.ndarray
    z: np.ndarray
    n_forward: int
    n_chains: int
    n_steps: int

    @property
    def max_abs_z(self) -> float:
        return float(np.max(np.abs(self.z))) if self.z.size else 0.0

    def passed(self, threshold: float = 4.0) -> bool:
        return self.max_abs_z <= threshold

    def worst(self, n: int = 5) -> list[tuple[str, float]]:
        order = np.argsort(-np.abs(self.z))[:n]
        return [(self.names[j], float(self.z[j])) for j in order]

    def summary(self) -> str:
        worst = ", ".join(f"{k}: {v:+.2f}" for k, v in self.worst())
        return (f"Geweke test: {len(self.names)} statistics, max |z| = {self.max_abs_z:.2f} "
                f"({self.n_forward} forward draws, {self.n_chains} chains x {self.n_steps} "
                f"steps); largest: {worst}")


def _flatten(stats: dict) -> tuple[list[str], np.ndarray]:
    names, vals = [], []
    for k in sorted(stats):
        v = np.asarray(stats[k], dtype=float).ravel()
        if v.size == 1:
            names.append(k)
        else:
            names.extend(f"{k}[{j}]" for j in range(v.size))
        vals.append(v)
    return names, np.concatenate(vals) if vals else np.zeros(0)


def geweke_test(model, move, n_markers: int = 5, n_frames: int = 3, n_forward: int = 4000,
                n_chains: int = 400, n_steps: int = 20, seed: int = 0, tree=None, mask=None,
                redraw_latents: bool = True, statistics=None,
                second_moments: bool = True) -> GewekeResult:
    """Geweke (2004) joint-distribution test of ``move`` for ``model`` (MODEL.md section 9).

    Forward draws of (state, data) from ``model.sample_prior`` are compared with states of
    ``n_chains`` chains, each started from an independent prior draw and alternating
    ``move.step`` with ``model.sample_data`` (which redraws the data, and the datum latents
    when ``redraw_latents``). If the move leaves the joint invariant, every state of every
    chain is an exact draw from the joint, so the chain averages (over the second half of
    each chain; chains independent) estimate the same expectations as the forward draws. This
    holds even for a move that changes only one block (it need not be ergodic).

    Parameters
    ----------
    model, move
        Anything implementing the Model protocol, and a move (``step`` method).
    n_markers, n_frames
        Problem size (small: the test is about exactness, not scale).
    tree : (parents, indicators), optional
        Hold the tree fixed (the joint is then conditional on it).
    mask : (I, F) bool, optional
        Observed entries (for testing missing-data handling).
    redraw_latents : bool
        Whether the data step also redraws datum latents (set False to test a latent move).
    statistics : callable, optional
        ``statistics(state, data) -> dict`` (default: ``model.statistics``).
    second_moments : bool
        Also compare the squares of the statistics (catches errors in variances).

    Returns
    -------
    GewekeResult

    Examples
    --------
    >>> from bnptree import StickFigureModel, moves
    >>> res = geweke_test(StickFigureModel(), moves.NoisePrecisions(), n_forward=200,
    ...                   n_chains=20, n_steps=4)
    >>> res.z.shape == (len(res.names),)
    True
    """
    base_fn = model.statistics if statistics is None else statistics

    def stat_fn(state, data):
        st = base_fn(state, data)
        if second_moments:
            st = {**st, **{f"{k}^2": np.asarray(v, dtype=float) ** 2 for k, v in st.items()}}
        return st

    if n_forward < 2 or n_chains < 2 or n_steps < 1:
        raise ValueError("need n_forward >= 2, n_chains >= 2 and n_steps >= 1")
    ss = np.random.SeedSequence(seed)
    fwd_rng, chain_rng = (np.random.default_rng(s) for s in ss.spawn(2))
    names, first = _flatten(stat_fn(*model.sample_prior(n_markers, n_frames, fwd_rng,
                                                          tree=tree, mask=mask)))
    fwd = np.empty((n_forward, first.size))
    fwd[0] = first
    for t in range(1, n_forward):
        fwd[t] = _flatten(stat_fn(*model.sample_prior(n_markers, n_frames, fwd_rng, tree=tree,
                                                       mask=mask)))[1]
    keep = range(n_steps // 2, n_steps)
    chain_means = np.empty((n_chains, first.size))
    for ch in range(n_chains):
        state, data = model.sample_prior(n_markers, n_frames, chain_rng, tree=tree, mask=mask)
        acc = np.zeros(first.size)
        for t in range(n_steps):
            state, _ = move.step(state, model, data, chain_rng)
            state, data = model.sample_data(state, chain_rng, data=data,
                                            latents=redraw_latents)
            if t in keep:
                acc += _flatten(stat_fn(state, data))[1]
        chain_means[ch] = acc / len(keep)
    fm, fse = fwd.mean(0), fwd.std(0, ddof=1) / np.sqrt(n_forward)
    cm, cse = chain_means.mean(0), chain_means.std(0, ddof=1) / np.sqrt(n_chains)
    se = np.sqrt(fse**2 + cse**2)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(se > 0, (cm - fm) / se, np.where(np.isclose(cm, fm), 0.0, np.inf))
    return GewekeResult(names, fm, fse, cm, cse, z, n_forward, n_chains, n_steps)


@dataclasses.dataclass
class CrossCheckResult:
    """The outcome of :func:`emcee_crosscheck`: posterior means and sds from both samplers.

    ``z_mean`` compares the means and ``z_second`` the second moments (so the standard
    deviations), each with the Monte Carlo standard errors of both runs (batch means).
    """

    names: list[str]
    kernel_mean: np.ndarray
    kernel_sd: np.ndarray
    emcee_mean: np.ndarray
    emcee_sd: np.ndarray
    z_mean: np.ndarray
    z_second: np.ndarray
    emcee_acceptance: float

    @property
    def max_abs_z(self) -> float:
        return float(max(np.max(np.abs(self.z_mean)), np.max(np.abs(self.z_second))))

    def summary(self) -> str:
        rows = [f"{'parameter':>14} {'kernel mean':>12} {'emcee mean':>11} {'kernel sd':>10} "
                f"{'emcee sd':>9} {'z(mean)':>8} {'z(2nd)':>7}"]
        for j, n in enumerate(self.names):
            rows.append(f"{n:>14} {self.kernel_mean[j]:12.4f} {self.emcee_mean[j]:11.4f} "
                        f"{self.kernel_sd[j]:10.4f} {self.emcee_sd[j]:9.4f} "
                        f"{self.z_mean[j]:8.2f} {self.z_second[j]:7.2f}")
        rows.append(f"max |z| = {self.max_abs_z:.2f}; emcee acceptance "
                    f"{self.emcee_acceptance:.2f}")
        return "\n".join(rows)


def _crosscheck_stats(model, state, vector) -> tuple[list[str], np.ndarray]:
    names, vals, pos = [], [], 0
    for field, idx, tr in model.continuous_fields(state):
        n = np.asarray(getattr(state, field)[idx]).size
        v = vector[..., pos: pos + n]
        pos += n
        if tr == "angle":
            names += [f"cos {field}[{j}]" for j in range(n)] + [f"sin {field}[{j}]"
                                                               for j in range(n)]
            vals += [np.cos(v), np.sin(v)]
        else:
            label = f"log {field}" if tr == "log" else field
            names += [f"{label}[{j}]" for j in range(n)]
            vals.append(v)
    return names, np.concatenate(vals, axis=-1)


def _ensemble_se(x) -> np.ndarray:
    """Standard error of the mean of an emcee chain (steps, walkers, dim) from its integrated
    autocorrelation time (emcee.autocorr, averaged over walkers as Goodman & Weare advise)."""
    import emcee

    tau = emcee.autocorr.integrated_time(x, c=5, tol=0, quiet=True)
    n_steps, n_walkers = x.shape[:2]
    return x.std(axis=(0, 1)) * np.sqrt(np.maximum(tau, 1.0) / (n_steps * n_walkers))


def emcee_crosscheck(model, kernel, state, data, n_draws: int = 4000, n_walkers: int | None = None,
                     n_emcee_steps: int = 4000, seed: int = 0, burn: float = 0.25
                     ) -> CrossCheckResult:
    """Compare a move schedule with emcee on the same log joint, for a fixed tree.

    The ``kernel`` (any move; it must keep the tree fixed) runs ``n_draws`` steps from
    ``state``. emcee's affine-invariant ensemble then samples the continuous parameters
    (``model.to_vector``: log precisions, joints, angles, local positions) under
    ``model.log_joint`` plus the log Jacobian, its walkers started at kernel draws. Means and
    second moments of every parameter (cos and sin for angles) are compared with batch-means
    standard errors. The model must provide ``continuous_fields``, ``to_vector`` and
    ``from_vector``.
    """
    import emcee

    ss = np.random.SeedSequence(seed)
    krng, erng = (np.random.default_rng(s) for s in ss.spawn(2))
    draws = []
    for _ in range(n_draws):
        state, _ = kernel.step(state, model, data, krng)
        draws.append(model.to_vector(state))
    draws = np.array(draws)
    keep = draws[int(burn * n_draws):]
    names, kstats = _crosscheck_stats(model, state, keep)

    template = state

    def log_prob(v):
        try:
            st, logjac = model.from_vector(template, v)
            out = model.log_joint(st, data) + logjac
        except (ValueError, FloatingPointError):
            return -np.inf
        return out if np.isfinite(out) else -np.inf

    dim = draws.shape[1]
    n_walkers = 2 * dim + 8 if n_walkers is None else int(n_walkers)
    if n_walkers < 2 * dim:
        raise ValueError(f"emcee needs at least {2 * dim} walkers for {dim} parameters")
    start = keep[erng.choice(len(keep), n_walkers, replace=len(keep) < n_walkers)]
    sampler = emcee.EnsembleSampler(n_walkers, dim, log_prob)
    # emcee draws from a legacy RandomState: seed it from our generator (reproducible)
    sampler.random_state = np.random.RandomState(int(erng.integers(2**31))).get_state()
    sampler.run_mcmc(start, n_emcee_steps, progress=False)
    chain = sampler.get_chain(discard=int(burn * n_emcee_steps))  # (steps, walkers, dim)
    _, estats = _crosscheck_stats(model, state, chain)  # (steps, walkers, stats)
    km, k2 = kstats.mean(0), (kstats**2).mean(0)
    em, e2 = estats.mean((0, 1)), (estats**2).mean((0, 1))
    z_mean = (km - em) / np.sqrt(batch_means_se(kstats) ** 2 + _ensemble_se(estats) ** 2)
    z_second = (k2 - e2) / np.sqrt(batch_means_se(kstats**2) ** 2
                                   + _ensemble_se(estats**2) ** 2)
    return CrossCheckResult(names, km, np.sqrt(k2 - km**2), em,
                            np.sqrt(np.maximum(e2 - em**2, 0)), z_mean, z_second,
                            float(np.mean(sampler.acceptance_fraction)))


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
