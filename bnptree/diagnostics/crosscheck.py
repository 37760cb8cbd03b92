"""A move schedule against emcee on a fixed tree: the continuous posterior two ways."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..core.rotations import rotvec_to_matrix
from ..engine.protocols import VectorParameters
from .geweke import batch_means_se

__all__ = ["CrossCheckResult", "emcee_crosscheck"]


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
        n = np.asarray(getattr(state, field))[idx].size
        if tr == "rotation":
            n //= 3  # a rotation vector for each 3 x 3 matrix
        v = vector[..., pos: pos + n]
        pos += n
        if tr == "angle":
            names += [f"cos {field}[{j}]" for j in range(n)] + [f"sin {field}[{j}]"
                                                               for j in range(n)]
            vals += [np.cos(v), np.sin(v)]
        elif tr == "rotation":  # n // 3 rotation vectors: compare the matrices' entries
            m = rotvec_to_matrix(v.reshape(v.shape[:-1] + (n // 3, 3)))
            names += [f"{field}[{j}]{a}{b}" for j in range(n // 3) for a in range(3)
                      for b in range(3)]
            vals.append(m.reshape(v.shape[:-1] + (9 * (n // 3),)))
        else:
            label = {"log": f"log {field}", "frames": "anchor"}.get(tr, field)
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


def emcee_crosscheck(model, kernel, state, data, *, n_draws: int = 4000,
                     n_walkers: int | None = None, n_emcee_steps: int = 4000, seed: int = 0,
                     burn: float = 0.25) -> CrossCheckResult:
    """Compare a move schedule with emcee on the same log joint, for a fixed tree.

    The ``kernel`` (any move; it must keep the tree fixed) runs ``n_draws`` steps from
    ``state``. emcee's affine-invariant ensemble then samples the continuous parameters
    (``model.to_vector``: log precisions, joints, angles or rotation vectors, local
    positions) under
    ``model.log_joint`` plus the log Jacobian, its walkers started at kernel draws. Means and
    second moments of every parameter (cos and sin for angles) are compared with batch-means
    standard errors. The model must be :class:`~bnptree.engine.protocols.VectorParameters`.
    """
    import emcee

    if not isinstance(model, VectorParameters):
        raise ValueError(f"emcee_crosscheck needs a model with continuous_fields, to_vector "
                         f"and from_vector (VectorParameters); {type(model).__name__} has not")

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
