"""The matrix Fisher distribution on SO(3): its normalising constant against independent
computations, its sampler against the density (docs/model.md section 10)."""

import numpy as np
import pytest
from scipy import integrate, special, stats
from scipy.spatial.transform import Rotation

from bnptree.core import matrix_fisher as mf


def reference_log_c(s1, s2, s3):
    """The one-dimensional integral by adaptive quadrature, unscaled (moderate s only)."""
    def f(u):
        return (0.5 * special.i0((s1 - s2) * (1 - u) / 2) * special.i0((s1 + s2) * (1 + u) / 2)
                * np.exp(s3 * u))
    return np.log(integrate.quad(f, -1, 1, epsabs=0, epsrel=1e-13, limit=200)[0])


def haar(n, seed):
    return Rotation.random(n, random_state=seed).as_matrix()


@pytest.mark.parametrize("s", [(1, 1, 1), (2, 0.5, -0.3), (3, 1, 0.2), (10, 5, -2),
                               (50, 40, 30), (100, 1, -1), (0.01, 0, 0), (300, 200, 100),
                               (300, 299, -298), (200, 0.5, 0.1)])
def test_log_normaliser_matches_quadrature(s):
    assert mf.mf_log_normaliser_s(*s) == pytest.approx(reference_log_c(*s), rel=1e-12,
                                                       abs=1e-13)


def test_log_normaliser_is_the_haar_mean():
    assert mf.mf_log_normaliser_s(0.0, 0.0, 0.0) == pytest.approx(0.0, abs=1e-14)
    R = haar(2_000_000, 1)
    for s in [(1, 1, 1), (2, 0.5, -0.3), (3, 1, 0.2)]:
        v = np.exp(np.einsum("j,njj->n", np.array(s), R))
        se = v.std() / v.mean() / np.sqrt(v.size)
        assert abs(np.log(v.mean()) - mf.mf_log_normaliser_s(*s)) < 4 * se


@pytest.mark.parametrize("k", [1e2, 1e4, 1e6, 1e8])
def test_log_normaliser_at_large_concentration(k):
    """Laplace's method at the mode: c(k, k, k) ~ e^{3k} / (sqrt(pi) (4 k)^{3/2}) (1 + O(1/k))."""
    laplace = 3 * k - 0.5 * np.log(np.pi) - 1.5 * np.log(4 * k)
    got = mf.mf_log_normaliser_s(k, k, k)
    assert np.isfinite(got)
    assert abs(got - laplace) < 0.3 / k + 1e-15 * 3 * k


def test_log_normaliser_symmetries():
    """Permutations and an even number of sign changes leave c unchanged (conjugation by
    and multiplication with rotations), though the integral is not written symmetrically."""
    s = (3.0, 2.0, 1.0)
    want = mf.mf_log_normaliser_s(*s)
    for p in [(1, 0, 2), (2, 1, 0), (0, 2, 1), (2, 0, 1)]:
        assert mf.mf_log_normaliser_s(*(s[i] for i in p)) == pytest.approx(want, rel=1e-12)
    for sign in [(-1, -1, 1), (-1, 1, -1), (1, -1, -1)]:
        flipped = [a * b for a, b in zip(s, sign, strict=True)]
        assert mf.mf_log_normaliser_s(*flipped) == pytest.approx(want, rel=1e-12)


def test_proper_svd_and_general_parameter():
    rng = np.random.default_rng(3)
    for _ in range(20):
        F = rng.normal(size=(3, 3)) * 4
        U, s, V = mf.proper_svd(F)
        assert np.allclose(U @ np.diag(s) @ V.T, F, atol=1e-12)
        assert np.linalg.det(U) == pytest.approx(1.0) and np.linalg.det(V) == pytest.approx(1.0)
        assert s[0] >= s[1] >= abs(s[2]) and np.sign(s[2]) == np.sign(np.linalg.det(F))
        assert mf.mf_log_normaliser(F) == pytest.approx(reference_log_c(*s), rel=1e-11)


SVD_CASES = [np.zeros((3, 3)), np.eye(3), -np.eye(3), np.diag([1.0, 1.0, 0.0]),
             np.diag([5.0, 0.0, 0.0]), np.outer([1.0, 2.0, 3.0], [3.0, 1.0, 0.5]),
             np.diag([3.0, 3.0, 3.0]), np.diag([1e6, 1e6, -1e6]), np.diag([2.0, -1.0, 1e-12])]


def test_proper_svd_kernel_matches_lapack():
    """The Jacobi SVD against its LAPACK oracle: the same singular values (with det F's
    sign on the last), rotations U and V that reproduce F, on random parameters over twelve
    orders of magnitude and on rank-deficient and repeated-value ones."""
    rng = np.random.default_rng(21)
    cases = [rng.normal(size=(3, 3)) * 10 ** rng.uniform(-3, 9) for _ in range(500)]
    for F in cases + SVD_CASES:
        U, s, V = mf.proper_svd(F)
        _, s_ref, _ = mf.proper_svd_numpy(F)
        scale = max(np.abs(F).max(), 1e-300)
        np.testing.assert_allclose(s, s_ref, rtol=0, atol=1e-14 * scale)
        np.testing.assert_allclose(U @ np.diag(s) @ V.T, F, rtol=0, atol=1e-14 * scale)
        for Q in (U, V):
            np.testing.assert_allclose(Q.T @ Q, np.eye(3), atol=1e-14)
            assert np.linalg.det(Q) == pytest.approx(1.0, abs=1e-14)
        assert s[0] >= s[1] >= abs(s[2]) - 1e-14 * scale


@pytest.mark.parametrize("lam", [(0, 0, 0, 0), (0, 1, 2, 3), (0, 0, 5, 5), (0, 1e-9, 1e3, 1e6),
                                 (0, 2e6, 2e6, 4e6)])
def test_envelope_b_is_the_root(lam):
    lam = np.asarray(lam, dtype=float)
    b = mf._envelope_b(lam)
    assert 1.0 <= b <= 4.0
    assert np.sum(1.0 / (b + 2.0 * lam)) == pytest.approx(1.0, rel=1e-13)


def test_logpdf_normalises():
    F = np.array([[1.0, 0.5, 0.0], [-0.3, 2.0, 0.2], [0.1, 0.0, 0.7]])
    R = haar(400_000, 2)
    dens = np.exp(mf.matrix_fisher_logpdf(R, F))
    assert dens.mean() == pytest.approx(1.0, abs=4 * dens.std() / np.sqrt(dens.size))


def uniform_angle_cdf(w):
    """The rotation angle of a Haar rotation has density (1 - cos w) / pi on [0, pi]."""
    return (w - np.sin(w)) / np.pi


def test_sampler_at_zero_is_haar():
    R = mf.matrix_fisher_sample(np.zeros((3, 3)), np.random.default_rng(4), size=50_000)
    assert stats.kstest(mf.rotation_angle(R), uniform_angle_cdf).pvalue > 1e-3
    assert np.allclose(np.mean(R**2, axis=0), 1 / 3, atol=0.01)


def diagonal_mean(s):
    """E[R_jj] under MF(diag(s)) = d log c / d s_j (central differences)."""
    g = np.empty(3)
    for j in range(3):
        h = 1e-5 * max(1.0, abs(s[j]))
        e = np.zeros(3)
        e[j] = h
        g[j] = (mf.mf_log_normaliser_s(*(s + e)) - mf.mf_log_normaliser_s(*(s - e))) / (2 * h)
    return g


def diagonal_z(R, s):
    """z-scores of the sample means of ``1 - R_jj`` against ``1 - d log c / d s_j``."""
    one_minus = 1 - np.stack([R[:, j, j] for j in range(3)])
    want = 1 - diagonal_mean(np.asarray(s, dtype=float))
    return (one_minus.mean(axis=1) - want) / (one_minus.std(axis=1) / np.sqrt(R.shape[0]))


CONCENTRATIONS = [(1e-8, 1e-8, 1e-8), (1, 1, 1), (2, 0.5, -0.3), (30, 5, 1), (1e3, 1e3, -1e3),
                  (1e3, 10, 0), (1e6, 1e6, 1e6)]


@pytest.mark.parametrize("s", CONCENTRATIONS)
def test_sampler_mean_matches_the_normaliser(s):
    R = mf.matrix_fisher_sample(np.diag(s), np.random.default_rng(5), size=40_000)
    assert np.allclose(R @ np.swapaxes(R, 1, 2), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0, atol=1e-12)
    z = diagonal_z(R, s)
    assert np.all(np.abs(z) < 4.5), z
    off = R[:, [0, 0, 1, 1, 2, 2], [1, 2, 0, 2, 0, 1]]
    assert np.all(np.abs(off.mean(axis=0)) < 4.5 * off.std(axis=0) / np.sqrt(R.shape[0]) + 1e-12)


def test_sampler_rotates_with_the_parameter():
    """E[R] under MF(U S V^T) is U E_S[R] V^T; second moments against importance-weighted
    Haar draws."""
    rng = np.random.default_rng(6)
    U, V = haar(2, 7)
    s = np.array([2.0, 0.5, -0.3])
    F = U @ np.diag(s) @ V.T
    R = mf.matrix_fisher_sample(F, rng, size=60_000)
    want = U @ np.diag(diagonal_mean(s)) @ V.T
    se = R.std(axis=0) / np.sqrt(R.shape[0])
    assert np.all(np.abs(R.mean(axis=0) - want) < 4.5 * se)
    H = haar(400_000, 8)
    w = np.exp(np.einsum("ab,nab->n", F, H) - mf.mf_log_normaliser(F))
    m2 = np.einsum("n,nab->ab", w, H**2) / H.shape[0]
    se2 = (R**2).std(axis=0) / np.sqrt(R.shape[0])
    assert np.all(np.abs((R**2).mean(axis=0) - m2) < 4.5 * se2 + 0.005)


def test_draws_follow_the_generator():
    F = np.diag([5.0, 2.0, 1.0])
    a = mf.matrix_fisher_sample(F, np.random.default_rng(9), size=10)
    b = mf.matrix_fisher_sample(F, np.random.default_rng(9), size=10)
    assert np.array_equal(a, b)
    with pytest.raises(ValueError, match="3 x 3"):
        mf.matrix_fisher_sample(np.eye(2), np.random.default_rng(0))
    with pytest.raises(ValueError, match="finite"):
        mf.matrix_fisher_sample(np.full((3, 3), np.nan), np.random.default_rng(0))


def envelope_only(s, rng, n):
    """A planted mutant: the angular central Gaussian envelope's draws, never rejected."""
    c = np.asarray(mf.bingham_coefficients(np.asarray(s, dtype=float)))
    lam = c.max() - c
    b = mf._envelope_b(lam)
    q = rng.standard_normal((n, 4)) / np.sqrt(1 + 2 * lam / b)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return np.stack([mf.quaternion_to_rotation(v) for v in q])


@pytest.mark.parametrize("s", [(2, 0.5, -0.3), (30, 5, 1)])
def test_mean_test_rejects_the_envelope(s):
    z = diagonal_z(envelope_only(s, np.random.default_rng(10), 40_000), s)
    assert np.max(np.abs(z)) > 8, z


@pytest.mark.parametrize("k1, k2", [(1.0, 1.0), (3.0, 0.5), (20.0, 10.0), (0.5, 200.0)])
def test_pair_and_scaled_draws_follow_the_distribution(k1, k2):
    """The decomposition-free draws from MF(k1 P + k2 Q) and MF(k Q): their means against
    ``U diag(d log c / ds) V^T`` of the general parameter."""
    P, Q = haar(2, 11)
    rng = np.random.default_rng(12)
    for F, draw in ((k1 * P + k2 * Q, lambda: mf.mf_draw_pair(rng, k1, P, k2, Q)),
                    (k2 * Q, lambda: mf.mf_draw_scaled(rng, k2, Q))):
        U, s, V = mf.proper_svd(F)
        R = np.array([draw() for _ in range(20_000)])
        assert np.allclose(np.linalg.det(R), 1.0)
        want = U @ np.diag(diagonal_mean(s)) @ V.T
        se = R.std(axis=0) / np.sqrt(R.shape[0])
        assert np.all(np.abs(R.mean(axis=0) - want) < 4.5 * se + 1e-9)


def test_draw_logpdf_matches_the_density():
    F = np.array([[4.0, 1.0, 0.0], [0.5, 2.0, 0.3], [0.0, -0.2, 3.0]])
    R, lq = mf.mf_draw_logpdf(np.random.default_rng(13), F, False, np.eye(3))
    assert lq == pytest.approx(float(mf.matrix_fisher_logpdf(R, F)), rel=1e-12)
    R2, lq2 = mf.mf_draw_logpdf(np.random.default_rng(13), F, True, R)
    assert np.array_equal(R2, R) and lq2 == pytest.approx(lq, rel=1e-14)


@pytest.mark.parametrize("k1, k2", [(1.0, 1.0), (3.0, 3.0), (1.0, 3.0), (0.5, 7.0), (0.0, 2.0),
                                    (2.0, 0.0), (40.0, 40.0), (1e4, 1e4)])
def test_pair_normaliser_interpolant_is_the_quadrature(k1, k2):
    from bnptree.core.matrix_fisher import (
        _PAIR_TABLES,
        mf_log_normaliser_pairs,
        pair_log_normaliser,
    )

    cw = np.concatenate([[-1.0, 1.0, 0.0], np.random.default_rng(0).uniform(-1, 1, 507),
                         -1 + np.geomspace(1e-12, 1e-2, 50)]).reshape(10, 56)
    got = pair_log_normaliser(k1, k2, cw)
    want = mf_log_normaliser_pairs(k1, k2, cw.ravel()).reshape(cw.shape)
    assert got.shape == cw.shape
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-11)
    # the paper's and small concentrations get an interpolant; 1e4 falls back to the
    # quadrature (either way the values are the quadrature's)
    if max(k1, k2) <= 7:
        assert _PAIR_TABLES[(k1, k2)] is not None
    if k1 >= 1e4:
        assert _PAIR_TABLES[(k1, k2)] is None


@pytest.mark.parametrize("k1, k2", [(1.0, 1.0), (0.5, 7.0), (3.0, 0.7)])
def test_pair_series_kernel_is_numpys_chebval(k1, k2):
    # the compiled Clenshaw recurrence against its oracle, numpy's chebval, bit for bit
    from numpy.polynomial import chebyshev

    from bnptree.core.matrix_fisher import _PAIR_TABLES, _pair_series, pair_log_normaliser

    cw = np.random.default_rng(1).uniform(-1.2, 1.2, 400)  # (clipped to [-1, 1])
    got = pair_log_normaliser(k1, k2, cw)
    lo, hi, coef = _PAIR_TABLES[(k1, k2)]
    r = np.sqrt(np.maximum(k1**2 + k2**2 + 2 * k1 * k2 * np.clip(cw, -1, 1), 0.0))
    want = chebyshev.chebval(np.clip((2 * r - lo - hi) / (hi - lo), -1, 1), coef)
    np.testing.assert_array_equal(got, want)
    # two coefficients take the recurrence's short form
    np.testing.assert_array_equal(_pair_series(cw, k1, k2, lo, hi, coef[:2]),
                                  chebyshev.chebval(np.clip((2 * r - lo - hi) / (hi - lo),
                                                            -1, 1), coef[:2]))


def test_bessel_series_is_scipys_i0e():
    """The normaliser's piecewise series against scipy's i0e, across every piece, at the
    pieces' edges, at 0 and far into the tail."""
    from bnptree.core.bessel_series import EDGES, i0e4

    edges = np.array(EDGES)
    x = np.concatenate([np.linspace(0.0, 70.0, 14001), np.geomspace(1e-12, 1e15, 2701),
                        edges, np.nextafter(edges[1:], 0.0), [0.0]])
    x = np.concatenate([x, np.zeros(-x.size % 4)]).reshape(-1, 4)
    got = np.array([i0e4(*row) for row in x]).ravel()
    np.testing.assert_allclose(got, special.i0e(x.ravel()), rtol=3e-15, atol=0)
    assert i0e4(0.0, 0.0, 0.0, 0.0) == (1.0, 1.0, 1.0, 1.0)


def test_sum_of_log_i0_is_scipys():
    """The alignment score's sum of log I0 over frames, four at a time and the rest, against
    scipy's i0e for every remainder length, small and large arguments."""
    from bnptree.core.bessel_series import sum_log_i0

    rng = np.random.default_rng(3)
    for n in list(range(10)) + [33, 101]:
        for scale in (0.5, 10.0, 1e3):
            k = rng.exponential(scale, n)
            want = np.sum(np.log(special.i0e(k)) + k)
            assert sum_log_i0(k) == pytest.approx(want, rel=1e-14, abs=1e-14)


def test_log_normaliser_kernel_matches_its_numpy_oracle():
    """The compiled quadrature (the series' Bessel values) against the same nodes with
    scipy's i0e, over 16 orders of magnitude and every sign pattern."""
    rng = np.random.default_rng(7)
    for _ in range(2000):
        s = rng.standard_normal(3) * 10.0 ** rng.uniform(-8, 8, size=3)
        want = mf.mf_log_normaliser_s_numpy(*s)
        assert mf.mf_log_normaliser_s(*s) == pytest.approx(want, rel=1e-14, abs=1e-14)
