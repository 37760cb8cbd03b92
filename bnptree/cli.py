"""The ``bnptree`` command line (subcommands with ``--help`` each)."""

from __future__ import annotations

import argparse
import sys

import numpy as np


class UserError(Exception):
    """An error in the user's input: printed as one line, exit status 2."""


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (v > 0 and np.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def _cmd_prior(args) -> int:
    from .prior import TreePrior
    from .tree import tree_depth
    from .utils import progress_bar

    prior = TreePrior(args.growth)
    rng = np.random.default_rng(args.seed)
    K = np.empty(args.draws, dtype=np.int64)
    depth = np.empty(args.draws, dtype=np.int64)
    with progress_bar(args.draws, "prior draws", enabled=args.progress) as bar:
        for d in range(args.draws):
            parents, _ = prior.sample(args.markers, rng)
            K[d] = parents.size - 1
            depth[d] = tree_depth(parents)
            bar.update(1)
    expected = float(np.sum(args.growth / (args.growth + np.arange(args.markers))))
    out = sys.stdout
    print(
        f"tree prior: I = {args.markers} data, lambda = {args.growth:g}, "
        f"{args.draws} draws, seed {args.seed}",
        file=out,
    )
    print(f"number of nodes K: mean {K.mean():.3f} (exact E[K] = {expected:.3f}), "
          f"sd {K.std():.3f}", file=out)
    _print_histogram("K", K, out)
    print(f"tree depth: mean {depth.mean():.3f}, sd {depth.std():.3f}", file=out)
    _print_histogram("depth", depth, out)
    return 0


def summary_text(trace) -> str:
    """The text summary of a trace: sticks, the MAP tree, acceptance rates, R-hat and ESS."""
    import warnings

    import arviz as az

    from .diagnostics import adjusted_rand_index
    from .tree import children

    K = trace.posterior["n_sticks"]
    lines = [f"{trace.n_chains} chains x {trace.n_draws} draws ({type(trace.model).__name__})",
             "", "posterior of the number of sticks:"]
    vals, counts = np.unique(K, return_counts=True)
    for v, c in zip(vals, counts, strict=True):
        lines.append(f"  K = {v:2d}: {c / K.size:6.3f}")
    best = trace.map_state()
    best_lp = float(np.nanmax(trace.sample_stats["lp"]))
    lines += ["", f"maximum a posteriori tree (log joint {best_lp:.1f}):"]
    ch = children(best.parents)
    counts_k = np.bincount(best.indicators, minlength=best.parents.size)
    lengths = getattr(best, "lengths", None)

    def walk(k, depth):
        for c in ch[k]:
            extra = f", length {lengths[c] * trace.data.scale:.3g}" if lengths is not None else ""
            lines.append(f"  {'  ' * depth}- stick {c}: {counts_k[c]} markers{extra}")
            walk(c, depth + 1)

    lines.append("  root")
    walk(0, 1)
    labels = getattr(trace.data, "labels", None)
    if labels is not None:
        lines.append(f"adjusted Rand index of the MAP segmentation against the labels: "
                     f"{adjusted_rand_index(labels, best.indicators):.3f}")
    lines += ["", "acceptance rates:"]
    rates = {n: r for n, r in trace.acceptance_rates(invalid=False).items() if np.isfinite(r)}
    width = max([24, *map(len, rates)])
    for n, r in rates.items():
        lines.append(f"  {n:{width}s} {r:6.3f}")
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


def _write_outputs(trace, data, out: str, elapsed: float, truth=None) -> str:
    """Write trace.nc, summary.txt and the figures of a finished run into ``out``."""
    import os

    from . import plot

    os.makedirs(os.path.join(out, "figures"), exist_ok=True)
    trace.to_netcdf(os.path.join(out, "trace.nc"))
    text = summary_text(trace) + f"\nsampling took {elapsed:.1f} s\n"
    with open(os.path.join(out, "summary.txt"), "w") as fh:
        fh.write(text)
    _write_figures(trace, os.path.join(out, "figures"), "all")
    if truth is not None:
        frames = np.linspace(0, data.n_frames - 1, 4).astype(int)
        plot.plot_stick_figure(truth, data, frames, title="truth").savefig(
            os.path.join(out, "figures", "truth.png"), dpi=110)
    return text


PLOT_KINDS = ("stick", "density", "samples", "diagnostics", "gif", "all")


def _write_figures(trace, out: str, kind: str) -> list[str]:
    """Write the figures of ``kind`` for a trace into the directory ``out``."""
    import os

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import plot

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


def _run(model, data, args, out: str, truth=None) -> int:
    """Sample with the default kernel into ``out`` (checkpointed) and write the outputs."""
    import os
    import time

    from .kernel import default_kernel
    from .sampling import sample

    if os.path.exists(os.path.join(out, "trace", "run.pkl")):
        raise UserError(f"{out} already holds a run; choose another --out")
    os.makedirs(out, exist_ok=True)
    t0 = time.perf_counter()
    trace = sample(model, data, kernel=default_kernel(model), draws=args.draws, tune=args.tune,
                   chains=args.chains, seed=args.seed, progress=args.progress,
                   checkpoint=os.path.join(out, "trace"))
    text = _write_outputs(trace, data, out, time.perf_counter() - t0, truth)
    print(text)
    print(f"wrote {out}/trace (checkpoint store), {out}/trace.nc (ArviZ), {out}/summary.txt "
          f"and {out}/figures/")
    return 0


def _cmd_demo(args) -> int:
    from .data import articulated_arm
    from .models import StickFigureModel

    data, truth = articulated_arm(seed=args.seed)
    if args.fast:
        args.draws, args.tune, args.chains = 30, 10, 2
    print(f"bnptree demo: the articulated arm (I = {data.n_markers}, F = {data.n_frames}), "
          f"{args.chains} chains x ({args.tune} + {args.draws}) sweeps of the default kernel")
    return _run(StickFigureModel(), data, args, args.out, truth)


def _cmd_fit(args) -> int:
    from .data import load, occlude
    from .models import StickFigureModel

    options = {}
    for item in args.option or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise UserError(f"--option expects KEY=VALUE, got {item!r}")
        options[key] = _parse_value(value)
    try:
        data = load(args.data, format=args.format, **options)
    except TypeError as exc:
        raise UserError(f"bad reader option: {exc}") from None
    if args.occlude is not None:
        data = occlude(data, width=args.occlude)
    print(f"bnptree fit: {args.data} ({data!r}), {args.chains} chains x "
          f"({args.tune} + {args.draws}) sweeps, missing data: {args.missing}")
    return _run(StickFigureModel(missing=args.missing), data, args, args.out)


def _parse_value(text: str):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text.lower(), text)


def _open_trace(path: str):
    import os

    from .trace import load_trace

    if not os.path.exists(path):
        raise FileNotFoundError(f"no such trace: {path}")
    store = os.path.join(path, "trace")
    if not os.path.exists(os.path.join(path, "run.pkl")) and os.path.exists(store):
        path = store  # the output directory of demo or fit
    if not os.path.exists(os.path.join(path, "run.pkl")):
        raise UserError(f"{path} is not a bnptree trace store (no run.pkl); pass the --out "
                        "directory of 'bnptree fit' or 'bnptree demo', or its trace/ folder")
    return load_trace(path)


def _cmd_bench(args) -> int:
    from .bench import main as bench

    bench(quick=args.quick)
    return 0


def _cmd_summary(args) -> int:
    print(summary_text(_open_trace(args.trace)), end="")
    return 0


def _cmd_plot(args) -> int:
    import os

    trace = _open_trace(args.trace)
    out = args.out or os.path.join(args.trace, "figures")
    for path in _write_figures(trace, out, args.kind):
        print(f"wrote {path}")
    return 0


def _print_histogram(name: str, values: np.ndarray, out) -> None:
    vals, counts = np.unique(values, return_counts=True)
    width = 40
    top = counts.max()
    for v, c in zip(vals, counts, strict=True):
        bar = "#" * max(1, int(round(width * c / top)))
        print(f"  {name} = {v:3d}: {c / values.size:7.4f} {bar}", file=out)


def _add_run_options(p, out: str, draws: int) -> None:
    """The sampling options that demo and fit share."""
    p.add_argument("--out", default=out, help="output directory")
    p.add_argument("--draws", type=_positive_int, default=draws, help="kept draws per chain")
    p.add_argument("--tune", type=int, default=300, help="warm-up draws per chain")
    p.add_argument("--chains", type=_positive_int, default=4, help="number of chains")
    p.add_argument("--seed", type=int, default=0, help="random seed")
    p.add_argument("--no-progress", dest="progress", action="store_false",
                   help="do not show progress bars")


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (no usage block) and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="bnptree",
        description="Stick-figure models learned from motion data with a nonparametric "
        "Bayesian prior over trees.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    p = sub.add_parser(
        "prior",
        help="draw trees from the prior and summarise them",
        description="Draw trees from the tree prior (paper section 2.2) and print the "
        "distribution of the number of nodes and of the tree depth.",
    )
    p.add_argument("--markers", "-I", type=_positive_int, default=32, help="number of data I")
    p.add_argument("--growth", "-l", type=_positive_float, default=1.0, help="lambda")
    p.add_argument("--draws", "-n", type=_positive_int, default=10000, help="number of trees")
    p.add_argument("--seed", type=int, default=0, help="random seed")
    p.add_argument("--no-progress", dest="progress", action="store_false",
                   help="do not show a progress bar")
    p.set_defaults(func=_cmd_prior)

    d = sub.add_parser(
        "demo",
        help="fit the built-in articulated arm and write its trace, summary and figures",
        description="Fit the paper's articulated arm (I = 32, F = 33) with the default kernel "
        "and write the trace (checkpoint store and ArviZ netCDF), a text summary and figures.",
    )
    _add_run_options(d, out="bnptree-demo", draws=200)
    d.add_argument("--fast", action="store_true", help="a few draws only (a smoke test)")
    d.set_defaults(func=_cmd_demo)

    f = sub.add_parser(
        "fit",
        help="fit a stick figure to a recording (any supported format)",
        description="Fit a stick-figure model to DATA with the default kernel and write the "
        "trace, a text summary and figures to --out. Formats: bvh, c3d (optional extra), "
        "hopkins (.mat), csv, npz.",
    )
    f.add_argument("data", help="the recording to fit")
    f.add_argument("--format", default=None, help="reader (default: from the extension)")
    f.add_argument("--option", action="append", metavar="KEY=VALUE",
                   help="an option for the reader, e.g. --option scale=auto (repeatable)")
    _add_run_options(f, out="bnptree-fit", draws=300)
    f.add_argument("--missing", choices=("marginalize", "impute"), default="marginalize",
                   help="how unobserved markers are handled (MODEL.md section 3)")
    f.add_argument("--occlude", type=_positive_float, default=None, metavar="WIDTH",
                   help="hide the markers behind the paper's moving bar, WIDTH a fraction "
                   "of the data's horizontal extent")
    f.set_defaults(func=_cmd_fit)

    s = sub.add_parser(
        "summary",
        help="summarise a trace: sticks, MAP tree, acceptance, R-hat and ESS",
        description="Print the posterior of the number of sticks, the maximum a posteriori "
        "tree with marker counts and stick lengths, acceptance rates, and R-hat and ESS "
        "from ArviZ.",
    )
    s.add_argument("trace", help="the --out directory of fit/demo, or its trace/ folder")
    s.set_defaults(func=_cmd_summary)

    pl = sub.add_parser(
        "plot",
        help="draw the figures of a trace",
        description="Draw the figures of a trace as PNG files.",
    )
    pl.add_argument("trace", help="the --out directory of fit/demo, or its trace/ folder")
    pl.add_argument("--kind", choices=PLOT_KINDS, default="all", help="which figures")
    pl.add_argument("--out", default=None, help="directory for the files "
                    "(default: TRACE/figures)")
    pl.set_defaults(func=_cmd_plot)

    b = sub.add_parser(
        "bench",
        help="time the moves and sweeps (one table)",
        description="Time every move of the default kernel and full sweeps on the arm, at "
        "giraffe size and over a scaling series; time to the arm's true structure; ESS per "
        "second; peak memory. Under 10 minutes on a 2-core machine; --quick under a minute.",
    )
    b.add_argument("--quick", action="store_true", help="a small version of every section")
    b.set_defaults(func=_cmd_bench)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (UserError, ValueError, FileNotFoundError) as exc:
        print(f"bnptree {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"bnptree {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
