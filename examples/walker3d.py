"""The CMU walk in 3-D beside its side view: how often each limb has a stick of its own,
how often a stick holds two limbs, and how often the upper-arm markers (LUPA/RUPA,
LELB/RELB) are off the torso's stick; the 3-D figures and the MAP skeleton as BVH.

    python examples/walker3d.py [--fast] [--b-sx B] [--paper] [--init single|rigid]
                                [--seed S] [--tune N] [--draws N] [--no-hold] [--out DIR]

Reads ../shared/data/walks/cmu_07_01.c3d ($BNPTREE_SHARED replaces ../shared); 4 chains x
(150 + 150) sweeps (``--tune``, ``--draws``) for each model from its default start (rigid
groups of markers in 3-D, one stick in the side view; ``--init single|rigid`` sets both),
seed 1 (``--seed``).
``--b-sx`` sets the noise prior's rate for both models (the paper's 1 by default). The
models learn their scales and anchor (docs/model.md section 8); ``--paper`` fixes them as
the paper does, in 3-D and in the side view. ``--no-hold`` runs the default kernel from the
first sweep (the scales learned from the start) instead of holding the scales for the first
half of the warm-up (docs/sampling.md).
"""

import os
import sys

import numpy as np

import bnptree
from bnptree.data import load
from bnptree.diagnostics import BODY_PARTS, LIMBS, body_parts, label_scores

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.environ.get("BNPTREE_SHARED", os.path.join(HERE, "..", "..", "shared"))
WALK = os.path.join(SHARED, "data", "walks", "cmu_07_01.c3d")
UPPER_ARM = ("LUPA", "RUPA", "LELB", "RELB")


def off_torso(trace, parts, names) -> dict:
    """Per upper-arm marker, the fraction of draws in which it is not on the stick that
    holds most of the torso's markers."""
    torso = parts == BODY_PARTS.index("torso") + 1
    rows = [names.index(n) for n in UPPER_ARM if n in names]
    off = np.zeros(len(rows))
    n = 0
    for c in range(trace.n_chains):
        for s in trace.states(c):
            stick = np.bincount(s.indicators[torso]).argmax()
            off += s.indicators[rows] != stick
            n += 1
    return {names[r]: v / n for r, v in zip(rows, off, strict=True)}


def main(fast: bool = False, out: str = "walker3d-figures", b_sx: float = 1.0,
         paper: bool = False, init: str | None = None, seed: int = 1, tune: int | None = None,
         draws: int | None = None, hold: bool = True) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from bnptree import plot

    chains = 2 if fast else 4
    tune = (2 if fast else 150) if tune is None else tune
    draws = (3 if fast else 150) if draws is None else draws
    os.makedirs(out, exist_ok=True)
    for view, cls in (("3d", bnptree.StickFigure3DModel), ("side", bnptree.StickFigureModel)):
        model = cls.paper(b_sx=b_sx) if paper else cls(b_sx=b_sx)
        data = load(WALK, n_frames=8 if fast else 35, view=view)
        parts = body_parts(data.names)
        kernel = None if hold else model.default_kernel()
        trace = bnptree.sample(model, data, kernel, draws=draws, tune=tune, chains=chains,
                               seed=seed, init=init, progress=not fast)
        K = np.asarray(trace.posterior["n_sticks"])
        scores = label_scores(trace, parts, BODY_PARTS, exclusive=LIMBS)
        print(f"{view}: {data!r}, {chains} chains x ({tune} + {draws}) sweeps, b_sx = {b_sx:g}"
              + (", the paper's fixed scales" if paper else ", learned scales and anchor")
              + f"; sticks {K.min()}-{K.max()} (mean {K.mean():.1f})")
        for limb in LIMBS:
            print(f"  {limb}: a stick of its own in {scores.own_stick[limb]:.0%} of draws, "
                  f"a stick shared with another limb in {scores.shared[limb]:.0%}")
        print("  " + scores.chain_summary(trace.sample_stats["lp"]).replace("\n", "\n  "))
        off = off_torso(trace, parts, list(data.names))
        print("  upper-arm markers off the torso's stick: "
              + ", ".join(f"{n} {v:.0%}" for n, v in off.items()))
        if view == "3d":
            best = trace.map_state()
            plot.plot_stick_figure(best, data).savefig(os.path.join(out, "walk3d_map.png"),
                                                       dpi=80)
            path = bnptree.export_bvh(trace, os.path.join(out, "walk3d.bvh"))
            print(f"  wrote {out}/walk3d_map.png and {path}")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(fast="--fast" in args,
         out=args[args.index("--out") + 1] if "--out" in args else "walker3d-figures",
         b_sx=float(args[args.index("--b-sx") + 1]) if "--b-sx" in args else 1.0,
         paper="--paper" in args,
         init=args[args.index("--init") + 1] if "--init" in args else None,
         seed=int(args[args.index("--seed") + 1]) if "--seed" in args else 1,
         tune=int(args[args.index("--tune") + 1]) if "--tune" in args else None,
         draws=int(args[args.index("--draws") + 1]) if "--draws" in args else None,
         hold="--no-hold" not in args)
