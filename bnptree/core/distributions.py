"""Distributions the model needs: von Mises (exact for every kappa >= 0), Gamma and Gaussian
helpers, and a univariate slice sampler (Neal 2003).

``log I0(kappa)`` is always computed as ``log(i0e(kappa)) + kappa`` (docs/model.md section 2), which
neither overflows for large kappa nor loses precision for small kappa.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.special import gammaln, i0e, i1e

from . import vonmises as _vonmises

__all__ = [
    "gamma_logpdf",
    "log_i0",
    "mean_resultant_length",
    "normal_logpdf",
    "slice_sample",
    "vonmises_logpdf",
    "vonmises_product",
    "vonmises_sample",
    "wrap_angle",
]

LOG_2PI = float(np.log(2.0 * np.pi))


def log_i0(kappa):
    """``log I0(kappa)``, accurate from 0 to beyond 1e8 (uses ``i0e``)."""
    k = np.abs(np.asarray(kappa, dtype=float))
    return np.log(i0e(k)) + k


def mean_resultant_length(kappa):
    """``A(kappa) = I1(kappa) / I0(kappa)`` = E[cos(theta - mu)] under vM(mu, kappa)."""
    k = np.asarray(kappa, dtype=float)
    return i1e(k) / i0e(k)


def wrap_angle(theta):
    """Map angles to the interval [-pi, pi)."""
    return np.mod(np.asarray(theta, dtype=float) + np.pi, 2.0 * np.pi) - np.pi


def _check_kappa(kappa) -> np.ndarray:
    k = np.asarray(kappa, dtype=float)
    if np.any(~np.isfinite(k)) or np.any(k < 0):
        raise ValueError("von Mises concentration kappa must be finite and >= 0")
    return k


def vonmises_logpdf(theta, mu, kappa):
    """Log density of vM(mu, kappa) at theta (paper eq. 6), with stable log I0."""
    k = _check_kappa(kappa)
    return k * np.cos(np.asarray(theta) - np.asarray(mu)) - LOG_2PI - log_i0(k)


def vonmises_sample(mu, kappa, rng: np.random.Generator, size=None) -> np.ndarray:
    """Draw from vM(mu, kappa), broadcasting ``mu`` and ``kappa``; result in [-pi, pi).

    Best & Fisher's sampler as a compiled kernel (:mod:`bnptree.core.vonmises`), exact for
    every kappa >= 0 (checked against scipy's distribution in the tests), the draws taken in
    index order from ``rng``'s uniforms.
    """
    return _vonmises.vonmises_sample(mu, _check_kappa(kappa), rng, size)


def vonmises_product(mu1, kappa1, mu2, kappa2) -> tuple[np.ndarray, np.ndarray]:
    """The product of two von Mises factors as one von Mises (docs/model.md section 2).

    ``kappa1 e^{i mu1} + kappa2 e^{i mu2} = r e^{i mu}``; returns ``(mu, r)``. The product of
    the two densities is ``vM(mu, r)`` times ``I0(r) / (2 pi I0(kappa1) I0(kappa2))``.
    """
    c = kappa1 * np.cos(mu1) + kappa2 * np.cos(mu2)
    s = kappa1 * np.sin(mu1) + kappa2 * np.sin(mu2)
    return np.arctan2(s, c), np.hypot(c, s)


def gamma_logpdf(x, shape, rate):
    """Log density of Gamma(shape, rate) at x (``-inf`` for x <= 0)."""
    x = np.asarray(x, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = shape * np.log(rate) - gammaln(shape) + (shape - 1.0) * np.log(x) - rate * x
    return np.where(x > 0, out, -np.inf)


def normal_logpdf(x, mean, precision):
    """Log density of a univariate normal given its precision, elementwise."""
    x = np.asarray(x, dtype=float)
    return 0.5 * (np.log(precision) - LOG_2PI) - 0.5 * precision * (x - mean) ** 2


def slice_sample(
    x0: float,
    log_density: Callable[[float], float],
    rng: np.random.Generator,
    *,
    width: float = 1.0,
    max_steps: int = 32,
    lower: float = -np.inf,
    upper: float = np.inf,
    log_density_x0: float | None = None,
) -> tuple[float, float, int]:
    """One univariate slice-sampling update with stepping out and shrinkage (Neal 2003, fig. 3, 5).

    Parameters
    ----------
    x0 : float
        Current point; ``log_density(x0)`` must be finite.
    log_density : callable
        Unnormalised log density; may return ``-inf`` outside the support.
    width : float
        Initial interval width ``w``.
    max_steps : int
        Limit ``m`` on the number of stepping-out steps (Neal's "m").
    lower, upper : float
        Bounds of the support; ``log_density`` must be ``-inf`` outside them. The interval
        is never extended beyond them.
    log_density_x0 : float, optional
        ``log_density(x0)`` if already known.

    Returns
    -------
    (x1, log_density(x1), n_evaluations)

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(1)
    >>> x, lp, n = slice_sample(0.0, lambda x: -0.5 * x * x, rng)
    """
    if not width > 0:
        raise ValueError(f"slice width must be positive, got {width}")
    f0 = log_density(x0) if log_density_x0 is None else log_density_x0
    n_eval = 0 if log_density_x0 is not None else 1
    if not np.isfinite(f0):
        raise ValueError(f"slice sampler started at a point of zero density (x0={x0})")
    logy = f0 - rng.standard_exponential()  # the slice level
    # stepping out (Neal 2003, fig. 3) with the step budget split at random
    left = x0 - width * rng.random()
    right = left + width
    j = int(np.floor(max_steps * rng.random()))
    k = max_steps - 1 - j
    while j > 0 and left > lower:
        n_eval += 1
        if not log_density(left) > logy:
            break
        left -= width
        j -= 1
    while k > 0 and right < upper:
        n_eval += 1
        if not log_density(right) > logy:
            break
        right += width
        k -= 1
    left = max(left, lower)
    right = min(right, upper)
    # shrinkage (Neal 2003, fig. 5)
    while True:
        x1 = left + (right - left) * rng.random()
        f1 = log_density(x1)
        n_eval += 1
        if f1 > logy:
            return float(x1), float(f1), n_eval
        if x1 < x0:
            left = x1
        else:
            right = x1
        if right - left < 1e-14 * max(1.0, abs(x0)):
            return float(x0), float(f0), n_eval
