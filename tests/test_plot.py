"""Figures render headless and show what they promise."""

import matplotlib
import numpy as np

from bnptree import plot
from bnptree.data import articulated_arm

matplotlib.use("Agg")


def test_stick_figure_has_one_colour_per_stick_and_a_stick_per_frame():
    data, truth = articulated_arm()
    fig = plot.plot_stick_figure(truth, data, frames=[0, 16, 32])
    axes = [ax for ax in fig.axes if ax.collections]
    assert len(axes) == 3
    for ax in axes:
        colours = {tuple(np.round(c.get_facecolor()[0], 3)) for c in ax.collections}
        assert len(colours) == truth.n_nodes
        assert len(ax.lines) == truth.n_nodes
        assert len(ax.patches) == truth.n_nodes  # the joint-uncertainty circles


def test_diagnostics_figure():
    import bnptree

    data, _ = articulated_arm()
    model = bnptree.StickFigureModel()
    trace = bnptree.sample(model, data, kernel=bnptree.kernel.parameter_kernel(model),
                           draws=5, tune=0, chains=2, seed=0, progress=False)
    fig = plot.plot_diagnostics(trace)
    assert len(fig.axes) == 3
    assert len(fig.axes[0].lines) == 2  # one line per chain
