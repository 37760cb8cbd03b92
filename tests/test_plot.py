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
    model = bnptree.StickFigureModel.paper()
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
    fig = plot.plot_diagnostics(trace)
    # whole sticks on the K axis, labelled axes, counts beside the bars
    ticks = fig.axes[0].get_yticks()
    assert np.allclose(ticks, np.round(ticks)), ticks
    assert fig.axes[0].get_ylabel() == "sticks" and "warm-up" in fig.axes[0].get_xlabel()
    counts = trace.move_counts(invalid=False)
    texts = [t.get_text() for t in fig.axes[2].texts]
    p, a = counts["rotations"]
    assert f"{a:,}/{p:,}" in texts


def _short_trace(missing="marginalize", data=None):
    import bnptree

    if data is None:
        data, _ = articulated_arm()
    model = bnptree.StickFigureModel.paper(missing=missing)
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
        assert im.info["duration"] == 100 and im.info["loop"] == 0
        first = np.asarray(im.convert("RGB"))
        im.seek(data.n_frames // 2)
        assert np.any(np.asarray(im.convert("RGB")) != first)  # the figure moves


def test_fit_and_truth_colour_the_same_part_alike():
    from bnptree.models.stick2d.figures import stick_colours

    data, truth = articulated_arm()
    # the same segmentation under other labels: stick k of the fit holds true stick perm[k]
    perm = np.array([0, 3, 1, 4, 2])
    fit = truth.replace(indicators=perm[truth.indicators],
                        parents=np.array([-1, 3, 4, 0, 1]))
    want = stick_colours(truth, data.labels)
    got = stick_colours(fit, data.labels)
    for true_k in range(1, 5):
        fit_k = int(perm[true_k])
        assert got[fit_k - 1] == want[true_k - 1]
    # a stick with no true counterpart gets a colour of its own
    extra = truth.replace(indicators=np.where(np.arange(32) == 0, 5, truth.indicators),
                          parents=np.append(truth.parents, 4))
    colours = stick_colours(extra, data.labels)
    assert colours[4] not in colours[:4]


def test_figures_pick_frames_and_draws_that_show_structure():
    from bnptree.models.stick2d.figures import _panel_limits, structure_frames

    data, _ = articulated_arm()
    x = data.positions
    spread = np.nanmean(np.sum((x - np.nanmean(x, axis=0)) ** 2, -1), axis=0)
    frames = structure_frames(data, 3)
    assert frames.size == 3 and np.all(spread[frames] >= np.median(spread))
    # one scale for every panel, each centred on its frame's markers
    limits = _panel_limits(data, frames)
    widths = {round(hi - lo, 12) for (lo, hi), _ in limits}
    assert len(widths) == 1
    raw = data.to_original(data.positions)
    for f, ((x0, x1), (y0, y1)) in zip(frames, limits, strict=True):
        assert x0 < raw[:, f, 0].min() and raw[:, f, 0].max() < x1
        assert y0 < raw[:, f, 1].min() and raw[:, f, 1].max() < y1
    trace = _short_trace()
    titles = [ax.get_title() for ax in plot.plot_posterior_samples(trace, n=3).axes]
    draws = [int(t.split("draw ")[1].split(":")[0]) for t in titles]
    assert min(draws) >= trace.n_draws // 2, titles
    assert len({t.split(",")[0] for t in titles}) > 1, titles  # more than one chain
    fig = plot.plot_predictive_density(trace, frames=[3])
    assert any(ax.get_ylabel().startswith("log density") for ax in fig.axes)  # colour bar


def test_a_frame_with_every_marker_hidden_is_drawn_between_its_neighbours(tmp_path):
    from bnptree.models.stick2d.figures import _panel_limits, structure_frames

    data, truth = articulated_arm(n_frames=9)
    mask = np.ones(data.mask.shape, dtype=bool)
    mask[:, 4] = False  # an occluder over the whole figure in frame 4
    hidden = data.with_mask(mask)
    limits = _panel_limits(hidden, np.arange(9))
    assert np.all(np.isfinite(limits))
    full = _panel_limits(data, np.arange(9))
    (x0, x1), (y0, y1) = limits[4]
    (a3, b3), (c3, d3) = full[3]
    (a5, b5), (c5, d5) = full[5]
    assert np.isclose(x0 + x1, (a3 + b3 + a5 + b5) / 2)  # centred halfway in time
    assert np.isclose(y0 + y1, (c3 + d3 + c5 + d5) / 2)
    assert 4 not in structure_frames(hidden, 8)  # it shows nothing
    path = plot.animate(truth, hidden, str(tmp_path / "arm.gif"))
    fig = plot.plot_stick_figure(truth, hidden, frames=[3, 4, 5])
    assert len(fig.axes) >= 3 and path.endswith(".gif")
