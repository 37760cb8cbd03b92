"""Fit the articulated arm (the demo's data) with the default kernel from one stick: the
posterior over the number of sticks, how often each chain is on the true tree, and the MAP
tree (highest log joint among the draws with the most frequent number of sticks).

    python examples/arm.py [--fast] [--learn scales|anchor|both] [--seed S]

``--learn`` learns the scales, the anchor or both under the default's vague priors
(docs/model.md section 8) instead of the paper's fixed ones, with the paper's other
hyperparameters (the default model also widens the length prior: examples/hyperparameters.py);
``--seed`` seeds the chains.
"""

import argparse

import numpy as np

import bnptree
from bnptree.core.tree import canonical_form
from bnptree.data import articulated_arm
from bnptree.diagnostics import adjusted_rand_index
from bnptree.models.stick2d.hyper import VAGUE_ANCHOR_SD, VAGUE_SCALE_PRIOR

LEARN = {"none": {}, "scales": {"scale_prior": VAGUE_SCALE_PRIOR},
         "anchor": {"anchor_sd": VAGUE_ANCHOR_SD},
         "both": {"scale_prior": VAGUE_SCALE_PRIOR, "anchor_sd": VAGUE_ANCHOR_SD}}


def main(fast: bool = False, learn: str = "none", seed: int = 0) -> None:
    data, truth = articulated_arm(seed=0)
    model = bnptree.StickFigureModel.paper(**LEARN[learn])
    draws, tune, chains = (10, 5, 2) if fast else (200, 300, 4)
    trace = bnptree.sample(model, data, draws=draws, tune=tune, chains=chains, seed=seed,
                           progress=not fast)
    K = trace.posterior["n_sticks"]
    for k, n in zip(*np.unique(K, return_counts=True), strict=True):
        print(f"P(K = {k}) = {n / K.size:.3f}")
    true = canonical_form(truth.parents, truth.indicators)
    on_true = [np.mean([canonical_form(s.parents, s.indicators) == true
                        for s in trace.states(c)]) for c in range(trace.n_chains)]
    print("draws on the true tree, per chain:", " ".join(f"{v:.2f}" for v in on_true))
    best = trace.map_state()
    print("MAP parents:", best.parents, "on the true tree:",
          canonical_form(best.parents, best.indicators) == true, "ARI vs truth:",
          round(adjusted_rand_index(truth.indicators, best.indicators), 3))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="a few draws only")
    parser.add_argument("--learn", choices=sorted(LEARN), default="none",
                        help="learn the scales, the anchor or both")
    parser.add_argument("--seed", type=int, default=0, help="the chains' seed")
    a = parser.parse_args()
    main(fast=a.fast, learn=a.learn, seed=a.seed)
