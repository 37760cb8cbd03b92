"""Hierarchical clustering of points with the Gaussian diffusion tree on the same prior:
two groups of points, each with two subgroups, and a few points at each group's centre.
The tree prior learns the number of clusters and how they nest.

    python examples/tree_clustering.py [--fast]
"""

import sys

import numpy as np

import bnptree
from bnptree.core.tree import children
from bnptree.diagnostics import adjusted_rand_index
from bnptree.models import GaussianTreeModel, PointData

# group centres, then each group's two subgroups around it (labels 1-6)
CENTRES = np.array([[-1.5, 0.0], [1.5, 0.0],
                    [-1.5, -0.8], [-1.5, 0.8], [1.5, -0.8], [1.5, 0.8]])
GROUP = np.array([1, 2, 1, 1, 2, 2])  # the group of each label


def points(rng):
    labels = np.repeat(np.arange(1, 7), [6, 6, 15, 15, 15, 15])
    x = CENTRES[labels - 1] + 0.12 * rng.standard_normal((labels.size, 2))
    return PointData(x, labels=labels)


def show(state, data, k=0, depth=0, lines=None):
    """The tree, one node a line, with the labels of its points."""
    lines = [] if lines is None else lines
    for c in children(state.parents)[k]:
        held = np.bincount(data.labels[state.indicators == c], minlength=7)[1:]
        parts = ", ".join(f"{n} of subgroup {g + 1}" for g, n in enumerate(held) if n)
        lines.append(f"{'  ' * depth}- node {c}: {parts}")
        show(state, data, c, depth + 1, lines)
    return lines


def main(fast: bool = False) -> None:
    data = points(np.random.default_rng(0))
    model = GaussianTreeModel()
    trace = bnptree.sample(model, data, draws=20 if fast else 300, tune=20 if fast else 200,
                           chains=2, seed=2, progress=not fast)
    best = trace.map_state()
    print(f"maximum a posteriori tree: {best.n_nodes} clusters, depth "
          f"{int(trace.posterior['depth'][0, -1])} in the last draw")
    print("\n".join(show(best, data)))
    print("adjusted Rand index against the six subgroups:",
          round(adjusted_rand_index(data.labels, best.indicators), 3))
    print("adjusted Rand index against the two groups:",
          round(adjusted_rand_index(GROUP[data.labels - 1], _group_of_nodes(best)), 3))


def _group_of_nodes(state):
    """Each point's top-level node (the root's child above its node): the learned groups."""
    top = np.arange(state.parents.size)
    for k in range(1, state.parents.size):
        while state.parents[top[k]] != 0:
            top[k] = state.parents[top[k]]
    return top[state.indicators]


if __name__ == "__main__":
    main(fast="--fast" in sys.argv)
