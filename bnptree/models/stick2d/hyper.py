"""The stick model's hyperparameters (docs/model.md section 8)."""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["StickHyperparameters"]


@dataclasses.dataclass(frozen=True)
class StickHyperparameters:
    """Hyperparameters Theta and lambda with the paper's defaults (docs/model.md section 8).

    Gamma priors are given by shape ``a_*`` and rate ``b_*``. ``a_0T, b_0T`` are the root's
    joint precision prior (default: ``a_sT, b_sT``). ``growth_prior`` is None (lambda fixed at
    ``growth``) or a pair (shape, rate) of a Gamma prior on lambda.
    """

    a_sx: float = 10.0
    b_sx: float = 1.0
    a_syh: float = 100.0
    b_syh: float = 1.0
    a_syv: float = 400.0
    b_syv: float = 1.0
    a_sT: float = 100.0
    b_sT: float = 1.0
    a_0T: float | None = None
    b_0T: float | None = None
    kappa_rho: float = 1.0
    kappa_nd: float = 1.0
    growth: float = 1.0
    growth_prior: tuple[float, float] | None = None

    def __post_init__(self):
        if self.a_0T is None:
            object.__setattr__(self, "a_0T", self.a_sT)
        if self.b_0T is None:
            object.__setattr__(self, "b_0T", self.b_sT)
        for name in ("a_sx", "b_sx", "a_syh", "b_syh", "a_syv", "b_syv", "a_sT", "b_sT",
                     "a_0T", "b_0T", "growth"):
            v = getattr(self, name)
            if not (isinstance(v, int | float | np.floating | np.integer) and np.isfinite(v)
                    and v > 0):
                raise ValueError(f"hyperparameter {name} must be a positive finite number, "
                                 f"got {v!r}")
            object.__setattr__(self, name, float(v))
        for name in ("kappa_rho", "kappa_nd"):
            v = getattr(self, name)
            if not (isinstance(v, int | float | np.floating | np.integer) and np.isfinite(v)
                    and v >= 0):
                raise ValueError(f"hyperparameter {name} must be a finite number >= 0, got {v!r}")
            object.__setattr__(self, name, float(v))
        if self.growth_prior is not None:
            gp = tuple(self.growth_prior)
            if len(gp) != 2 or not all(np.isfinite(v) and v > 0 for v in gp):
                raise ValueError("growth_prior must be None or a (shape, rate) pair of positive "
                                 f"numbers, got {self.growth_prior!r}")
            object.__setattr__(self, "growth_prior", (float(gp[0]), float(gp[1])))
