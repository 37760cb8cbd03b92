"""Rotation vectors as coordinates on SO(3): the round trip, and the Haar measure's density
in these coordinates checked against Haar draws (docs/model.md section 10)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bnptree.core.rotations import haar_log_density, matrix_to_rotvec, rotvec_to_matrix

BALL = 4 / 3 * np.pi**4  # the volume of the ball of radius pi


def test_round_trip():
    R = Rotation.random(200, random_state=1).as_matrix().reshape(10, 20, 3, 3)
    v = matrix_to_rotvec(R)
    assert v.shape == (10, 20, 3) and np.all(np.linalg.norm(v, axis=-1) <= np.pi + 1e-12)
    np.testing.assert_allclose(rotvec_to_matrix(v), R, atol=1e-12)


@pytest.mark.parametrize("length", [0.0, 1e-9, 5e-5, 1e-4, 2e-4, 1e-2, 1.0, 3.1])
def test_rodrigues_kernel_is_scipys_rotation(length):
    # the compiled Rodrigues formula against scipy's quaternion route, on both sides of
    # the series' threshold (t = 1e-4)
    rng = np.random.default_rng(int(length * 1e4) % 97)
    v = rng.normal(size=(300, 3))
    v *= length / np.linalg.norm(v, axis=1, keepdims=True)
    want = Rotation.from_rotvec(v).as_matrix()
    np.testing.assert_allclose(rotvec_to_matrix(v), want, rtol=0, atol=2e-15)
    assert rotvec_to_matrix(v.reshape(3, 100, 3)).shape == (3, 100, 3, 3)


def ball_expectations(log_density, n=400_000, seed=2):
    """E[h(v)] under exp(log_density) on the ball, by uniform points in it, for
    h = 1, |v|^2, v_x^2, [|v| < 1]."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u *= (np.pi * rng.random(n) ** (1 / 3) / np.linalg.norm(u, axis=1))[:, None]
    w = np.exp(log_density(u)) * BALL
    t2 = np.sum(u**2, axis=1)
    h = np.stack([np.ones(n), t2, u[:, 0] ** 2, (t2 < 1).astype(float)], axis=1)
    return (w[:, None] * h).mean(axis=0), (w[:, None] * h).std(axis=0) / np.sqrt(n)


def haar_expectations(n=400_000):
    v = Rotation.random(n, random_state=3).as_rotvec()
    t2 = np.sum(v**2, axis=1)
    h = np.stack([np.ones(n), t2, v[:, 0] ** 2, (t2 < 1).astype(float)], axis=1)
    return h.mean(axis=0), h.std(axis=0) / np.sqrt(n)


def test_haar_density_in_rotation_vectors():
    got, se_got = ball_expectations(haar_log_density)
    want, se_want = haar_expectations()
    z = (got - want) / np.sqrt(se_got**2 + se_want**2 + 1e-30)
    assert got[0] == pytest.approx(1.0, abs=4 * se_got[0])  # a probability density
    assert np.all(np.abs(z[1:]) < 4.5), z
    # the small-angle limit 1 / (8 pi^2), and -inf outside the ball
    assert haar_log_density(np.zeros(3)) == pytest.approx(-np.log(8 * np.pi**2))
    assert haar_log_density(np.array([1e-12, 0, 0])) == pytest.approx(-np.log(8 * np.pi**2))
    assert haar_log_density(np.array([0, 0, 3.2])) == -np.inf


def test_the_check_rejects_a_flat_density():
    """A planted mutant: rotation vectors uniform in the ball (the Jacobian left out)."""
    got, se_got = ball_expectations(lambda v: np.full(v.shape[0], -np.log(BALL)))
    want, se_want = haar_expectations()
    z = (got - want) / np.sqrt(se_got**2 + se_want**2)
    assert np.max(np.abs(z[1:])) > 20, z
