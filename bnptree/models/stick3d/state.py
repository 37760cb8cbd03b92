"""The 3-D stick model's state (arrays, node 0 the root; docs/model.md section 10)."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..stick2d.state import ArrayState, stick_lengths

__all__ = ["Stick3DState", "directions", "stick_lengths"]


@dataclasses.dataclass(frozen=True, eq=False)
class Stick3DState(ArrayState):
    """The sampler state of the 3-D stick model.

    Attributes
    ----------
    parents : (K+1,) int, ``parents[0] == -1``
    indicators : (I,) int in 1..K
    s_x, s_yh, s_yv, s_T : (K+1,) float
        Node precisions; the root uses only ``s_T[0]`` (its other entries are NaN).
    T : (K+1, F, 3) float
        Joint translations (root: the anchor, the same in every frame; zeros in the paper's
        model).
    R : (K+1, F, 3, 3) float
        Stick rotations (root: the identity).
    y : (I, 3) float
        Local marker positions (along the stick, then across it).
    growth : float
        lambda.
    omega, nu : float
        The learned scales (docs/model.md section 8); 1 in the paper's model.
    """

    parents: np.ndarray
    indicators: np.ndarray
    s_x: np.ndarray
    s_yh: np.ndarray
    s_yv: np.ndarray
    s_T: np.ndarray
    T: np.ndarray
    R: np.ndarray
    y: np.ndarray
    growth: float
    omega: float = 1.0
    nu: float = 1.0


def directions(R) -> np.ndarray:
    """Each stick's direction, the first column of its rotation (..., 3)."""
    return np.asarray(R)[..., :, 0]
