"""The stick model's figures (matplotlib): stick figures (paper Fig. 2), predictive densities
and posterior samples (Figs. 2, 6, 7), imputed markers (Fig. 9) and an animation.

Every function returns a ``matplotlib.figure.Figure``; positions are drawn in the data's
original units (``MarkerData.to_original``).
"""

from __future__ import annotations

import numpy as np

from ...core import tree as _tree
from .state import stick_lengths

__all__ = ["animate", "plot_imputed", "plot_posterior_samples",
           "plot_predictive_density", "plot_stick_figure", "predictive_log_density"]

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
    for ax, f in zip(axes.ravel(), frames, strict=False):
        _draw_state(ax, state, data, int(f), colours)
        ax.set_title(f"frame {f}")
    for ax in axes.ravel()[frames.size:]:
        ax.axis("off")
    fig.suptitle(title or f"{K} sticks, depth {_tree.tree_depth(state.parents)}")
    fig.tight_layout()
    return fig


def _draw_state(ax, state, data, f: int, colours=None, markers: bool = True):
    """Draw one state's sticks (joint to distal end), joint circles and markers at frame f."""
    import matplotlib.pyplot as plt

    K = state.parents.size - 1
    colours = colours or _colours(K)
    L = stick_lengths(state.s_yh)[1:]
    x = data.to_original(data.positions)
    for k in range(1, K + 1):
        if markers:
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
    ax.set_aspect("equal")


def _pooled_draws(trace, n: int | None):
    """(chain, draw) pairs spread evenly over all chains' kept draws (all when n is None)."""
    pairs = [(c, d) for c in range(trace.n_chains) for d in range(trace.n_draws)]
    if n is None or n >= len(pairs):
        return pairs
    return [pairs[i] for i in np.linspace(0, len(pairs) - 1, n).astype(int)]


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
    draws = _pooled_draws(trace, n_draws)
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
    """Filled contours of the averaged predictive log-density at chosen frames, with the
    observed markers on top (paper Fig. 2 bottom right, Figs. 6 and 7 bottom rows)."""
    import matplotlib.pyplot as plt

    data = trace.data
    frames = (np.linspace(0, data.n_frames - 1, 3).astype(int) if frames is None
              else np.atleast_1d(frames))
    fig, axes = plt.subplots(1, frames.size, figsize=(3.6 * frames.size, 3.4), squeeze=False)
    x = data.to_original(data.positions)
    for ax, f in zip(axes[0], frames, strict=True):
        xs, ys, logd = predictive_log_density(trace, int(f), grid, n_draws)
        top = logd.max()
        ax.contourf(xs, ys, logd, levels=np.linspace(top - 12, top, levels), cmap="viridis",
                    extend="min")
        ax.scatter(x[:, f, 0], x[:, f, 1], s=8, color="white", edgecolor="k", lw=0.4)
        ax.set_title(f"frame {f}")
        ax.set_aspect("equal")
    fig.suptitle("predictive log-density, averaged over posterior draws")
    fig.tight_layout()
    return fig


def plot_posterior_samples(trace, frame: int | None = None, n: int = 3):
    """``n`` posterior draws side by side at one frame (paper Figs. 6 and 7, top rows)."""
    import matplotlib.pyplot as plt

    data = trace.data
    frame = data.n_frames // 2 if frame is None else int(frame)
    draws = _pooled_draws(trace, n)
    fig, axes = plt.subplots(1, len(draws), figsize=(3.4 * len(draws), 3.4), squeeze=False)
    for ax, (c, d) in zip(axes[0], draws, strict=True):
        st = trace.state(c, d)
        _draw_state(ax, st, data, frame)
        ax.set_title(f"chain {c}, draw {d}: {st.parents.size - 1} sticks", fontsize=9)
    fig.suptitle(f"posterior samples at frame {frame}")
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


def animate(state, data, path: str, fps: int = 8):
    """Write an animated GIF of a state's stick figure over all frames; returns ``path``."""
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    x = data.to_original(data.positions)
    lo, hi = np.nanmin(x, axis=(0, 1)), np.nanmax(x, axis=(0, 1))
    pad = 0.1 * np.max(hi - lo)
    fig, ax = plt.subplots(figsize=(4, 4))
    colours = _colours(state.parents.size - 1)

    def frame(f):
        ax.clear()
        _draw_state(ax, state, data, int(f), colours)
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_title(f"frame {f}")
        return []

    anim = FuncAnimation(fig, frame, frames=data.n_frames, blit=False)
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return path

