"""The Gaussian tree model's hyperparameters and state."""

from __future__ import annotations

import dataclasses

import numpy as np

from ...core.state import TreeState

__all__ = ["GaussianHyperparameters", "GaussianTreeState"]


@dataclasses.dataclass(frozen=True)
class GaussianHyperparameters:
    """Gamma (shape, rate) priors of the precisions, the root mean, and lambda."""

    a_s: float = 4.0
    b_s: float = 0.1
    a_t: float = 4.0
    b_t: float = 1.0
    a_0t: float = 4.0
    b_0t: float = 4.0
    root_mean: tuple | None = None
    growth: float = 1.0
    growth_prior: tuple[float, float] | None = None

    def __post_init__(self):
        for name in ("a_s", "b_s", "a_t", "b_t", "a_0t", "b_0t", "growth"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"hyperparameter {name} must be a positive finite number, "
                                 f"got {v!r}")
        if self.growth_prior is not None:
            gp = tuple(self.growth_prior)
            if len(gp) != 2 or not all(np.isfinite(v) and v > 0 for v in gp):
                raise ValueError(f"growth_prior must be None or (shape, rate), got {gp!r}")


@dataclasses.dataclass(frozen=True, eq=False)
class GaussianTreeState(TreeState):
    """State arrays: ``mean`` (K+1, D), ``s`` and ``t`` (K+1,), as in the stick model."""

    parents: np.ndarray
    indicators: np.ndarray
    mean: np.ndarray
    s: np.ndarray
    t: np.ndarray
    growth: float

