"""What ``fit``, ``demo`` and ``plot`` write: the trace, the summary and the figures."""

from __future__ import annotations

import os

import numpy as np

from .summary import summary_text

__all__ = ["PLOT_KINDS", "UserError", "open_trace", "write_figures", "write_outputs"]



class UserError(Exception):
    """An error in the user's input: printed as one line, exit status 2."""


def write_outputs(trace, data, out: str, elapsed: float, truth=None) -> str:
    """Write trace.nc, summary.txt and the figures of a finished run into ``out`` (with a
    known truth also the truth's stick figure, and the MAP drawn over it)."""
    import matplotlib.pyplot as plt

    from .. import plot

    os.makedirs(os.path.join(out, "figures"), exist_ok=True)
    trace.to_netcdf(os.path.join(out, "trace.nc"))
    text = summary_text(trace) + f"\nsampling took {elapsed:.1f} s\n"
    with open(os.path.join(out, "summary.txt"), "w") as fh:
        fh.write(text)
    write_figures(trace, os.path.join(out, "figures"), "all")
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


PLOT_KINDS = ("stick", "density", "samples", "diagnostics", "gif", "all")


def write_figures(trace, out: str, kind: str) -> list[str]:
    """Write the figures of ``kind`` for a trace into the directory ``out``."""

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .. import plot

    os.makedirs(out, exist_ok=True)
    written = []
    data = trace.data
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
