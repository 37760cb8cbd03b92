"""The stick model's state (arrays, node 0 the root) and its geometry helpers."""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from ...core.state import TreeState

__all__ = ["ArrayState", "StickState", "rotate", "rotate_t", "stick_lengths"]


class ArrayState(TreeState):
    """What the stick models' states share (with ``s_yh``): the stick lengths."""

    @property
    def lengths(self) -> np.ndarray:
        """Stick lengths ``6 / sqrt(s_yh)`` (root: 0)."""
        return stick_lengths(self.s_yh)

    @staticmethod
    def scales(omega: float = 1.0, nu: float = 1.0):
        """Just the scales, where only they are needed (:func:`~.hyper.rates`)."""
        return _Scales(omega, nu)

    def arrays(self) -> dict:
        """All fields as a dict (arrays and the float growth); None fields omitted."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if getattr(self, f.name) is not None}


@dataclasses.dataclass(frozen=True, eq=False)
class StickState(ArrayState):
    """The sampler state as arrays (docs/architecture.md; node 0 is the root).

    Attributes
    ----------
    parents : (K+1,) int, ``parents[0] == -1``
    indicators : (I,) int in 1..K
    s_x, s_yh, s_yv, s_T : (K+1,) float
        Node precisions; the root uses only ``s_T[0]`` (its other entries are NaN).
    T : (K+1, F, 2) float
        Joint translations (root: the anchor, the same in every frame; zeros in the paper's
        model).
    theta : (K+1, F) float
        Stick angles (root: zeros).
    y : (I, 2) float
        Local marker positions.
    growth : float
        lambda.
    omega, nu : float
        The learned scales (docs/model.md section 8): the length-type precisions have Gamma
        rates ``b omega``, the noise precision ``b_sx nu``; 1 in the paper's model.
    x_missing : (I, F, 2) float or None
        Imputed positions at unobserved entries (``missing="impute"``), zeros elsewhere.
    """

    parents: np.ndarray
    indicators: np.ndarray
    s_x: np.ndarray
    s_yh: np.ndarray
    s_yv: np.ndarray
    s_T: np.ndarray
    T: np.ndarray
    theta: np.ndarray
    y: np.ndarray
    growth: float
    omega: float = 1.0
    nu: float = 1.0
    x_missing: np.ndarray | None = None


def stick_lengths(s_yh) -> np.ndarray:
    """``l = 6 / sqrt(s_yh)`` with the root's length 0 (paper fig. 3)."""
    s = np.asarray(s_yh, dtype=float)
    out = np.zeros_like(s)
    out[1:] = 6.0 / np.sqrt(s[1:])
    return out


def rotate(theta, v):
    """``R(theta) v`` for broadcastable ``theta`` (...) and ``v`` (..., 2)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def rotate_t(theta, v):
    """``R(theta)^T v``."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1]], axis=-1)


class _Scales(NamedTuple):
    omega: float
    nu: float
