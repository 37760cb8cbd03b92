"""A real person walking (the paper's walking man, section 4): optical markers from the CMU
database, seen from the side, and how often the posterior gives each limb a stick of its
own; then the paper's Figs. 7 and 11 for the walker.

    python examples/walker.py [--fast] [--trc] [--paper] [--init single|rigid] [--out DIR]

Reads ../shared/data/walks/cmu_07_01.c3d (41 markers), or with --trc OpenSim's example
walk opensim_markers_walk.trc ($BNPTREE_SHARED replaces ../shared). Body parts come from
the standard marker names (bnptree.diagnostics.body_parts); the shoulder markers count
with the torso. The default model learns its scales and anchor (docs/model.md section 8);
``--paper`` fits the paper's model, with its fixed scales, to the walk as the reader
rescales it. ``--init rigid`` starts each
chain from sticks on groups of markers that keep their distances (docs/sampling.md) instead
of one stick.
"""

import os
import sys

import numpy as np

import bnptree
from bnptree.cli import summary_text
from bnptree.data import bar_edges, load, occlude
from bnptree.diagnostics import BODY_PARTS, LIMBS, body_parts, label_scores

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.environ.get("BNPTREE_SHARED", os.path.join(HERE, "..", "..", "shared"))
WALKS = os.path.join(SHARED, "data", "walks")
WIDTH = 0.05  # the bar: a twentieth of the walkway's extent (the walker travels across it)


def limb_criteria(scores) -> dict:
    """Per limb: (fraction of draws with a stick of its own, fraction in which one of its
    sticks also holds another limb's markers)."""
    return {limb: (scores.own_stick[limb], scores.shared[limb]) for limb in LIMBS}


def main(fast: bool = False, trc: bool = False, out: str = "walker-figures",
         paper: bool = False, init: str = "single") -> None:
    import matplotlib

    matplotlib.use("Agg")
    from bnptree.plot import plot_imputed, plot_posterior_samples, plot_predictive_density

    path = os.path.join(WALKS, "opensim_markers_walk.trc" if trc else "cmu_07_01.c3d")
    data = load(path, n_frames=8 if fast else 35)
    parts = body_parts(data.names)
    print(f"walker: {os.path.basename(path)}, {data!r}")
    model = bnptree.StickFigureModel.paper() if paper else bnptree.StickFigureModel()
    draws, tune, chains = (4, 2, 2) if fast else (200, 300, 4)
    trace = bnptree.sample(model, data, draws=draws, tune=tune, chains=chains, seed=1,
                           init=init, progress=not fast)
    print(summary_text(trace))
    lp = np.asarray(trace.sample_stats["lp"])
    scores = label_scores(trace, parts, BODY_PARTS, exclusive=LIMBS)
    print(scores.summary())
    for limb, (own, shared) in limb_criteria(scores).items():
        print(f"{limb}: a stick of its own in {own:.0%} of draws, a stick shared with "
              f"another limb in {shared:.0%}")
    print(scores.chain_summary(lp))
    os.makedirs(out, exist_ok=True)
    plot_posterior_samples(trace, n=3).savefig(os.path.join(out, "fig7_samples.png"), dpi=90)
    plot_predictive_density(trace, n_draws=10 if fast else 50).savefig(
        os.path.join(out, "fig7_density.png"), dpi=90)
    # Fig. 11: a bar passes over the walker; the hidden markers are imputed
    hidden = occlude(data, width=WIDTH)
    imputing = bnptree.StickFigureModel.paper if paper else bnptree.StickFigureModel
    occluded = bnptree.sample(imputing(missing="impute"), hidden,
                              draws=draws, tune=tune, chains=chains, seed=2,
                              progress=not fast)
    gone = ~hidden.mask
    pred = np.asarray(occluded.posterior["missing_predictive"])
    mean = pred.reshape((-1,) + pred.shape[2:]).mean(axis=0)
    err = np.linalg.norm(mean[gone] - data.positions[gone], axis=-1)
    print(f"occluded walker: {gone.sum()} hidden marker positions, imputed with RMSE "
          f"{np.sqrt(np.mean(err ** 2)) * data.scale:.1f} {data.units or 'units'}")
    plot_imputed(occluded, data, bar=bar_edges(data, width=WIDTH)).savefig(
        os.path.join(out, "fig11_occluded.png"), dpi=90)
    print(f"wrote {out}/fig7_samples.png, fig7_density.png and fig11_occluded.png")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(fast="--fast" in args, trc="--trc" in args,
         out=args[args.index("--out") + 1] if "--out" in args else "walker-figures",
         paper="--paper" in args,
         init=args[args.index("--init") + 1] if "--init" in args else "single")
