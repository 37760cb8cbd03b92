"""What ``fit``, ``demo`` and ``plot`` write: the trace, the summary and the figures."""

from __future__ import annotations

import os

import numpy as np

from .summary import summary_text

__all__ = ["PLOT_KINDS", "UserError", "open_occlusion", "open_trace", "save_occlusion",
           "write_figures", "write_outputs"]

OCCLUSION_FILE = "occlusion.npz"  # beside trace/: the positions the bar hid, and its width



class UserError(Exception):
    """An error in the user's input: printed as one line, exit status 2."""


def write_outputs(trace, data, out: str, elapsed: float, truth=None, occlusion=None) -> str:
    """Write trace.nc, summary.txt and the figures of a finished run into ``out`` (with a
    known truth also the truth's stick figure, and the MAP drawn over it; with the
    ``occlusion`` of :func:`open_occlusion` the imputed markers against the hidden ones)."""
    import matplotlib.pyplot as plt

    from .. import plot

    os.makedirs(os.path.join(out, "figures"), exist_ok=True)
    trace.to_netcdf(os.path.join(out, "trace.nc"))
    text = summary_text(trace) + f"\nsampling took {elapsed:.1f} s\n"
    with open(os.path.join(out, "summary.txt"), "w") as fh:
        fh.write(text)
    write_figures(trace, os.path.join(out, "figures"), "all", occlusion)
    if truth is not None:
        frames = np.linspace(0, data.n_frames - 1, 4).astype(int)
        for fig, name in ((plot.plot_stick_figure(truth, data, frames, title="truth"),
                           "truth.png"),
                          (plot.plot_stick_figure(trace.map_state(), data, frames,
                                                  title="maximum a posteriori (colour) over "
                                                  "the truth (dashed)", overlay=truth),
                           "map_over_truth.png")):
            fig.savefig(os.path.join(out, "figures", name), dpi=110)
            plt.close(fig)
    return text


PLOT_KINDS = ("stick", "density", "samples", "diagnostics", "gif", "imputed", "all")


def save_occlusion(out: str, full, width: float) -> None:
    """Keep what ``fit --occlude`` hid: the unoccluded data's positions (model units) and
    the bar's width, in ``out``/occlusion.npz."""
    np.savez(os.path.join(out, OCCLUSION_FILE), positions=full.positions, width=width)


def open_occlusion(path: str, data):
    """``(truth, width)`` for the run at ``path`` (a fit's --out directory or its trace/
    folder) if ``fit --occlude`` made it, else None: ``truth`` is ``data`` with the hidden
    positions back."""
    from ..core.markers import MarkerData

    store = os.path.exists(os.path.join(path, "run.pkl"))  # the trace/ folder itself
    name = os.path.join(os.path.dirname(os.path.abspath(path)) if store else path,
                        OCCLUSION_FILE)
    if not os.path.exists(name):
        return None
    with np.load(name) as f:
        positions, width = f["positions"], float(f["width"])
    if positions.shape != data.positions.shape:
        raise UserError(f"{name} does not match the trace's data ({positions.shape} against "
                        f"{data.positions.shape})")
    truth = MarkerData(positions, names=data.names, frame_rate=data.frame_rate,
                       labels=data.labels, offset=data.offset, scale=data.scale)
    return truth, width


def write_figures(trace, out: str, kind: str, occlusion=None) -> list[str]:
    """Write the figures of ``kind`` for a trace into the directory ``out``; ``imputed``
    (the paper's Fig. 9 and 11: imputed against hidden markers, and the bar) needs the
    ``occlusion`` of :func:`open_occlusion` and a trace of the imputing model in 2-D, and
    ``all`` includes it when it can be drawn."""

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .. import plot

    data = trace.data
    imputed = (occlusion is not None and "missing_predictive" in trace.posterior
               and data.n_dims == 2)
    if kind == "imputed" and not imputed:
        raise UserError("no imputed markers to draw: the imputed figure needs a 2-D run of "
                        "'bnptree fit --occlude WIDTH --missing impute'")
    os.makedirs(out, exist_ok=True)
    written = []
    frames = np.linspace(0, data.n_frames - 1, 4).astype(int)

    def save(fig, name):
        written.append(os.path.join(out, name))
        fig.savefig(written[-1], dpi=110)
        plt.close(fig)

    if kind in ("stick", "all"):
        save(plot.plot_stick_figure(trace.map_state(), data, frames,
                                    title="maximum a posteriori stick figure"),
             "map_stick_figure.png")
    if kind in ("density", "all"):
        save(plot.plot_predictive_density(trace, frames[1:]), "predictive_density.png")
    if kind in ("samples", "all"):
        save(plot.plot_posterior_samples(trace, n=3), "posterior_samples.png")
    if kind in ("diagnostics", "all"):
        save(plot.plot_diagnostics(trace), "diagnostics.png")
    if kind in ("gif", "all"):
        written.append(plot.animate(trace.map_state(), data, os.path.join(out, "map.gif")))
    if kind in ("imputed", "all") and imputed:
        from ..data import bar_edges

        truth, width = occlusion
        save(plot.plot_imputed(trace, truth, bar=bar_edges(truth, width=width)),
             "imputed.png")
    return written


def open_trace(path: str):

    from ..sampling import load_trace

    if not os.path.exists(path):
        raise FileNotFoundError(f"no such trace: {path}")
    store = os.path.join(path, "trace")
    if not os.path.exists(os.path.join(path, "run.pkl")) and os.path.exists(store):
        path = store  # the output directory of demo or fit
    if not os.path.exists(os.path.join(path, "run.pkl")):
        raise UserError(f"{path} is not a bnptree trace store (no run.pkl); pass the --out "
                        "directory of 'bnptree fit' or 'bnptree demo', or its trace/ folder")
    return load_trace(path)
