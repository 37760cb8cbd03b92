"""Fit the Hopkins 155 'arm' sequence (feature tracks from real video) and score the
segmentation against the benchmark's motion groups.

    python examples/hopkins_arm.py [--fast]

Reads ../shared/data/hopkins155/arm_truth.mat (or $BNPTREE_SHARED/data/...).
"""

import os
import sys

import numpy as np

import bnptree
from bnptree.data import load_hopkins
from bnptree.diagnostics import adjusted_rand_index, purity

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.environ.get("BNPTREE_SHARED", os.path.join(HERE, "..", "..", "shared"))
ARM = os.path.join(SHARED, "data", "hopkins155", "arm_truth.mat")


def main(fast: bool = False) -> None:
    data = load_hopkins(ARM)
    print(f"Hopkins arm: {data!r}, groups {np.bincount(data.labels)[1:]}")
    model = bnptree.StickFigureModel()
    draws, tune, chains = (4, 2, 1) if fast else (200, 300, 4)
    trace = bnptree.sample(model, data, draws=draws, tune=tune, chains=chains, seed=0,
                           progress=not fast)
    best = trace.map_state()
    pur = [purity(trace.state(c, d).indicators, data.labels)
           for c in range(trace.n_chains) for d in range(trace.n_draws)]
    print(f"MAP: {best.n_nodes} sticks, purity {purity(best.indicators, data.labels):.3f}, "
          f"adjusted Rand index {adjusted_rand_index(data.labels, best.indicators):.3f}")
    print(f"posterior mean purity {np.mean(pur):.3f}")
    K = np.asarray(trace.posterior["n_sticks"]).ravel()
    for k, n in zip(*np.unique(K, return_counts=True), strict=True):
        print(f"P(K = {k}) = {n / K.size:.3f}")


if __name__ == "__main__":
    main(fast="--fast" in sys.argv)
