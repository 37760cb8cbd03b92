"""The text summary of a trace (``bnptree summary`` and the files of ``fit`` and ``demo``)."""

from __future__ import annotations

import textwrap

import numpy as np

__all__ = ["summary_text"]



def summary_text(trace) -> str:
    """The text summary of a trace: sticks, the MAP tree, acceptance rates, R-hat and ESS."""
    import warnings

    import arviz as az

    from ..core.tree import children
    from ..diagnostics import adjusted_rand_index

    K = trace.posterior["n_sticks"]
    lines = [f"{trace.n_chains} chains x {trace.n_draws} draws ({type(trace.model).__name__})",
             "", "posterior of the number of sticks:"]
    vals, counts = np.unique(K, return_counts=True)
    for v, c in zip(vals, counts, strict=True):
        lines.append(f"  K = {v:2d}: {c / K.size:6.3f}")
    c, d = trace.map_index()
    best = trace.state(c, d)
    best_lp = float(trace.sample_stats["lp"][c, d])
    lines += ["", f"maximum a posteriori tree among the draws with the most frequent K "
                  f"(K = {best.parents.size - 1}, log joint {best_lp:.1f}):"]
    ch = children(best.parents)
    counts_k = np.bincount(best.indicators, minlength=best.parents.size)
    about = trace.model.describe_nodes(best, trace.data)

    def walk(k, depth):
        for c in ch[k]:
            extra = f", {about[c]}" if about[c] else ""
            lines.append(f"  {'  ' * depth}- stick {c}: {plural(counts_k[c], 'marker')}{extra}")
            walk(c, depth + 1)

    lines.append("  root")
    walk(0, 1)
    labels = trace.data.labels
    if labels is not None:
        lines.append(f"adjusted Rand index of the MAP segmentation against the labels: "
                     f"{adjusted_rand_index(labels, best.indicators):.3f}")
    lines += ["", "moves (after warm-up, all chains): accepted of proposed"]
    lines += _move_lines(trace.move_counts(invalid=False))
    if trace.n_chains > 1 and trace.n_draws >= 4:
        idata = trace.to_arviz()
        major = int(az.__version__.split(".")[0])
        post = idata["posterior"].to_dataset() if major >= 1 else idata.posterior
        st = idata["sample_stats"].to_dataset() if major >= 1 else idata.sample_stats
        import xarray as xr

        ds = xr.merge([st[["lp"]], post[["n_sticks"]].astype(float)])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rhat, ess = az.rhat(ds), az.ess(ds)
        lines += ["", "convergence (ArviZ):"]
        for v in ("lp", "n_sticks"):
            lines.append(f"  {v:10s} R-hat {_rhat_text(float(rhat[v]))}   "
                         f"ESS {float(ess[v]):8.1f}")
        if any(float(rhat[v]) > 1.1 for v in ("lp", "n_sticks")):
            lines.append("  (R-hat above 1.1: the chains disagree; run longer or look at "
                         "'bnptree plot TRACE --kind diagnostics')")
    return "\n".join(lines) + "\n"


def _rhat_text(r: float) -> str:
    """R-hat to 3 decimals; '>1000' when chains sit at different constant values (R-hat is
    then huge or infinite), 'nan' when undefined (every draw equal)."""
    if np.isnan(r):
        return "   nan"
    return " >1000" if r > 1000 else f"{r:6.3f}"


STRUCTURE_MOVES = ("split-merge", "subtree", "reversal")


def _move_lines(counts: dict) -> list[str]:
    """One line per move: accepted of proposed and the rate; the Gibbs indicators as the
    share of marker visits that changed node; and what low structure-move rates mean."""
    counts = {n: pa for n, pa in counts.items() if pa[0] > 0}
    width = max([24, *map(len, counts)])
    out = []
    for n, (p, a) in counts.items():
        if n == "indicators":
            what = f"markers that changed node: {a:,} of {p:,} visits"
        else:
            what = f"{a:,} of {p:,}"
        out.append(f"  {n:{width}s} {100 * a / p:6.2f}%  {what}")
    if any(n.startswith(STRUCTURE_MOVES) for n in counts):
        note = ("(structure moves are rarely accepted once the chains have found a good tree: at "
                "equilibrium most proposals to change it are rejected; parameter moves are Gibbs "
                "draws or nearly, so their rates are near 100%)")
        out += textwrap.wrap(note, 88, initial_indent="  ", subsequent_indent="   ")
    return out


def plural(n: int, word: str) -> str:
    """``"1 marker"``, ``"2 markers"``."""
    return f"{n} {word}{'' if n == 1 else 's'}"
