"""von Mises over the whole kappa range, the product helper, and the slice sampler."""

import math

import numpy as np
import pytest
from scipy import integrate, special, stats

from bnptree.core.distributions import (
    gamma_logpdf,
    log_i0,
    mean_resultant_length,
    slice_sample,
    vonmises_logpdf,
    vonmises_product,
    vonmises_sample,
)
from bnptree.diagnostics import batch_means_se


@pytest.mark.parametrize("kappa", [0.0, 1e-8, 1.0, 1e3, 1e6])
def test_vonmises_circular_moments(kappa):
    rng = np.random.default_rng(int(kappa * 7) % 1000 + 1)
    mu = 2.5
    n = 200_000
    th = vonmises_sample(mu, kappa, rng, size=n)
    assert np.all((th >= -np.pi) & (th < np.pi))
    d = th - mu
    A1 = mean_resultant_length(kappa)
    A2 = special.ive(2, kappa) / special.i0e(kappa)
    # E[cos d] = A1, E[sin d] = 0, E[cos 2d] = A2; circular variance 1 - A1
    var_cos = (1 + A2) / 2 - A1**2
    var_sin = (1 - A2) / 2
    one_minus_cos = 2 * np.sin(d / 2) ** 2  # = 1 - cos d, without cancellation
    z_cos = (one_minus_cos.mean() - (1 - A1)) / np.sqrt(max(var_cos, 1e-300) / n)
    z_sin = np.sin(d).mean() / np.sqrt(max(var_sin, 1e-300) / n)
    assert abs(z_cos) < 5, z_cos
    assert abs(z_sin) < 5, z_sin
    if kappa >= 1e3:
        # Gaussian limit: the angular variance is 1 / kappa
        var = np.mean(np.angle(np.exp(1j * d)) ** 2)
        assert var == pytest.approx(1 / kappa, rel=0.02)


def test_log_i0_is_stable():
    for k in [0.0, 1e-8, 0.5, 10.0, 700.0]:
        assert log_i0(k) == pytest.approx(np.log(special.i0(k)), rel=1e-12, abs=1e-15)
    # where i0 overflows, log I0 ~ k - 0.5 log(2 pi k)
    for k in [1e4, 1e8]:
        asym = k - 0.5 * np.log(2 * np.pi * k) + np.log1p(1 / (8 * k))
        assert log_i0(k) == pytest.approx(asym, rel=1e-12)
    assert np.isfinite(log_i0(1e8))


def test_vonmises_logpdf_normalises():
    for kappa in [0.0, 0.3, 5.0, 400.0]:
        grid = np.linspace(-np.pi, np.pi, 200_001)
        dens = np.exp(vonmises_logpdf(grid, 0.7, kappa))
        assert integrate.trapezoid(dens, grid) == pytest.approx(1.0, rel=1e-6)
        assert vonmises_logpdf(0.2, 0.7, kappa) == pytest.approx(
            stats.vonmises.logpdf(0.2, kappa, loc=0.7) if kappa > 0 else -np.log(2 * np.pi)
        )
    with pytest.raises(ValueError, match="kappa"):
        vonmises_logpdf(0.0, 0.0, -1.0)
    with pytest.raises(ValueError, match="kappa"):
        vonmises_sample(0.0, np.inf, np.random.default_rng(0))


def test_vonmises_product_identity():
    rng = np.random.default_rng(3)
    for _ in range(50):
        m1, m2 = rng.uniform(-np.pi, np.pi, 2)
        k1, k2 = rng.exponential(3.0, 2)
        th = rng.uniform(-np.pi, np.pi)
        mu, r = vonmises_product(m1, k1, m2, k2)
        lhs = vonmises_logpdf(th, m1, k1) + vonmises_logpdf(th, m2, k2)
        rhs = vonmises_logpdf(th, mu, r) + log_i0(r) - np.log(2 * np.pi) - log_i0(k1) - log_i0(k2)
        assert lhs == pytest.approx(rhs, abs=1e-10)


def run_slice(logp, x0, n, rng, **kw):
    x, out = x0, np.empty(n)
    lp = None
    for t in range(n):
        x, lp, _ = slice_sample(x, logp, rng, log_density_x0=lp, **kw)
        out[t] = x
    return out


def test_slice_sampler_recovers_a_gamma():
    shape, rate = 3.0, 2.0
    rng = np.random.default_rng(5)
    xs = run_slice(lambda x: float(gamma_logpdf(x, shape, rate)), 1.0, 20_000, rng,
                   width=1.0, lower=0.0)
    z = (xs.mean() - shape / rate) / batch_means_se(xs)
    assert abs(z) < 4, z
    ks = stats.kstest(xs[::10], stats.gamma(shape, scale=1 / rate).cdf)
    assert ks.pvalue > 1e-3, ks


def test_slice_sampler_recovers_a_bimodal_target():
    w, m1, s1, m2, s2 = 0.3, -3.0, 0.5, 2.0, 0.7

    def log_normal(x, m, s):  # scipy.stats.norm.logpdf without its per-call overhead
        return -0.5 * ((x - m) / s) ** 2 - math.log(s) - 0.5 * math.log(2 * math.pi)

    def logp(x):
        return np.logaddexp(math.log(w) + log_normal(x, m1, s1),
                            math.log(1 - w) + log_normal(x, m2, s2))

    rng = np.random.default_rng(9)
    xs = run_slice(logp, 0.0, 40_000, rng, width=3.0, max_steps=50)
    st_ = np.column_stack([xs, xs < 0, xs**2])
    truth = [w * m1 + (1 - w) * m2, w,
             w * (s1**2 + m1**2) + (1 - w) * (s2**2 + m2**2)]
    z = (st_.mean(axis=0) - truth) / batch_means_se(st_)
    assert np.all(np.abs(z) < 4), z


def test_slice_sampler_mutant_without_shrinkage_is_caught():
    # a broken sampler (accepting the first uniform point of the stepped-out interval, no
    # shrinkage, no rejection) must fail the same check
    shape, rate = 3.0, 2.0
    rng = np.random.default_rng(5)
    x, xs = 1.0, np.empty(20_000)
    for t in range(xs.size):
        left = max(x - rng.random(), 0.0)
        x = left + rng.random()
        xs[t] = x
    z = (xs.mean() - shape / rate) / batch_means_se(xs)
    assert abs(z) > 4


def test_slice_sampler_rejects_bad_starts():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="zero density"):
        slice_sample(-1.0, lambda x: float(gamma_logpdf(x, 2.0, 1.0)), rng)
    with pytest.raises(ValueError, match="width"):
        slice_sample(1.0, lambda x: 0.0, rng, width=0.0)
