"""The argument parser of the ``bnptree`` command."""

from __future__ import annotations

import argparse
import math

from ..data.registry import formats
from ..models.registry import MARKER_MODELS
from . import commands
from .outputs import PLOT_KINDS

__all__ = ["build_parser"]


def _int_at_least(minimum: int, what: str):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return v

    parse.__name__ = what  # argparse names the type in its messages
    return parse


_positive_int = _int_at_least(1, "a positive integer")
_non_negative_int = _int_at_least(0, "a non-negative integer")


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def _add_run_options(p, out: str, draws: int) -> None:
    """The sampling options that demo and fit share."""
    p.add_argument("--out", default=out, help="output directory")
    p.add_argument("--draws", type=_positive_int, default=draws, help="kept draws per chain")
    p.add_argument("--tune", type=_non_negative_int, default=300, help="warm-up draws per chain")
    p.add_argument("--chains", type=_positive_int, default=4, help="number of chains")
    p.add_argument("--seed", type=_non_negative_int, default=0, help="random seed")
    p.add_argument("--init", choices=("single", "rigid", "prior"), default=None,
                   help="how chains start: one stick; sticks on groups of markers that keep "
                        "their distances (a different number per chain); a prior draw "
                        "(default: the model's, one stick in 2-D and rigid groups in 3-D)")
    p.add_argument("--no-progress", dest="progress", action="store_false",
                   help="do not show progress bars")


class _DefaultsFormatter(argparse.HelpFormatter):
    """Help that ends each option with its default, where it has a meaningful one."""

    def _get_help_string(self, action):
        text = action.help or ""
        flag = isinstance(action, argparse._StoreTrueAction | argparse._StoreFalseAction)
        if (action.default in (None, argparse.SUPPRESS) or flag or "default" in text
                or not action.option_strings):
            return text
        return text + " (default: %(default)s)"


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (no usage block) and exit status 2, and
    whose help shows every option's default."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _DefaultsFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="bnptree",
        description="Stick-figure models learned from motion data with a nonparametric "
        "Bayesian prior over trees.",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"bnptree {__version__}")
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
    p.add_argument("--seed", type=_non_negative_int, default=0, help="random seed")
    p.add_argument("--no-progress", dest="progress", action="store_false",
                   help="do not show a progress bar")
    p.set_defaults(func=commands.cmd_prior)

    d = sub.add_parser(
        "demo",
        help="fit the built-in articulated arm and write its trace, summary and figures",
        description="Fit the paper's articulated arm (I = 32, F = 33) with the default kernel "
        "and write the trace (checkpoint store and ArviZ netCDF), a text summary and figures.",
    )
    _add_run_options(d, out="bnptree-demo", draws=200)
    d.add_argument("--fast", action="store_true", help="a few draws only (a smoke test)")
    d.set_defaults(func=commands.cmd_demo)

    listing = "; ".join(f"{n} ({', '.join(f.extensions)}): {f.summary}"
                        for n, f in formats().items())
    f = sub.add_parser(
        "fit",
        help="fit a stick figure to a recording (any supported format)",
        description="Fit a stick-figure model to DATA with the default kernel and write the "
        f"trace, a text summary and figures to --out. Formats: {listing}.",
    )
    f.add_argument("data", help="the recording to fit")
    f.add_argument("--format", default=None, choices=list(formats()),
                   help="reader (default: from the extension)")
    f.add_argument("--option", action="append", metavar="KEY=VALUE",
                   help="an option for the reader, e.g. --option normalize=false (repeatable; "
                   "each format's options are its reader's keyword arguments, docs/data.md)")
    _add_run_options(f, out="bnptree-fit", draws=300)
    f.add_argument("--model", choices=list(MARKER_MODELS), default="stick2d",
                   help="the model to fit: stick2d, with learned scales and anchor, for "
                   "positions in any units (docs/model.md section 8); stick2d-paper, the "
                   "paper's fixed scales, for data rescaled to its units (the readers' "
                   "default scale=auto); stick3d, the model in 3-D (readers with a view "
                   "option then read in 3-D; docs/model.md section 10); stick3d-paper")
    f.add_argument("--missing", choices=("marginalize", "impute"), default="marginalize",
                   help="how unobserved markers are handled (docs/model.md section 3)")
    f.add_argument("--occlude", type=_positive_float, default=None, metavar="WIDTH",
                   help="hide the markers behind the paper's moving bar, WIDTH a fraction "
                   "of the data's horizontal extent")
    f.set_defaults(func=commands.cmd_fit)

    s = sub.add_parser(
        "summary",
        help="summarise a trace: sticks, MAP tree, acceptance, R-hat and ESS",
        description="Print the posterior of the number of sticks, the maximum a posteriori "
        "tree with marker counts and stick lengths, acceptance rates, and R-hat and ESS "
        "from ArviZ.",
    )
    s.add_argument("trace", help="the --out directory of fit/demo, or its trace/ folder")
    s.add_argument("--labels", metavar="FILE|auto", default=None,
                   help="also score the draws against groups of markers: a file of "
                   "name,group lines, or 'auto' (body parts from standard marker names, "
                   "else the data's labels)")
    s.set_defaults(func=commands.cmd_summary)

    pl = sub.add_parser(
        "plot",
        help="draw the figures of a trace",
        description="Draw the figures of a trace as PNG files.",
    )
    pl.add_argument("trace", help="the --out directory of fit/demo, or its trace/ folder")
    pl.add_argument("--kind", choices=PLOT_KINDS, default="all", help="which figures")
    pl.add_argument("--out", default=None, help="directory for the files "
                    "(default: TRACE/figures)")
    pl.set_defaults(func=commands.cmd_plot)

    e = sub.add_parser(
        "export",
        help="write the fitted stick figure as a BVH file",
        description="Write the maximum a posteriori draw of a trace (or --chain/--draw) as a "
        "BVH file that animation tools open: one joint per stick, nested as the tree, with "
        "offsets from the stick lengths and per-frame rotation (and position) channels "
        "that reproduce every joint exactly.",
    )
    e.add_argument("trace", help="the --out directory of fit/demo, or its trace/ folder")
    e.add_argument("bvh", help="the BVH file to write")
    e.add_argument("--units", choices=("data", "model"), default="data",
                   help="positions and lengths in the data's own units or the model's")
    e.add_argument("--chain", type=_non_negative_int, default=None, help="chain of the draw")
    e.add_argument("--draw", type=_non_negative_int, default=None,
                   help="draw (after warm-up) to export instead of the MAP draw")
    e.set_defaults(func=commands.cmd_export)

    b = sub.add_parser(
        "bench",
        help="time the moves and sweeps (one table)",
        description="Time every move of the default kernel and full sweeps on the arm, at "
        "giraffe size and over a scaling series; time to the arm's true structure; ESS per "
        "second; peak memory. Under 10 minutes on a 2-core machine; --quick under a minute.",
    )
    b.add_argument("--quick", action="store_true", help="a small version of every section")
    b.set_defaults(func=commands.cmd_bench)
    return parser
