"""Rotation vectors as coordinates on SO(3) (docs/model.md section 10): the map to rotation
matrices and back, and the density of the Haar probability measure in these coordinates,
for samplers that need Euclidean parameters (the emcee cross-check)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["haar_log_density", "matrix_to_rotvec", "rotvec_to_matrix"]

LOG_4PI2 = float(np.log(4.0 * np.pi**2))


def rotvec_to_matrix(v) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of rotation vectors (..., 3): axis times angle."""
    v = np.asarray(v, dtype=float)
    return Rotation.from_rotvec(v.reshape(-1, 3)).as_matrix().reshape(v.shape[:-1] + (3, 3))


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
