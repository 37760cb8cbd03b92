"""The 3-D model's figures (matplotlib): the stick figure in 3-D (mplot3d) with its side and
front projections, predictive densities and posterior samples in the side projection, and
an animation. Positions are in the data's original units; the side view is the one the
readers find from the data (docs/data.md), the front view looks along it."""

from __future__ import annotations

import numpy as np

from ..core import tree as _tree
from ..data.recording import view_matrix
from ..models.stick2d.figures import (
    canvas_image,
    frame_axes,
    pooled_draws,
    save_gif,
    stick_colours,
    structure_frames,
)
from ..models.stick3d.state import stick_lengths

__all__ = ["animate", "plot_posterior_samples", "plot_predictive_density", "plot_stick_figure",
           "predictive_log_density", "projections"]


def projections(data) -> dict:
    """The side and front views (2 x 3 each) of the data's original-unit positions."""
    x = data.to_original(data.positions)
    return {"side": view_matrix(x, "side"), "front": view_matrix(x, "front")}


def _segments(state, data, f: int) -> np.ndarray:
    """Each stick's joint and distal end at frame f in original units, (K, 2, 3)."""
    L = stick_lengths(state.s_yh)[1:]
    start = state.T[1:, f]
    end = start + L[:, None] * state.R[1:, f, :, 0]
    return np.stack([start, end], axis=1) * data.scale + data.offset[f]


def _draw(ax, state, data, f, colours, P=None, lw=2.5, ls="-", markers=True):
    """Sticks (and markers) at frame f, in 3-D or through the 2 x 3 projection P."""
    seg = _segments(state, data, f)
    x = data.to_original(data.positions)[:, f]
    if P is not None:
        seg, x = seg @ P.T, x @ P.T
    for k in range(seg.shape[0]):
        ax.plot(*seg[k].T, ls, color=colours[k], lw=lw, alpha=0.85)
        if markers:
            m = state.indicators == k + 1
            ax.scatter(*x[m].T, s=14, color=colours[k])


def _limits(points, pad=0.25):
    lo, hi = np.nanmin(points, axis=0), np.nanmax(points, axis=0)
    c, half = (lo + hi) / 2, (1 + pad) * max(float(np.max(hi - lo)) / 2, 1e-12)
    return [(v - half, v + half) for v in c]


def plot_stick_figure(state, data, frames=None, ncols: int = 4, title: str | None = None,
                      overlay=None):
    """The stick figure at chosen frames: a 3-D view (top row) and the side and front
    projections of the same state (rows 2 and 3); ``overlay`` (e.g. the truth) in dashed
    grey under it. Markers and sticks are coloured by stick (matched to ``data.labels``)."""
    import matplotlib.pyplot as plt

    F = data.n_frames
    frames = np.linspace(0, F - 1, min(F, 4)).astype(int) if frames is None else np.atleast_1d(
        frames)[:ncols]
    n = frames.size
    fig = plt.figure(figsize=(3.4 * n, 9.6))
    colours = stick_colours(state, data.labels)
    views = projections(data)
    x = data.to_original(data.positions)
    for col, f in enumerate(frames):
        f = int(f)
        ax = fig.add_subplot(3, n, col + 1, projection="3d")
        if overlay is not None:
            _draw(ax, overlay, data, f, ["0.55"] * overlay.parents.size, lw=1.2, ls="--",
                  markers=False)
        _draw(ax, state, data, f, colours)
        for setter, lim in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), _limits(x[:, f]),
                               strict=True):
            setter(*lim)
        ax.set_title(f"frame {f}", fontsize=9)
        for row, (name, P) in enumerate(views.items(), start=1):
            ax2 = fig.add_subplot(3, n, row * n + col + 1)
            if overlay is not None:
                _draw(ax2, overlay, data, f, ["0.55"] * overlay.parents.size, P, lw=1.2,
                      ls="--", markers=False)
            _draw(ax2, state, data, f, colours, P)
            lim = _limits(x[:, f] @ P.T)
            frame_axes(ax2, lim)
            ax2.set_title(f"{name} view, frame {f}", fontsize=8)
    fig.suptitle(title or f"{state.parents.size - 1} sticks, depth "
                 f"{_tree.tree_depth(state.parents)}")
    fig.tight_layout()
    return fig


def predictive_log_density(trace, frame: int, grid: int = 80, n_draws: int | None = 50,
                           pad: float = 0.15, view: str = "side"):
    """The predictive log-density of a marker's position at ``frame`` seen through ``view``
    (``"side"`` or ``"front"``), averaged over posterior draws: ``(xs, ys, log_density)``.
    For one draw a new marker joins stick k with probability n_k / I and lies at
    ``N(R m_k + T, R D_k R^T + I / s_x)`` (y integrated out), which the projection P maps to
    ``N(P mean, P cov P^T)``."""
    data = trace.data
    P = projections(data)[view]
    x = data.to_original(data.positions)[:, frame] @ P.T
    lo, hi = np.nanmin(x, axis=0), np.nanmax(x, axis=0)
    span = np.max(hi - lo)
    lo, hi = lo - pad * span, hi + pad * span
    xs, ys = np.linspace(lo[0], hi[0], grid), np.linspace(lo[1], hi[1], grid)
    pts = np.stack(np.meshgrid(xs, ys), -1)
    dens = np.zeros(pts.shape[:2])
    draws = pooled_draws(trace, n_draws)
    for c, d in draws:
        st = trace.state(c, d)
        K = st.parents.size - 1
        w = np.bincount(st.indicators, minlength=K + 1)[1:] / st.indicators.size
        R = st.R[1:, frame]
        mean = (3.0 / np.sqrt(st.s_yh[1:]))[:, None] * R[..., :, 0] + st.T[1:, frame]
        mean = (mean * data.scale + data.offset[frame]) @ P.T
        D = np.zeros((K, 3, 3))
        D[:, 0, 0], D[:, 1, 1], D[:, 2, 2] = 1 / st.s_yh[1:], 1 / st.s_yv[1:], 1 / st.s_yv[1:]
        cov3 = (R @ D @ np.swapaxes(R, 1, 2) + np.eye(3) / st.s_x[1:, None, None])
        cov = data.scale**2 * P @ cov3 @ P.T
        inv = np.linalg.inv(cov)
        diff = pts[:, :, None, :] - mean
        q = np.einsum("ijka,kab,ijkb->ijk", diff, inv, diff)
        dens += np.sum(w / (2 * np.pi * np.sqrt(np.linalg.det(cov))) * np.exp(-0.5 * q), -1)
    dens /= len(draws)
    return xs, ys, np.log(np.maximum(dens, 1e-300))


def plot_predictive_density(trace, frames=None, grid: int = 80, n_draws: int | None = 50,
                            levels: int = 12):
    """Filled contours of the averaged predictive log-density in the side (top) and front
    (bottom) views at chosen frames, the markers on top coloured by their MAP stick."""
    import matplotlib.pyplot as plt

    data = trace.data
    frames = structure_frames(data, 3) if frames is None else np.atleast_1d(frames)
    fig, axes = plt.subplots(2, frames.size, figsize=(3.6 * frames.size + 0.8, 7.2),
                             squeeze=False)
    best = trace.map_state()
    colours = np.array(stick_colours(best, data.labels))[best.indicators - 1]
    x = data.to_original(data.positions)
    filled = None
    for row, view in enumerate(("side", "front")):
        P = projections(data)[view]
        for ax, f in zip(axes[row], frames, strict=True):
            xs, ys, logd = predictive_log_density(trace, int(f), grid, n_draws, view=view)
            top = logd.max()
            filled = ax.contourf(xs, ys, logd, levels=np.linspace(top - 12, top, levels),
                                 cmap="Greys", extend="min")
            p = x[:, f] @ P.T
            ax.scatter(p[:, 0], p[:, 1], s=14, c=colours, edgecolor="k", lw=0.3)
            frame_axes(ax, ((xs[0], xs[-1]), (ys[0], ys[-1])))
            ax.set_title(f"{view} view, frame {f}", fontsize=9)
    bar = fig.colorbar(filled, ax=list(axes.ravel()), shrink=0.85)
    bar.set_label("log density of a marker (per squared data unit)", fontsize=8)
    fig.suptitle("predictive density, averaged over posterior draws; markers by MAP stick",
                 fontsize=10)
    return fig


def plot_posterior_samples(trace, frame: int | None = None, n: int = 3):
    """``n`` posterior draws side by side at one frame (default: where the figure is most
    spread out), in 3-D (top) and in the side view (bottom)."""
    import matplotlib.pyplot as plt

    data = trace.data
    frame = int(structure_frames(data, 1)[0]) if frame is None else int(frame)
    draws = pooled_draws(trace, n, late=True)
    fig = plt.figure(figsize=(3.4 * len(draws), 6.8))
    P = projections(data)["side"]
    x = data.to_original(data.positions)[:, frame]
    for col, (c, d) in enumerate(draws):
        st = trace.state(c, d)
        colours = stick_colours(st, data.labels)
        ax = fig.add_subplot(2, len(draws), col + 1, projection="3d")
        _draw(ax, st, data, frame, colours)
        for setter, lim in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), _limits(x),
                               strict=True):
            setter(*lim)
        ax.set_title(f"chain {c}, draw {d}: {st.parents.size - 1} sticks", fontsize=8)
        ax2 = fig.add_subplot(2, len(draws), len(draws) + col + 1)
        _draw(ax2, st, data, frame, colours, P)
        frame_axes(ax2, _limits(x @ P.T))
    fig.suptitle(f"posterior samples at frame {frame}", fontsize=10)
    fig.tight_layout()
    return fig


def animate(state, data, path: str, fps: int = 8):
    """Write an animated GIF of the 3-D stick figure over all frames; returns ``path``."""
    import matplotlib.pyplot as plt

    x = data.to_original(data.positions)
    lims = _limits(x.reshape(-1, 3))
    fig = plt.figure(figsize=(4, 4))
    ax = fig.add_subplot(projection="3d")
    colours = stick_colours(state, data.labels)
    images = []
    for f in range(data.n_frames):
        ax.clear()
        _draw(ax, state, data, f, colours)
        for setter, lim in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), lims, strict=True):
            setter(*lim)
        ax.set_title(f"frame {f}", fontsize=9)
        images.append(canvas_image(fig))
    plt.close(fig)
    save_gif(images, path, fps)
    return path
