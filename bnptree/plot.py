"""Figures (matplotlib): sampler diagnostics for any model, and the stick model's figures
(:mod:`bnptree.models.stick2d.figures`: stick figures, predictive densities, posterior
samples, imputed markers, animations).

Every function returns a ``matplotlib.figure.Figure`` (``animate`` writes a file);
positions are drawn in the data's original units (``MarkerData.to_original``).
"""

from __future__ import annotations

import numpy as np

from .models.stick2d.figures import (
    animate,
    plot_imputed,
    plot_posterior_samples,
    plot_predictive_density,
    plot_stick_figure,
    predictive_log_density,
)

__all__ = ["animate", "plot_diagnostics", "plot_imputed", "plot_posterior_samples",
           "plot_predictive_density", "plot_stick_figure", "predictive_log_density"]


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
