"""Rotation vectors as coordinates on SO(3) (docs/model.md section 10): the map to rotation
matrices and back, and the density of the Haar probability measure in these coordinates,
for samplers that need Euclidean parameters (the emcee cross-check)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.spatial.transform import Rotation

__all__ = ["haar_log_density", "matrix_to_rotvec", "rotvec_to_matrix"]

LOG_4PI2 = float(np.log(4.0 * np.pi**2))


@njit(cache=True)
def _rodrigues(v):
    """Rotation matrices (n, 3, 3) of rotation vectors (n, 3)."""
    out = np.empty((v.shape[0], 3, 3))
    for n in range(v.shape[0]):
        x, y, z = v[n, 0], v[n, 1], v[n, 2]
        t2 = x * x + y * y + z * z
        if t2 < 1e-8:  # t < 1e-4: the series
            a, b = 1.0 - t2 / 6.0, 0.5 - t2 / 24.0
        else:
            t = math.sqrt(t2)
            a = math.sin(t) / t
            b = 2.0 * math.sin(0.5 * t) ** 2 / t2
        # I + a K + b K^2, K the cross-product matrix of v (K^2 = v v^T - t^2 I)
        out[n, 0, 0] = 1.0 + b * (x * x - t2)
        out[n, 1, 1] = 1.0 + b * (y * y - t2)
        out[n, 2, 2] = 1.0 + b * (z * z - t2)
        out[n, 0, 1] = -a * z + b * x * y
        out[n, 1, 0] = a * z + b * x * y
        out[n, 0, 2] = a * y + b * x * z
        out[n, 2, 0] = -a * y + b * x * z
        out[n, 1, 2] = -a * x + b * y * z
        out[n, 2, 1] = a * x + b * y * z
    return out


def rotvec_to_matrix(v) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of rotation vectors (..., 3): axis times angle, by
    Rodrigues' formula ``I + (sin t / t) K + (2 sin^2(t/2) / t^2) K^2`` (K the cross-product
    matrix of v, t = |v|; its series below t = 1e-4)."""
    v = np.asarray(v, dtype=float)
    flat = np.ascontiguousarray(v.reshape(-1, 3))
    return _rodrigues(flat).reshape(v.shape[:-1] + (3, 3))


def matrix_to_rotvec(R) -> np.ndarray:
    """Rotation vectors (..., 3) of rotation matrices (..., 3, 3), angles in [0, pi]."""
    R = np.asarray(R, dtype=float)
    return Rotation.from_matrix(R.reshape(-1, 3, 3)).as_rotvec().reshape(R.shape[:-2] + (3,))


def haar_log_density(v) -> np.ndarray:
    """log of the Haar probability measure's density in rotation-vector coordinates,
    ``(1 - cos t) / (4 pi^2 t^2)`` with t = |v| < pi (the ball of radius pi covers SO(3)
    once); -inf outside it. It tends to ``-log(8 pi^2)`` as t -> 0."""
    t = np.linalg.norm(np.asarray(v, dtype=float), axis=-1)
    half = 0.5 * t
    # 1 - cos t = 2 sin^2(t / 2), without cancellation at small t
    with np.errstate(divide="ignore"):
        sinc = np.where(half > 1e-8, np.sin(half) / np.where(half > 0, half, 1.0),
                        1.0 - half**2 / 6.0)
        out = np.log(0.5 * sinc**2) - LOG_4PI2
    return np.where(t < np.pi, out, -np.inf)
