"""Hierarchical clustering of points with the Gaussian diffusion tree on the same prior.

    python examples/tree_clustering.py [--fast]
"""

import sys

import numpy as np

import bnptree
from bnptree.diagnostics import adjusted_rand_index
from bnptree.models import GaussianTreeModel, PointData


def main(fast: bool = False) -> None:
    rng = np.random.default_rng(0)
    centres = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 3.0]])
    labels = np.repeat([0, 1, 2], 15)
    points = PointData(centres[labels] + 0.3 * rng.standard_normal((45, 2)), labels=labels)
    model = GaussianTreeModel()
    trace = bnptree.sample(model, points, draws=10 if fast else 300, tune=5 if fast else 100,
                           chains=2, seed=2, progress=not fast)
    best = trace.map_state()
    print("clusters:", best.n_nodes, "parents:", best.parents)
    print("adjusted Rand index:", round(adjusted_rand_index(labels, best.indicators), 3))


if __name__ == "__main__":
    main(fast="--fast" in sys.argv)
