"""Synthetic data sets: the paper's articulated arm (section 4, Fig. 2 and Fig. 5 top)."""

from __future__ import annotations

import numpy as np
from scipy.special import ndtri

from ..core.markers import MarkerData
from ..models.stick2d import StickState, rotate
from ..models.stick3d import Stick3DState

__all__ = ["articulated_arm", "articulated_arm_3d"]

ARM_LENGTHS = (0.65, 0.6, 0.6, 0.55)


def articulated_arm(seed: int = 0, *, n_frames: int = 33, markers_per_stick: int = 8,
                    noise: float = 0.03, bend: float = 2.6, sweep: float = 0.5 * np.pi):
    """The 4-stick, 4-joint articulated arm, in model units: ``(data, truth)``.

    A chain of four sticks hangs from a fixed pivot at the origin. Over the frames the base
    stick turns counter-clockwise by ``sweep`` while every joint bends by up to ``bend``
    radians (``bend * sin(pi t)``), so the arm folds onto itself half-way through and opens
    again. Each stick carries ``markers_per_stick`` markers whose local positions follow the
    model (y ~ N([l/2, 0], diag(l^2/36, 1/400)), stratified along the stick); observations
    have isotropic noise of standard deviation ``noise``. The paper's set has I = 32 markers
    and F = 33 frames.

    Returns
    -------
    data : MarkerData
        With ``labels`` the true stick (1..4) of each marker.
    truth : StickState
        The true tree (a chain), segmentation, lengths, angles, joints and local positions.
    """
    if n_frames < 2 or markers_per_stick < 1 or not noise > 0:
        raise ValueError("need n_frames >= 2, markers_per_stick >= 1 and noise > 0")
    rng = np.random.default_rng(seed)
    K = len(ARM_LENGTHS)
    F = int(n_frames)
    t = np.linspace(0.0, 1.0, F)
    base = np.pi / 6 + sweep * t
    flex = bend * np.sin(np.pi * t)
    theta = np.zeros((K + 1, F))
    for k in range(1, K + 1):
        theta[k] = base + (k - 1) * flex
    L = np.array((0.0,) + ARM_LENGTHS)
    T = np.zeros((K + 1, F, 2))
    for k in range(2, K + 1):
        T[k] = T[k - 1] + L[k - 1] * np.stack([np.cos(theta[k - 1]), np.sin(theta[k - 1])], -1)
    parents = np.arange(-1, K)
    indicators = np.repeat(np.arange(1, K + 1), markers_per_stick)
    s_yh = np.concatenate([[np.nan], 36.0 / L[1:] ** 2])
    s_yv = np.concatenate([[np.nan], np.full(K, 400.0)])
    I = indicators.size
    # stratified draws along the stick: the quantiles of N(l/2, (l/6)^2), so that each
    # stick's markers have the model's mean and spread
    q = ndtri((np.arange(markers_per_stick) + 0.5) / markers_per_stick)
    y = np.column_stack([
        L[indicators] / 2 + np.tile(q, K) / np.sqrt(s_yh[indicators]),
        rng.standard_normal(I) / np.sqrt(s_yv[indicators]),
    ])
    x = rotate(theta[indicators], y[:, None, :]) + T[indicators]
    x = x + noise * rng.standard_normal(x.shape)
    truth = StickState(
        parents=parents, indicators=indicators,
        s_x=np.concatenate([[np.nan], np.full(K, 1.0 / noise**2)]),
        s_yh=s_yh, s_yv=s_yv,
        s_T=np.full(K + 1, 100.0),  # nominal: the joints are exact
        T=T, theta=theta, y=y, growth=1.0,
    )
    names = [f"stick{k}-m{j}" for k in range(1, K + 1) for j in range(markers_per_stick)]
    return MarkerData(x, names=names, labels=indicators), truth


def _axis_rotation(axis: int, angle: np.ndarray) -> np.ndarray:
    """Rotations (F, 3, 3) about a coordinate axis by ``angle`` (F,)."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.zeros(angle.shape + (3, 3))
    R[..., axis, axis] = 1.0
    R[..., i, i] = R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


# the axes the arm's joints turn about, in the parent stick's frame: alternately across the
# stick in its plane and out of it, so the arm bends out of any one plane
ARM_3D_AXES = (2, 1, 2)


def articulated_arm_3d(seed: int = 0, *, n_frames: int = 33, markers_per_stick: int = 8,
                       noise: float = 0.03, bend: float = 1.6, sweep: float = 0.5 * np.pi,
                       lift: float = 0.6):
    """A 3-D version of the paper's arm, in model units: ``(data, truth)`` with 3-D data.

    Four sticks (the 2-D arm's lengths) hang from a fixed pivot at the origin. The base
    stick turns about the vertical z axis by ``sweep`` while rising out of the x-y plane by
    up to ``lift`` radians; each further joint bends by up to ``bend`` radians
    (``bend * sin(pi t)``) about an axis of its parent's frame that alternates between the
    parent's local z and y axes (:data:`ARM_3D_AXES`), so no plane holds the motion. Local
    positions follow the model (y ~ N([l/2, 0, 0], diag(l^2/36, 1/400, 1/400)), stratified
    along the stick) and observations have isotropic noise of sd ``noise``.
    """
    if n_frames < 2 or markers_per_stick < 1 or not noise > 0:
        raise ValueError("need n_frames >= 2, markers_per_stick >= 1 and noise > 0")
    rng = np.random.default_rng(seed)
    K = len(ARM_LENGTHS)
    F = int(n_frames)
    t = np.linspace(0.0, 1.0, F)
    flex = bend * np.sin(np.pi * t)
    R = np.broadcast_to(np.eye(3), (K + 1, F, 3, 3)).copy()
    R[1] = _axis_rotation(2, np.pi / 6 + sweep * t) @ _axis_rotation(1, -lift * np.sin(
        np.pi * t))
    for k in range(2, K + 1):
        R[k] = R[k - 1] @ _axis_rotation(ARM_3D_AXES[k - 2], flex)
    L = np.array((0.0,) + ARM_LENGTHS)
    T = np.zeros((K + 1, F, 3))
    for k in range(2, K + 1):
        T[k] = T[k - 1] + L[k - 1] * R[k - 1][..., :, 0]
    parents = np.arange(-1, K)
    indicators = np.repeat(np.arange(1, K + 1), markers_per_stick)
    s_yh = np.concatenate([[np.nan], 36.0 / L[1:] ** 2])
    s_yv = np.concatenate([[np.nan], np.full(K, 400.0)])
    I = indicators.size
    q = ndtri((np.arange(markers_per_stick) + 0.5) / markers_per_stick)
    y = np.column_stack([L[indicators] / 2 + np.tile(q, K) / np.sqrt(s_yh[indicators]),
                         rng.standard_normal((I, 2)) / np.sqrt(s_yv[indicators])[:, None]])
    x = np.einsum("ifab,ib->ifa", R[indicators], y) + T[indicators]
    x = x + noise * rng.standard_normal(x.shape)
    truth = Stick3DState(
        parents=parents, indicators=indicators,
        s_x=np.concatenate([[np.nan], np.full(K, 1.0 / noise**2)]), s_yh=s_yh, s_yv=s_yv,
        s_T=np.full(K + 1, 100.0), T=T, R=R, y=y, growth=1.0)
    names = [f"stick{k}-m{j}" for k in range(1, K + 1) for j in range(markers_per_stick)]
    return MarkerData(x, names=names, labels=indicators), truth
