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
    """Number of sticks and log joint over draws (per chain), and acceptance rates."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.4))
    K = trace.posterior["n_sticks"]
    lp = trace.sample_stats["lp"]
    for c in range(trace.n_chains):
        axes[0].plot(K[c], lw=1, label=f"chain {c}")
        axes[1].plot(lp[c], lw=1)
    axes[0].set_title("number of sticks")
    axes[0].set_xlabel("draw")
    axes[0].legend(fontsize=7)
    axes[1].set_title("log joint")
    axes[1].set_xlabel("draw")
    rates = {k: v for k, v in trace.acceptance_rates(invalid=False).items() if np.isfinite(v)}
    axes[2].barh(list(rates), list(rates.values()), color="0.4")
    axes[2].set_xlim(0, 1)
    axes[2].set_title("acceptance rate")
    fig.tight_layout()
    return fig
