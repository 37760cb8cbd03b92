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
    for n, r in trace.acceptance_rates().items():
        if np.isfinite(r) and not n.endswith("merge_invalid"):
            lines.append(f"  {n:24s} {r:6.3f}")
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
            lines.append(f"  {v:10s} R-hat {float(rhat[v]):6.3f}   ESS {float(ess[v]):8.1f}")
    return "\n".join(lines) + "\n"


def _cmd_demo(args) -> int:
    import os
    import time

    import matplotlib

    matplotlib.use("Agg")
    from . import plot
    from .data import articulated_arm
    from .kernel import default_kernel
    from .models import StickFigureModel
    from .sampling import sample

    out = args.out
    if os.path.exists(os.path.join(out, "trace", "run.pkl")):
        raise UserError(f"{out} already holds a demo run; choose another --out")
    os.makedirs(os.path.join(out, "figures"), exist_ok=True)
    data, truth = articulated_arm(seed=args.seed)
    model = StickFigureModel()
    draws, tune, chains = (30, 10, 2) if args.fast else (args.draws, args.tune, args.chains)
    print(f"bnptree demo: the articulated arm (I = {data.n_markers}, F = {data.n_frames}), "
          f"{chains} chains x ({tune} + {draws}) sweeps of the default kernel")
    t0 = time.perf_counter()
    trace = sample(model, data, kernel=default_kernel(model), draws=draws, tune=tune,
                   chains=chains, seed=args.seed, progress=args.progress,
                   checkpoint=os.path.join(out, "trace"))
    elapsed = time.perf_counter() - t0
    trace.to_netcdf(os.path.join(out, "trace.nc"))
    text = summary_text(trace) + f"\nsampling took {elapsed:.1f} s\n"
    with open(os.path.join(out, "summary.txt"), "w") as fh:
        fh.write(text)
    best = trace.map_state()
    frames = np.linspace(0, data.n_frames - 1, 4).astype(int)
    plot.plot_stick_figure(best, data, frames, title="maximum a posteriori stick figure"
                           ).savefig(os.path.join(out, "figures", "map_stick_figure.png"),
                                     dpi=110)
    plot.plot_stick_figure(truth, data, frames, title="true arm").savefig(
        os.path.join(out, "figures", "truth.png"), dpi=110)
    plot.plot_diagnostics(trace).savefig(os.path.join(out, "figures", "diagnostics.png"),
                                         dpi=110)
    print(text)
    print(f"wrote {out}/trace (checkpoint store), {out}/trace.nc (ArviZ), {out}/summary.txt "
          f"and {out}/figures/")
    return 0


def _print_histogram(name: str, values: np.ndarray, out) -> None:
    vals, counts = np.unique(values, return_counts=True)
    width = 40
    top = counts.max()
    for v, c in zip(vals, counts, strict=True):
        bar = "#" * max(1, int(round(width * c / top)))
        print(f"  {name} = {v:3d}: {c / values.size:7.4f} {bar}", file=out)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bnptree",
        description="Stick-figure models learned from motion data with a nonparametric "
        "Bayesian prior over trees.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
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
    d.add_argument("--out", default="bnptree-demo", help="output directory")
    d.add_argument("--draws", type=_positive_int, default=300, help="kept draws per chain")
    d.add_argument("--tune", type=int, default=200, help="warm-up draws per chain")
    d.add_argument("--chains", type=_positive_int, default=4, help="number of chains")
    d.add_argument("--seed", type=int, default=0, help="random seed")
    d.add_argument("--fast", action="store_true", help="a few draws only (a smoke test)")
    d.add_argument("--no-progress", dest="progress", action="store_false",
                   help="do not show progress bars")
    d.set_defaults(func=_cmd_demo)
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
