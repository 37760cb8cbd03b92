"""Points in R^D: the data of the Gaussian tree model."""

from __future__ import annotations

import numpy as np

__all__ = ["PointData"]


class PointData:
    """Points in R^D: ``positions`` (I, D), finite.

    Raises ValueError for wrong shapes, no points, or non-finite values (naming the point).
    """

    def __init__(self, positions, labels=None):
        x = np.array(positions, dtype=float)
        if x.ndim != 2 or x.shape[0] < 1 or x.shape[1] < 1:
            raise ValueError(f"positions must have shape (points, dimensions), got {x.shape}")
        bad = np.argwhere(~np.isfinite(x))
        if bad.size:
            raise ValueError(f"point {bad[0][0]}, coordinate {bad[0][1]} is not finite")
        self.positions = x
        self.positions.setflags(write=False)
        self.labels = None if labels is None else np.asarray(labels, dtype=np.int64)
        if self.labels is not None and self.labels.shape != (x.shape[0],):
            raise ValueError(f"labels must have shape ({x.shape[0]},)")
        self.mask = np.ones(x.shape[0], dtype=bool)
        self.has_missing = False

    @property
    def n_markers(self) -> int:
        return self.positions.shape[0]

    @property
    def n_dims(self) -> int:
        return self.positions.shape[1]

    @property
    def coordinate_dim(self) -> str:
        """The name of the coordinate dimension in traces."""
        return "dim"

    def __repr__(self) -> str:
        return f"PointData(I={self.n_markers}, D={self.n_dims})"
