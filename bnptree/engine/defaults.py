"""``ModelDefaults``: the parts of :class:`~bnptree.engine.protocols.TreeModel` that most
models on the tree prior write the same way, for a new model to inherit (docs/models.md).

A model that inherits it writes its base distribution, likelihood, parameter blocks and
moves, and simulation; the tree prior's part of the joint, the label-invariant statistics
of the tree, the schedule and empty trace summaries come from here.
"""

from __future__ import annotations

import numpy as np

from ..core import tree as _tree
from ..core.prior import TreePrior
from .kernel import Sequence
from .schedule import structure_moves

__all__ = ["ModelDefaults"]


class ModelDefaults:
    """Defaults for a model with no datum latents, lambda fixed at ``self.growth`` unless a
    subclass says otherwise, and every structure move its capabilities allow."""

    datum_fields: tuple[str, ...] = ()
    scalar_fields: tuple[str, ...] = ("growth",)

    def sample_latents(self, state, data, markers, rng):
        """No datum latents: the state as it is."""
        return state

    def log_joint(self, state, data) -> float:
        """The tree prior, every node's base density and the data (docs/model.md
        section 1)."""
        lp = TreePrior(state.growth).log_prob(state.parents, state.indicators)
        return (lp + float(np.sum(self.log_base(state)))
                + float(np.sum(self.log_lik_data(state, data))))

    def log_joint_marginal(self, state, data) -> float:
        """The joint with datum latents integrated out: the joint itself, without latents."""
        return self.log_joint(state, data)

    def default_kernel(self) -> Sequence:
        """The structure moves the model's capabilities allow, then its parameter moves."""
        return Sequence(*structure_moves(self), *self.parameter_moves())

    def statistics(self, state, data) -> dict[str, np.ndarray]:
        """The tree's label-invariant statistics (K, depth, root children, largest node,
        lambda) for Geweke tests."""
        p = state.parents
        counts = _tree.node_counts(state.indicators, p.size)
        return {"K": np.array(float(p.size - 1)),
                "depth": np.array(float(_tree.tree_depth(p))),
                "root_children": np.array(float(np.sum(p[1:] == 0))),
                "largest_node": np.array(float(counts.max())),
                "growth": np.array(float(state.growth))}

    def trace_summaries(self, state, data) -> dict[str, np.ndarray]:
        """No per-marker summaries beyond the trace's own."""
        return {}

    def trace_dims(self, data) -> dict[str, list[str]]:
        """No named dimensions beyond the trace's own."""
        return {}

    def describe_nodes(self, state, data) -> list[str]:
        """Nothing to add to a node's line in summaries."""
        return [""] * state.parents.size
