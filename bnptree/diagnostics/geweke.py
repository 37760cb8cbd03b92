"""The Geweke (2004) joint-distribution test of a move, and batch-means standard errors
(docs/model.md section 9)."""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["GewekeForward", "GewekeResult", "batch_means_se", "geweke_forward",
           "geweke_test"]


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
    """The statistics' names (``k`` or ``k[j]``) and values as one vector, keys sorted."""
    names = []
    for k in sorted(stats):
        n = np.size(stats[k])
        names.extend([k] if n == 1 else [f"{k}[{j}]" for j in range(n)])
    return names, _values(stats)


def _values(stats: dict) -> np.ndarray:
    """The values of :func:`_flatten` alone (what every draw after the first needs)."""
    vals = [np.asarray(stats[k], dtype=float).ravel() for k in sorted(stats)]
    return np.concatenate(vals) if vals else np.zeros(0)


@dataclasses.dataclass(frozen=True)
class GewekeForward:
    """The forward half of a Geweke test (:func:`geweke_forward`): the statistics of
    ``n_forward`` independent draws from the joint, and what they were drawn for."""

    names: list[str]
    draws: np.ndarray
    key: tuple

    @property
    def n_forward(self) -> int:
        return self.draws.shape[0]


def _stat_fn(model, statistics, second_moments):
    base_fn = model.statistics if statistics is None else statistics

    def stat_fn(state, data):
        st = base_fn(state, data)
        if second_moments:
            st = {**st, **{f"{k}^2": np.asarray(v, dtype=float) ** 2 for k, v in st.items()}}
        return st

    return stat_fn


def _key(model, n_markers, n_frames, seed, tree, mask, statistics, second_moments) -> tuple:
    arrays = tuple(None if a is None else np.asarray(a).tobytes()
                   for a in ((None, None) if tree is None else tuple(tree)) + (mask,))
    return (type(model), repr(model), int(n_markers), int(n_frames), seed, arrays, statistics,
            bool(second_moments))


def _rngs(seed):
    """The forward draws' and the chains' Generators of a test with this seed."""
    return tuple(np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))


def geweke_forward(model, *, n_markers: int = 5, n_frames: int = 3, n_forward: int = 4000,
                   seed: int = 0, tree=None, mask=None, statistics=None,
                   second_moments: bool = True) -> GewekeForward:
    """The forward draws of :func:`geweke_test` (same arguments, same draws), to pass as its
    ``forward`` when several moves are tested against one joint."""
    if n_forward < 2:
        raise ValueError("need n_forward >= 2")
    stat_fn = _stat_fn(model, statistics, second_moments)
    prior = {"tree": tree} if mask is None else {"tree": tree, "mask": mask}
    fwd_rng = _rngs(seed)[0]
    names, first = _flatten(stat_fn(*model.sample_prior(n_markers, n_frames, fwd_rng, **prior)))
    fwd = np.empty((n_forward, first.size))
    fwd[0] = first
    for t in range(1, n_forward):
        fwd[t] = _values(stat_fn(*model.sample_prior(n_markers, n_frames, fwd_rng, **prior)))
    return GewekeForward(names, fwd, _key(model, n_markers, n_frames, seed, tree, mask,
                                          statistics, second_moments))


def geweke_test(model, move, *, n_markers: int = 5, n_frames: int = 3, n_forward: int = 4000,
                n_chains: int = 400, n_steps: int = 20, seed: int = 0, tree=None, mask=None,
                redraw_latents: bool = True, statistics=None, second_moments: bool = True,
                forward: GewekeForward | None = None) -> GewekeResult:
    """Geweke (2004) joint-distribution test of ``move`` for ``model`` (docs/model.md section 9).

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
    forward : GewekeForward, optional
        Forward draws from :func:`geweke_forward` for the same model, size, seed, tree, mask
        and statistics (``n_forward`` is then theirs): the same result as without it, for
        less work when several moves are tested against one joint.

    Returns
    -------
    GewekeResult

    Examples
    --------
    >>> from bnptree import StickFigureModel, moves
    >>> res = geweke_test(StickFigureModel.paper(), moves.NoisePrecisions(), n_forward=200,
    ...                   n_chains=20, n_steps=4)
    >>> res.z.shape == (len(res.names),)
    True
    """
    if n_forward < 2 or n_chains < 2 or n_steps < 1:
        raise ValueError("need n_forward >= 2, n_chains >= 2 and n_steps >= 1")
    key = _key(model, n_markers, n_frames, seed, tree, mask, statistics, second_moments)
    if forward is None:
        forward = geweke_forward(model, n_markers=n_markers, n_frames=n_frames,
                                 n_forward=n_forward, seed=seed, tree=tree, mask=mask,
                                 statistics=statistics, second_moments=second_moments)
    elif forward.key != key:
        raise ValueError("forward was drawn for another model, size, seed, tree, mask or "
                         "statistics than this test's")
    names, fwd, n_forward = forward.names, forward.draws, forward.n_forward
    stat_fn = _stat_fn(model, statistics, second_moments)
    prior = {"tree": tree} if mask is None else {"tree": tree, "mask": mask}
    chain_rng = _rngs(seed)[1]
    keep = range(n_steps // 2, n_steps)
    chain_means = np.empty((n_chains, len(names)))
    for ch in range(n_chains):
        state, data = model.sample_prior(n_markers, n_frames, chain_rng, **prior)
        acc = np.zeros(len(names))
        for t in range(n_steps):
            state, _ = move.step(state, model, data, chain_rng)
            state, data = model.sample_data(state, chain_rng, data=data,
                                            latents=redraw_latents)
            if t in keep:
                acc += _values(stat_fn(state, data))
        chain_means[ch] = acc / len(keep)
    fm, fse = fwd.mean(0), fwd.std(0, ddof=1) / np.sqrt(n_forward)
    cm, cse = chain_means.mean(0), chain_means.std(0, ddof=1) / np.sqrt(n_chains)
    se = np.sqrt(fse**2 + cse**2)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(se > 0, (cm - fm) / se, np.where(np.isclose(cm, fm), 0.0, np.inf))
    return GewekeResult(names, fm, fse, cm, cse, z, n_forward, n_chains, n_steps)
