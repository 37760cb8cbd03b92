"""The subcommands: each takes the parsed arguments and returns an exit status."""

from __future__ import annotations

import os
import shutil
import sys

import numpy as np

from .outputs import (
    UserError,
    open_occlusion,
    open_trace,
    save_occlusion,
    write_figures,
    write_outputs,
)
from .summary import summary_text


def cmd_prior(args) -> int:
    from ..core.prior import TreePrior
    from ..core.tree import tree_depth
    from ..sampling.progress import progress_bar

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


def _run(model, data, args, out: str, truth=None, occluded=None) -> int:
    """Sample with the default kernel into ``out`` (checkpointed) and write the outputs
    (``sample`` picks the kernel, so a model's staged warm-up applies as in the API);
    ``occluded``: ``(data before the bar, width)`` when the bar hid markers."""
    import time

    from ..sampling import sample

    if os.path.exists(os.path.join(out, "trace", "run.pkl")):
        raise UserError(f"{out} already holds a run; choose another --out")
    model.init_state(data, np.random.default_rng(0))  # model and data fit together
    created = not os.path.exists(out)
    os.makedirs(out, exist_ok=True)
    if occluded is not None:
        save_occlusion(out, *occluded)
    t0 = time.perf_counter()
    try:
        trace = sample(model, data, draws=args.draws,
                       tune=args.tune, chains=args.chains, seed=args.seed, init=args.init,
                       progress=args.progress, checkpoint=os.path.join(out, "trace"))
    except KeyboardInterrupt:
        print(f"the draws made so far are in {out}/trace; continue the run with "
              f"bnptree.resume({os.path.join(out, 'trace')!r}, draws={args.draws})",
              file=sys.stderr)
        raise
    except Exception:
        if created:  # no half-made output folder
            shutil.rmtree(out, ignore_errors=True)
        raise
    text = write_outputs(trace, data, out, time.perf_counter() - t0, truth, occluded)
    print(text)
    print(f"wrote {out}/trace (checkpoint store), {out}/trace.nc (ArviZ), {out}/summary.txt "
          f"and {out}/figures/")
    return 0


def cmd_demo(args) -> int:
    from ..data import articulated_arm
    from ..models import StickFigureModel

    data, truth = articulated_arm(seed=args.seed)
    if args.fast:
        args.draws, args.tune, args.chains = 30, 10, 2
    print(f"bnptree demo: the articulated arm (I = {data.n_markers}, F = {data.n_frames}), "
          f"{args.chains} chains x ({args.tune} + {args.draws}) sweeps of the default kernel")
    return _run(StickFigureModel.paper(), data, args, args.out, truth)


def cmd_fit(args) -> int:
    from ..data import format_of, load, occlude
    from ..models import make_model

    options = {}
    for item in args.option or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise UserError(f"--option expects KEY=VALUE, got {item!r}")
        options[key] = _parse_value(value)
    model = make_model(args.model, missing=args.missing)
    if getattr(model, "n_dims", 2) == 3 and "view" not in options:
        if "view" in format_of(args.data, args.format).options():
            options["view"] = "3d"  # a 3-D model reads the recording in 3-D
    data = load(args.data, format=args.format, **options)
    occluded = None
    if args.occlude is not None:
        occluded, data = (data, args.occlude), occlude(data, width=args.occlude)
    print(f"bnptree fit: {args.data} ({data!r}), {args.chains} chains x "
          f"({args.tune} + {args.draws}) sweeps, missing data: {args.missing}")
    return _run(model, data, args, args.out, occluded=occluded)


def _parse_value(text: str):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text.lower(), text)


def cmd_bench(args) -> int:
    from ..bench import main as bench

    bench(quick=args.quick)
    return 0


def cmd_summary(args) -> int:
    trace = open_trace(args.trace)
    text = summary_text(trace)
    if args.labels is not None:
        text += "\n" + labels_text(trace, args.labels)
    print(text, end="")
    return 0


def labels_text(trace, source: str) -> str:
    """The scores of a trace against groups of markers, pooled and per chain: ``source`` is
    a file of ``name,group`` lines, or ``auto`` (body parts from standard marker names,
    else the data's labels)."""
    from ..diagnostics import BODY_PARTS, LIMBS, body_parts, label_scores, read_groups

    data = trace.data
    if source == "auto":
        parts = body_parts(data.names) if data.names is not None else None
        if parts is not None and parts.any():
            labels, groups, exclusive = parts, BODY_PARTS, LIMBS
        elif data.labels is not None:
            labels, groups, exclusive = data.labels, None, None
        else:
            raise UserError("--labels auto: the markers have no standard names and the data "
                            "no labels; give a file of name,group lines")
    else:
        if data.names is None:
            raise UserError("--labels FILE needs marker names in the data")
        labels, groups = read_groups(source, data.names)
        exclusive = None
    scores = label_scores(trace, labels, groups, exclusive)
    return ("scores against the groups (all chains, after warm-up):\n" + scores.summary()
            + "\nper chain, each group's own stick / a stick shared with another:\n"
            + scores.chain_summary(trace.sample_stats["lp"]) + "\n")


def cmd_export(args) -> int:
    from ..sampling import export_bvh

    trace = open_trace(args.trace)
    try:
        path = export_bvh(trace, args.bvh, chain=args.chain, draw=args.draw, units=args.units)
    except ValueError as err:
        raise UserError(str(err)) from None
    print(f"wrote {path}")
    return 0


def cmd_plot(args) -> int:

    trace = open_trace(args.trace)
    out = args.out or os.path.join(args.trace, "figures")
    for path in write_figures(trace, out, args.kind, open_occlusion(args.trace, trace.data)):
        print(f"wrote {path}")
    return 0


def _print_histogram(name: str, values: np.ndarray, out) -> None:
    vals, counts = np.unique(values, return_counts=True)
    width = 40
    top = counts.max()
    for v, c in zip(vals, counts, strict=True):
        bar = "#" * max(1, int(round(width * c / top)))
        print(f"  {name} = {v:3d}: {c / values.size:7.4f} {bar}", file=out)
