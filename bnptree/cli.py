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
