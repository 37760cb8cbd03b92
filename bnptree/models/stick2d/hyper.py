"""The stick model's hyperparameters (docs/model.md section 8)."""

from __future__ import annotations

import dataclasses
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

__all__ = ["PAPER_HYPERPARAMETERS", "VAGUE_ANCHOR_SD", "VAGUE_SCALE_PRIOR", "Rates",
           "StickHyperparameters", "rates"]

# a Gamma(shape, rate) prior of omega and nu that is about log-uniform from 1e-12 to 1e12
VAGUE_SCALE_PRIOR = (0.01, 1e-12)
# the sd of a N(0, sd^2 I) anchor prior that is flat over any recording's extent
VAGUE_ANCHOR_SD = 1e6
# the paper's Gamma priors (its section 4); the default differs only in the length's prior
# (docs/model.md section 8, "Shapes under learned scales")
PAPER_HYPERPARAMETERS = MappingProxyType({
    "a_sx": 10.0, "b_sx": 1.0, "a_syh": 100.0, "b_syh": 1.0, "a_syv": 400.0, "b_syv": 1.0,
    "a_sT": 100.0, "b_sT": 1.0})


@dataclasses.dataclass(frozen=True)
class StickHyperparameters:
    """Hyperparameters Theta and lambda (docs/model.md sections 2 and 8).

    Gamma priors are given by shape ``a_*`` and rate ``b_*``: the paper's values
    (``PAPER_HYPERPARAMETERS``) except the length's, s_yh ~ Gamma(20, 0.2 omega): the same
    mean, with the sticks' lengths spread about 11% around their common scale rather than
    5% (docs/model.md section 8, "Shapes under learned scales"). The model learns two
    scales: the length-type precisions s_yh, s_yv, s_T and the root's s_0T have rates
    ``b * omega``, the noise precision s_x has rate ``b_sx * nu``, and omega and nu each
    have the Gamma prior ``scale_prior`` (shape, rate; the default ``VAGUE_SCALE_PRIOR`` is
    about log-uniform over 24 orders of magnitude), so that the data's units do not
    matter. ``scale_prior=None`` fixes omega = nu = 1; :meth:`paper` is the paper's model,
    whose priors assume data in units where sticks are about 0.6 long.

    The root's position (the anchor, where the root's children attach; constant over
    frames) is learned under a N(0, anchor_sd^2 I) prior (docs/model.md section 8; the
    default ``VAGUE_ANCHOR_SD`` is flat over any recording); ``anchor_sd=None`` fixes it
    at the origin, as the paper does.

    ``likelihood_power`` (beta, 0 < beta <= 1; default 1) tempers the model: its target is
    p(tree, phi) p(x | tree, phi)^beta, held in the coordinates s_x = beta times the noise
    precision (docs/model.md section 8, "Tempered models"; 2-D and 3-D models).

    ``a_0T, b_0T`` are the root's joint precision prior (default: ``a_sT, b_sT``).
    ``growth_prior`` is None (lambda fixed at ``growth``) or a pair (shape, rate) of a Gamma
    prior on lambda.
    """

    a_sx: float = 10.0
    b_sx: float = 1.0
    a_syh: float = 20.0
    b_syh: float = 0.2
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
    scale_prior: tuple[float, float] | None = VAGUE_SCALE_PRIOR
    anchor_sd: float | None = VAGUE_ANCHOR_SD
    likelihood_power: float = 1.0

    @classmethod
    def paper(cls, **overrides) -> StickHyperparameters:
        """The paper's model: its hyperparameters (``PAPER_HYPERPARAMETERS``) with the scales
        fixed (omega = nu = 1) and the root at the origin, for data brought to its units
        (``MarkerData.from_raw(raw, scale="auto")``)."""
        return cls(**{**PAPER_HYPERPARAMETERS, "scale_prior": None, "anchor_sd": None,
                      **overrides})

    @property
    def learns_anchor(self) -> bool:
        """Whether the root's position (the anchor) is learned (else fixed at the origin)."""
        return self.anchor_sd is not None

    @property
    def learns_scale(self) -> bool:
        """Whether omega and nu are learned (else fixed at 1)."""
        return self.scale_prior is not None

    def __post_init__(self):
        if self.a_0T is None:
            object.__setattr__(self, "a_0T", self.a_sT)
        if self.b_0T is None:
            object.__setattr__(self, "b_0T", self.b_sT)
        optional = ("anchor_sd",) if self.anchor_sd is not None else ()
        for name in ("a_sx", "b_sx", "a_syh", "b_syh", "a_syv", "b_syv", "a_sT", "b_sT",
                     "a_0T", "b_0T", "growth", *optional):
            v = getattr(self, name)
            if not (isinstance(v, int | float | np.floating | np.integer) and np.isfinite(v)
                    and v > 0):
                raise ValueError(f"hyperparameter {name} must be a positive finite number, "
                                 f"got {v!r}")
            object.__setattr__(self, name, float(v))
        beta = self.likelihood_power
        if not (isinstance(beta, int | float | np.floating | np.integer) and 0 < beta <= 1):
            raise ValueError(f"likelihood_power must be a number in (0, 1], got {beta!r}")
        object.__setattr__(self, "likelihood_power", float(beta))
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
        if self.scale_prior is not None:
            sp = tuple(self.scale_prior)
            if len(sp) != 2 or not all(np.isfinite(v) and v > 0 for v in sp):
                raise ValueError("scale_prior must be None or a (shape, rate) pair of positive "
                                 f"numbers, got {self.scale_prior!r}")
            object.__setattr__(self, "scale_prior", (float(sp[0]), float(sp[1])))


class Rates(NamedTuple):
    """The Gamma rates of a state's precisions: the hyperparameters' ``b_*`` times the
    state's scales (docs/model.md section 8)."""

    s_x: float
    s_yh: float
    s_yv: float
    s_T: float
    root_T: float


def rates(hyper: StickHyperparameters, state) -> Rates:
    """The rates of ``state``'s precisions: ``b_sx nu / beta`` (beta the likelihood power) and
    the length-type ``b omega``."""
    omega, nu = state.omega, state.nu
    return Rates(hyper.b_sx * nu / hyper.likelihood_power, hyper.b_syh * omega,
                 hyper.b_syv * omega, hyper.b_sT * omega, hyper.b_0T * omega)
