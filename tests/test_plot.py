"""Figures render headless and show what they promise."""

import matplotlib
import numpy as np
import pytest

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
    trace = bnptree.sample(model, data, kernel=bnptree.parameter_kernel(model),
                           draws=5, tune=0, chains=2, seed=0, progress=False)
    fig = plot.plot_diagnostics(trace)
    assert len(fig.axes) == 3
    assert len(fig.axes[0].lines) == 2  # one line per chain
    # one bar per move that proposes; picks a move cannot propose are left out
    trace = _short_trace()
    labels = [t.get_text() for t in plot.plot_diagnostics(trace).axes[2].get_yticklabels()]
    assert "split-merge.split" in labels and "rotations" in labels
    assert not [n for n in labels if n.endswith("invalid")], labels
    assert "split-merge.merge_invalid" in trace.acceptance_rates()
    assert "split-merge.merge_invalid" not in trace.acceptance_rates(invalid=False)


def _short_trace(missing="marginalize", data=None):
    import bnptree

    if data is None:
        data, _ = articulated_arm()
    model = bnptree.StickFigureModel(missing=missing)
    return bnptree.sample(model, data, draws=6, tune=2, chains=2, seed=0, progress=False)


def test_predictive_density_is_a_normalised_density_with_contours_per_frame():
    trace = _short_trace()
    xs, ys, logd = plot.predictive_log_density(trace, 5, grid=120, n_draws=4, pad=0.6)
    cell = (xs[1] - xs[0]) * (ys[1] - ys[0])
    # a mixture of Gaussians in the original units: integrates to about one on a wide grid
    assert np.exp(logd).sum() * cell == pytest.approx(1.0, abs=0.05)
    # it is highest near the observed markers
    x = trace.data.to_original(trace.data.positions)[:, 5]
    i = np.abs(ys[:, None] - x[None, :, 1]).argmin(axis=0)
    j = np.abs(xs[:, None] - x[None, :, 0]).argmin(axis=0)
    assert np.median(logd[i, j]) > np.percentile(logd, 75)
    fig = plot.plot_predictive_density(trace, frames=[0, 10], grid=30, n_draws=3)
    panels = [ax for ax in fig.axes if ax.get_title().startswith("frame")]
    assert len(panels) == 2
    from matplotlib.collections import PathCollection

    for ax in panels:
        assert any(not isinstance(c, PathCollection) for c in ax.collections)  # contours
        assert any(isinstance(c, PathCollection) for c in ax.collections)  # markers


def test_posterior_samples_side_by_side():
    trace = _short_trace()
    fig = plot.plot_posterior_samples(trace, frame=3, n=3)
    assert len(fig.axes) == 3
    for ax in fig.axes:
        n = int(ax.get_title().split(": ")[1].split()[0])
        assert len(ax.lines) == n  # one stick drawn per stick of that draw


def test_imputed_against_true_markers_and_the_animation(tmp_path):
    from PIL import Image

    from bnptree.data import bar_edges, occlude

    data, truth = articulated_arm()
    hidden = occlude(data, width=0.2)
    trace = _short_trace("impute", hidden)
    fig = plot.plot_imputed(trace, data, frames=[10, 20], bar=bar_edges(data, 0.2))
    for ax, f in zip(fig.axes, [10, 20], strict=True):
        n_hidden = int((~hidden.mask[:, f]).sum())
        sizes = sorted(len(c.get_offsets()) for c in ax.collections
                       if hasattr(c, "get_offsets"))
        assert sizes.count(n_hidden) >= 2  # true and imputed, one point per hidden marker
        assert ax.patches  # the bar
    path = plot.animate(truth, data, str(tmp_path / "arm.gif"), fps=10)
    with Image.open(path) as im:
        assert im.n_frames == data.n_frames
