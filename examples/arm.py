"""Fit the articulated arm with the default kernel and print the posterior over sticks.

    python examples/arm.py [--fast]
"""

import sys

import numpy as np

import bnptree
from bnptree.data import articulated_arm
from bnptree.diagnostics import adjusted_rand_index


def main(fast: bool = False) -> None:
    data, truth = articulated_arm(seed=0)
    model = bnptree.StickFigureModel()
    draws, tune = (10, 5) if fast else (300, 200)
    trace = bnptree.sample(model, data, draws=draws, tune=tune, chains=2, seed=1,
                           progress=not fast)
    K = trace.posterior["n_sticks"]
    for k, n in zip(*np.unique(K, return_counts=True), strict=True):
        print(f"P(K = {k}) = {n / K.size:.3f}")
    best = trace.map_state()
    print("MAP parents:", best.parents, "ARI vs truth:",
          round(adjusted_rand_index(truth.indicators, best.indicators), 3))


if __name__ == "__main__":
    main(fast="--fast" in sys.argv)
