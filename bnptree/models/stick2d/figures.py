"""The stick model's figures (matplotlib): stick figures (paper Fig. 2), predictive densities
and posterior samples (Figs. 2, 6, 7), imputed markers (Fig. 9) and an animation.

Every function returns a ``matplotlib.figure.Figure``; positions are drawn in the data's
original units (``MarkerData.to_original``).
"""

from __future__ import annotations

import numpy as np

from ...core import tree as _tree
from .state import stick_lengths

__all__ = ["animate", "frame_axes", "plot_imputed", "plot_posterior_samples",
           "plot_predictive_density", "plot_stick_figure", "pooled_draws",
           "predictive_log_density", "stick_colours", "structure_frames"]

MARKERS = "os^vD<>ph*"


def _colours(n: int):
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
    return [cmap(k % cmap.N) for k in range(n)]


def stick_colours(state, labels=None):
    """A colour per stick (index k - 1 for stick k). With ``labels`` (a ground-truth group
    per marker, 1..G), each stick takes the colour of the group it is matched to (Hungarian
    matching on the number of shared markers), so a fit and the truth colour the same part
    alike; sticks left unmatched take the colours after the groups'."""
    K = state.parents.size - 1
    if labels is None or K == 0:
        return _colours(K)
    from scipy.optimize import linear_sum_assignment

    groups = np.unique(labels)
    overlap = np.array([[np.sum((state.indicators == k) & (labels == g)) for g in groups]
                        for k in range(1, K + 1)])
    rows, cols = linear_sum_assignment(-overlap)
    index = np.full(K, -1)
    index[rows] = cols
    spare = iter(range(groups.size, groups.size + K))
    index = [int(i) if i >= 0 else next(spare) for i in index]
    palette = _colours(max(index) + 1)
    return [palette[i] for i in index]


def _panel_limits(data, frames, pad: float = 0.3):
    """Square axis limits (original units) for each of ``frames``: centred on that frame's
    markers, with one half-width for all of them (the largest half-extent of the markers,
    plus ``pad`` of it for the sticks' ends), so every panel has the same scale and a stick
    far from the data cannot stretch it."""
    frames = np.atleast_1d(frames)
    x = data.to_original(data.positions)
    seen = data.mask.any(axis=0)  # frames with a marker in view (an occluder can hide all)
    lo, hi = np.nanmin(x[:, seen], axis=0), np.nanmax(x[:, seen], axis=0)  # (seen, D)
    centre = np.empty((data.n_frames, x.shape[-1]))
    for d in range(x.shape[-1]):  # a frame with every marker hidden: between its neighbours
        centre[:, d] = np.interp(np.arange(data.n_frames), np.flatnonzero(seen),
                                 (lo[:, d] + hi[:, d]) / 2)
    shown = np.isin(np.flatnonzero(seen), frames)
    extent = (hi - lo)[shown] if shown.any() else hi - lo
    half = (1 + pad) * max(float(np.max(extent)) / 2, 1e-12)
    return [((c[0] - half, c[0] + half), (c[1] - half, c[1] + half)) for c in centre[frames]]


def frame_axes(ax, limits):
    """Equal aspect within ``limits`` (a pair of (low, high)), few ticks."""
    from matplotlib.ticker import MaxNLocator

    (x0, x1), (y0, y1) = limits
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(4))
    ax.tick_params(labelsize=7)


def plot_stick_figure(state, data, frames=None, ncols: int = 4, title: str | None = None,
                      overlay=None):
    """Stick figures at chosen frames (paper Fig. 2).

    Markers are coloured and shaped by stick (matched to ``data.labels`` when the data have
    them, :func:`stick_colours`); each stick is drawn from its joint to its distal end, with
    a circle at the distal end whose radius is the standard deviation of its children's
    joints (``1 / sqrt(s_T)``). ``overlay`` (e.g. the true state) is drawn under it in thin
    dashed grey. The axes hold the markers; they are in the data's original units.
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    F = data.n_frames
    frames = np.linspace(0, F - 1, min(F, 4)).astype(int) if frames is None else np.atleast_1d(
        frames)
    ncols = min(ncols, frames.size)
    nrows = int(np.ceil(frames.size / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.4 * ncols, 3.4 * nrows + 0.5),
                             squeeze=False)
    K = state.parents.size - 1
    colours = stick_colours(state, data.labels)
    limits = _panel_limits(data, frames)
    for ax, f, lim in zip(axes.ravel(), frames, limits, strict=False):
        if overlay is not None:
            _draw_sticks(ax, overlay, data, int(f), ["0.55"] * overlay.parents.size,
                         lw=1.2, ls="--", circles=False)
        _draw_state(ax, state, data, int(f), colours)
        frame_axes(ax, lim)
        ax.set_title(f"frame {f}", fontsize=9)
    for ax in axes.ravel()[frames.size:]:
        ax.axis("off")
    handles = [Line2D([], [], color="0.2", lw=2.5, label="stick: joint to distal end"),
               Line2D([], [], color="0.2", marker="o", ls="", mfc="none", ms=9,
                      label="circle: sd of its children's joints")]
    if overlay is not None:
        handles.append(Line2D([], [], color="0.55", ls="--", label="overlay (truth)"))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=7,
               frameon=False)
    fig.suptitle(title or f"{K} sticks, depth {_tree.tree_depth(state.parents)}")
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return fig


def _draw_sticks(ax, state, data, f: int, colours, lw=2.5, ls="-", circles=True):
    """One state's sticks at frame f (original units)."""
    import matplotlib.pyplot as plt

    starts, ends = _stick_segments(state, data)
    for k in range(1, state.parents.size):
        seg = np.stack([starts[k - 1, f], ends[k - 1, f]])
        ax.plot(seg[:, 0], seg[:, 1], ls, color=colours[k - 1], lw=lw, alpha=0.85)
        if circles:
            radius = data.scale / np.sqrt(state.s_T[k])
            ax.add_patch(plt.Circle(seg[1], radius, fill=False, color=colours[k - 1], lw=1))


def _draw_state(ax, state, data, f: int, colours=None, markers: bool = True):
    """Draw one state's sticks (joint to distal end), joint circles and markers at frame f."""
    K = state.parents.size - 1
    colours = colours or stick_colours(state, data.labels)
    x = data.to_original(data.positions)
    if markers:
        for k in range(1, K + 1):
            members = state.indicators == k
            ax.scatter(x[members, f, 0], x[members, f, 1], s=18, color=colours[k - 1],
                       marker=MARKERS[(k - 1) % len(MARKERS)], label=f"stick {k}")
    _draw_sticks(ax, state, data, f, colours)


def pooled_draws(trace, n: int | None, late: bool = False):
    """(chain, draw) pairs spread evenly over all chains' kept draws (all when n is None);
    ``late``: only from the second half of each chain, spread over chains and time."""
    first = trace.n_draws // 2 if late else 0
    pairs = [(c, d) for d in range(first, trace.n_draws) for c in range(trace.n_chains)]
    if n is None or n >= len(pairs):
        return pairs
    return [pairs[i] for i in np.linspace(0, len(pairs) - 1, n).astype(int)]


def structure_frames(data, n: int = 3) -> np.ndarray:
    """``n`` frames that show the figure's structure: the frames where the markers are most
    spread out (largest mean squared distance from the frame's centre), chosen from the
    more spread half of the frames and spaced over time."""
    x, m = np.nan_to_num(data.positions), data.mask
    seen = np.maximum(m.sum(axis=0), 1)
    centre = np.sum(x * m[..., None], axis=0) / seen[:, None]
    spread = np.sum(m * np.sum((x - centre) ** 2, axis=-1), axis=0) / seen
    spread[~m.any(axis=0)] = -np.inf  # a frame with every marker hidden shows nothing
    wide = np.sort(np.argsort(spread)[::-1][: max(n, (data.n_frames + 1) // 2)])
    return wide[np.linspace(0, wide.size - 1, min(n, wide.size)).astype(int)]


def predictive_log_density(trace, frame: int, grid: int = 80, n_draws: int | None = 50,
                           pad: float = 0.15):
    """The predictive log-density of a marker position at ``frame``, averaged over posterior
    draws (paper Fig. 2 bottom right, Figs. 6-7 bottom rows): ``(xs, ys, log_density)``.

    For one draw a new marker joins stick k with probability n_k / I and lies at
    ``N(R_kf [l_k/2, 0] + T_kf, R_kf D_k R_kf^T + I/s_x,k)`` (y integrated out, docs/model.md
    section 3); the mixture densities are averaged over ``n_draws`` draws spread over all
    chains. The grid (in the data's original units) covers the observed markers with a margin.
    """
    data = trace.data
    x = data.to_original(data.positions)[:, frame]
    lo, hi = np.nanmin(x, axis=0), np.nanmax(x, axis=0)
    span = np.max(hi - lo)
    lo, hi = lo - pad * span, hi + pad * span
    xs, ys = np.linspace(lo[0], hi[0], grid), np.linspace(lo[1], hi[1], grid)
    pts = (np.stack(np.meshgrid(xs, ys), -1) - data.offset[frame]) / data.scale  # model units
    dens = np.zeros(pts.shape[:2])
    draws = pooled_draws(trace, n_draws)
    for c, d in draws:
        st = trace.state(c, d)
        K = st.parents.size - 1
        w = np.bincount(st.indicators, minlength=K + 1)[1:] / st.indicators.size
        L = stick_lengths(st.s_yh)[1:]
        th = st.theta[1:, frame]
        R = np.stack([np.stack([np.cos(th), -np.sin(th)], -1),
                      np.stack([np.sin(th), np.cos(th)], -1)], -2)  # (K, 2, 2)
        mean = np.einsum("kab,kb->ka", R, np.stack([L / 2, np.zeros(K)], -1)) + st.T[1:, frame]
        D = np.zeros((K, 2, 2))
        D[:, 0, 0], D[:, 1, 1] = 1.0 / st.s_yh[1:], 1.0 / st.s_yv[1:]
        cov = R @ D @ np.swapaxes(R, 1, 2) + np.eye(2) / st.s_x[1:, None, None]
        inv = np.linalg.inv(cov)
        diff = pts[:, :, None, :] - mean  # (G, G, K, 2)
        q = np.einsum("ijka,kab,ijkb->ijk", diff, inv, diff)
        norm = w / (2 * np.pi * np.sqrt(np.linalg.det(cov)))
        dens += np.sum(norm * np.exp(-0.5 * q), axis=-1)
    dens /= len(draws)
    # the density of original-unit positions: divide by the Jacobian scale^2
    return xs, ys, np.log(np.maximum(dens, 1e-300)) - 2 * np.log(data.scale)


def plot_predictive_density(trace, frames=None, grid: int = 80, n_draws: int | None = 50,
                            levels: int = 12):
    """Filled contours of the averaged predictive log-density at chosen frames (default:
    :func:`structure_frames`, where the figure is most spread out), with the markers on top
    coloured by their stick in the maximum a posteriori draw, and a colour bar (paper Fig. 2
    bottom right, Figs. 6 and 7 bottom rows)."""
    import matplotlib.pyplot as plt

    data = trace.data
    frames = structure_frames(data, 3) if frames is None else np.atleast_1d(frames)
    fig, axes = plt.subplots(1, frames.size, figsize=(3.6 * frames.size + 0.8, 3.6),
                             squeeze=False)
    x = data.to_original(data.positions)
    best = trace.map_state()
    colours = np.array(stick_colours(best, data.labels))[best.indicators - 1]
    filled = None
    for ax, f in zip(axes[0], frames, strict=True):
        xs, ys, logd = predictive_log_density(trace, int(f), grid, n_draws)
        top = logd.max()
        filled = ax.contourf(xs, ys, logd, levels=np.linspace(top - 12, top, levels),
                             cmap="Greys", extend="min")
        ax.scatter(x[:, f, 0], x[:, f, 1], s=14, c=colours, edgecolor="k", lw=0.3)
        frame_axes(ax, ((xs[0], xs[-1]), (ys[0], ys[-1])))
        ax.set_title(f"frame {f}", fontsize=9)
    bar = fig.colorbar(filled, ax=list(axes[0]), shrink=0.85)
    bar.set_label("log density of a marker (per squared data unit)", fontsize=8)
    fig.suptitle("predictive density, averaged over posterior draws; markers by MAP stick",
                 fontsize=10)
    return fig


def plot_posterior_samples(trace, frame: int | None = None, n: int = 3):
    """``n`` posterior draws side by side at one frame (default: the frame where the figure
    is most spread out), drawn from the second half of the chains and spread over chains
    and time (paper Figs. 6 and 7, top rows)."""
    import matplotlib.pyplot as plt

    data = trace.data
    frame = int(structure_frames(data, 1)[0]) if frame is None else int(frame)
    draws = pooled_draws(trace, n, late=True)
    fig, axes = plt.subplots(1, len(draws), figsize=(3.4 * len(draws), 3.6), squeeze=False)
    limits = _panel_limits(data, [frame])[0]
    for ax, (c, d) in zip(axes[0], draws, strict=True):
        st = trace.state(c, d)
        _draw_state(ax, st, data, frame)
        frame_axes(ax, limits)
        k = st.parents.size - 1
        ax.set_title(f"chain {c}, draw {d}: {k} stick{'s' if k != 1 else ''}", fontsize=9)
    fig.suptitle(f"posterior samples at frame {frame}", fontsize=10)
    fig.tight_layout()
    return fig


def plot_imputed(trace, truth, frames=None, bar=None):
    """Imputed against true occluded markers (paper Fig. 9).

    ``truth`` is the unoccluded MarkerData; the hidden entries are those unobserved in
    ``trace.data``. Imputed positions are the posterior means of ``missing_predictive``;
    ``bar`` (the (F, 2) edges of :func:`bnptree.data.bar_edges`) draws the occluder.
    """
    import matplotlib.pyplot as plt

    data = trace.data
    hidden = ~data.mask
    if not hidden.any():
        raise ValueError("the trace's data have no unobserved entries to compare")
    if truth.positions.shape != data.positions.shape:
        raise ValueError("truth must have the same shape as the trace's data")
    if frames is None:
        with_hidden = np.flatnonzero(hidden.any(axis=0))
        frames = with_hidden[np.linspace(0, with_hidden.size - 1, min(4, with_hidden.size)
                                         ).astype(int)]
    frames = np.atleast_1d(frames)
    pred = np.asarray(trace.posterior["missing_predictive"])
    mean = data.to_original(pred.reshape((-1,) + pred.shape[2:]).mean(axis=0))
    true = truth.to_original(truth.positions)
    seen = data.to_original(data.positions)
    fig, axes = plt.subplots(1, frames.size, figsize=(3.4 * frames.size, 3.4), squeeze=False)
    for ax, f in zip(axes[0], frames, strict=True):
        h = hidden[:, f]
        ax.scatter(seen[~h, f, 0], seen[~h, f, 1], s=12, color="0.5", label="observed")
        ax.scatter(true[h, f, 0], true[h, f, 1], s=30, facecolor="none", edgecolor="g",
                   label="true (hidden)")
        ax.scatter(mean[h, f, 0], mean[h, f, 1], s=14, color="g", marker="x",
                   label="imputed")
        if bar is not None:
            lo, hi = ax.get_ylim()
            ax.axvspan(bar[f, 0], bar[f, 1], color="r", alpha=0.15)
            ax.set_ylim(lo, hi)
        ax.set_title(f"frame {f}")
        ax.set_aspect("equal")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def canvas_image(fig):
    """The figure as drawn now, a palette image for a GIF frame (PIL)."""
    from PIL import Image

    fig.canvas.draw()
    rgb = Image.frombuffer("RGBA", fig.canvas.get_width_height(),
                           fig.canvas.buffer_rgba()).convert("RGB")
    return rgb.quantize(colors=64, method=Image.Quantize.FASTOCTREE)


def save_gif(images, path: str, fps: int) -> None:
    """Write palette images as a looping GIF at ``fps`` frames a second."""
    images[0].save(path, save_all=True, append_images=images[1:], duration=1000 / fps,
                   loop=0)


def _stick_segments(state, data) -> tuple[np.ndarray, np.ndarray]:
    """Every stick's joint and distal end over all frames, in original units:
    ``(starts, ends)``, each (K, F, 2) for sticks 1..K."""
    L = stick_lengths(state.s_yh)[1:, None, None]
    th = state.theta[1:]
    starts = state.T[1:]
    ends = starts + L * np.stack([np.cos(th), np.sin(th)], axis=-1)
    return starts * data.scale + data.offset, ends * data.scale + data.offset


def animate(state, data, path: str, fps: int = 8):
    """Write an animated GIF of a state's stick figure over all frames; returns ``path``.

    Each frame's axes follow the figure (centred on that frame's markers) at one scale for
    the whole motion, so the figure keeps its size as it moves; they carry no ticks (the
    window moves with the figure, and ticks would be most of the drawing time). The
    figure's artists are drawn once and moved frame by frame."""
    import matplotlib.pyplot as plt

    limits = _panel_limits(data, np.arange(data.n_frames))
    fig, ax = plt.subplots(figsize=(4, 4))
    colours = stick_colours(state, data.labels)
    x = data.to_original(data.positions)
    starts, ends = _stick_segments(state, data)
    K = state.parents.size - 1
    members = [state.indicators == k for k in range(1, K + 1)]
    dots = [ax.scatter(x[m, 0, 0], x[m, 0, 1], s=18, color=colours[k],
                       marker=MARKERS[k % len(MARKERS)]) for k, m in enumerate(members)]
    lines = [ax.plot(*np.stack([starts[k, 0], ends[k, 0]]).T, "-", color=colours[k], lw=2.5,
                     alpha=0.85)[0] for k in range(K)]
    radii = data.scale / np.sqrt(state.s_T[1:])
    circles = [ax.add_patch(plt.Circle(ends[k, 0], radii[k], fill=False, color=colours[k],
                                       lw=1)) for k in range(K)]
    frame_axes(ax, limits[0])
    ax.set_xticks([])
    ax.set_yticks([])
    title = ax.set_title("", fontsize=9)

    images = []
    for f in range(data.n_frames):
        for k in range(K):
            dots[k].set_offsets(x[members[k], f])
            lines[k].set_data(*np.stack([starts[k, f], ends[k, f]]).T)
            circles[k].center = ends[k, f]
        (x0, x1), (y0, y1) = limits[f]
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        title.set_text(f"frame {f}")
        images.append(canvas_image(fig))
    plt.close(fig)
    save_gif(images, path, fps)
    return path
