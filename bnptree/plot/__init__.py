"""Figures (matplotlib): sampler diagnostics for any model, and the stick models' figures:
stick figures, predictive densities, posterior samples, imputed markers and animations,
from :mod:`bnptree.models.stick2d.figures` for 2-D data and :mod:`.figures3d` (3-D views
with side and front projections) for 3-D data.

Every function returns a ``matplotlib.figure.Figure`` (``animate`` writes a file);
positions are drawn in the data's original units (``MarkerData.to_original``).
"""

from __future__ import annotations

import numpy as np

from ..models.stick2d import figures as _figures2d
from ..models.stick2d.figures import plot_imputed
from . import figures3d as _figures3d

__all__ = ["animate", "plot_diagnostics", "plot_imputed", "plot_posterior_samples",
           "plot_predictive_density", "plot_stick_figure", "predictive_log_density"]


def _for(data):
    """The figure module for ``data``'s dimension."""
    return _figures3d if data.n_dims == 3 else _figures2d


def plot_stick_figure(state, data, frames=None, ncols: int = 4, title: str | None = None,
                      overlay=None):
    """Stick figures at chosen frames (paper Fig. 2; in 3-D with side and front views)."""
    return _for(data).plot_stick_figure(state, data, frames, ncols, title, overlay)


def plot_predictive_density(trace, frames=None, grid: int = 80, n_draws: int | None = 50,
                            levels: int = 12):
    """The averaged predictive log-density at chosen frames (in 3-D: side and front views)."""
    return _for(trace.data).plot_predictive_density(trace, frames, grid, n_draws, levels)


def predictive_log_density(trace, frame: int, grid: int = 80, n_draws: int | None = 50, **kw):
    """``(xs, ys, log_density)`` of a marker's predictive position at ``frame`` (in 3-D
    through ``view="side"`` or ``"front"``)."""
    return _for(trace.data).predictive_log_density(trace, frame, grid=grid, n_draws=n_draws,
                                                   **kw)


def plot_posterior_samples(trace, frame: int | None = None, n: int = 3):
    """``n`` posterior draws side by side at one frame."""
    return _for(trace.data).plot_posterior_samples(trace, frame, n)


def animate(state, data, path: str, fps: int = 8):
    """An animated GIF of a state's stick figure over all frames; returns ``path``."""
    return _for(data).animate(state, data, path, fps)


def plot_diagnostics(trace):
    """Number of sticks and log joint over the draws after warm-up (per chain), and each
    move's acceptance rate with its counts (for the Gibbs indicators: the share of marker
    visits that changed node)."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    fig, axes = plt.subplots(1, 3, figsize=(14, 3.6), width_ratios=(1, 1, 1.3))
    K = trace.posterior["n_sticks"]
    lp = trace.sample_stats["lp"]
    for c in range(trace.n_chains):
        axes[0].plot(K[c], lw=1, label=f"chain {c}")
        axes[1].plot(lp[c], lw=1)
    axes[0].set_title("number of sticks")
    axes[0].set_ylabel("sticks")
    axes[0].yaxis.set_major_locator(MaxNLocator(integer=True, min_n_ticks=1))
    k = np.asarray(K)
    axes[0].set_ylim(k.min() - 0.5, k.max() + 0.5)  # whole sticks, even when K is constant
    axes[0].legend(fontsize=7)
    axes[1].set_title("log joint")
    axes[1].set_ylabel("log p(tree, parameters, data)")
    for ax in axes[:2]:
        ax.set_xlabel("draw after warm-up")
    counts = {k: pa for k, pa in trace.move_counts(invalid=False).items() if pa[0] > 0}
    names = list(counts)
    rates = [a / p for p, a in counts.values()]
    bars = axes[2].barh(names, rates, color="0.45")
    axes[2].bar_label(bars, [f"{a:,}/{p:,}" for p, a in counts.values()], padding=3,
                      fontsize=7)
    axes[2].set_xlim(0, 1.4)
    axes[2].set_xticks([0, 0.5, 1])
    axes[2].set_xlabel("accepted / proposed (indicators: markers moved)")
    axes[2].set_title("moves")
    axes[2].tick_params(axis="y", labelsize=7)
    fig.tight_layout()
    return fig
