"""Figures (matplotlib): stick figures (paper Fig. 2) and sampler diagnostics.

Every function returns a ``matplotlib.figure.Figure``; positions are drawn in the data's
original units (``MarkerData.to_original``).
"""

from __future__ import annotations

import numpy as np

from . import tree as _tree

__all__ = ["plot_diagnostics", "plot_stick_figure"]

MARKERS = "os^vD<>ph*"


def _colours(n: int):
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
    return [cmap(k % cmap.N) for k in range(n)]


def plot_stick_figure(state, data, frames=None, ncols: int = 4, title: str | None = None):
    """Stick figures at chosen frames (paper Fig. 2).

    Markers are coloured and shaped by stick; each stick is drawn from its joint to its
    distal end, with a circle at the distal end whose radius is the standard deviation of its
    children's joints (``1 / sqrt(s_T)``): the translation uncertainty.
    """
    import matplotlib.pyplot as plt

    F = data.n_frames
    frames = np.linspace(0, F - 1, min(F, 4)).astype(int) if frames is None else np.atleast_1d(
        frames)
    ncols = min(ncols, frames.size)
    nrows = int(np.ceil(frames.size / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.2 * ncols, 3.2 * nrows), squeeze=False)
    K = state.parents.size - 1
    colours = _colours(K)
    L = 6.0 / np.sqrt(state.s_yh[1:])
    x = data.to_original(data.positions)
    for ax, f in zip(axes.ravel(), frames, strict=False):
        for k in range(1, K + 1):
            members = state.indicators == k
            ax.scatter(x[members, f, 0], x[members, f, 1], s=18, color=colours[k - 1],
                       marker=MARKERS[(k - 1) % len(MARKERS)], label=f"stick {k}")
            start = state.T[k, f]
            end = start + L[k - 1] * np.array([np.cos(state.theta[k, f]),
                                               np.sin(state.theta[k, f])])
            seg = np.stack([start, end]) * data.scale + data.offset[f]
            ax.plot(seg[:, 0], seg[:, 1], "-", color=colours[k - 1], lw=2.5, alpha=0.8)
            radius = data.scale / np.sqrt(state.s_T[k])
            ax.add_patch(plt.Circle(seg[1], radius, fill=False, color=colours[k - 1], lw=1))
        ax.set_title(f"frame {f}")
        ax.set_aspect("equal")
    for ax in axes.ravel()[frames.size:]:
        ax.axis("off")
    fig.suptitle(title or f"{K} sticks, depth {_tree.tree_depth(state.parents)}")
    fig.tight_layout()
    return fig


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
    rates = {k: v for k, v in trace.acceptance_rates().items() if np.isfinite(v)}
    axes[2].barh(list(rates), list(rates.values()), color="0.4")
    axes[2].set_xlim(0, 1)
    axes[2].set_title("acceptance rate")
    fig.tight_layout()
    return fig
