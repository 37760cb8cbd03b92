"""A model of your own on the tree prior (docs/models.md): 1-D points whose clusters form a
tree. Node k has a mean mu_k ~ N(mu_parent, 1 / t), the root's is 0, and its data are
x_i ~ N(mu_k, 1 / s), s and t fixed. A Geweke test checks the default kernel; then a fit.

    python examples/toy_model.py [--fast]
"""

import dataclasses
import sys

import numpy as np

import bnptree
from bnptree.diagnostics import geweke_test
from bnptree.engine import Block, ModelDefaults
from bnptree.engine.moves import Conjugate
from bnptree.engine.nodes import draw_nodes_in_tree_order


@dataclasses.dataclass(frozen=True, eq=False)
class ToyState:  # parents (K+1,) with parents[0] = -1, indicators (I,) in 1..K, mu (K+1,)
    parents: np.ndarray
    indicators: np.ndarray
    mu: np.ndarray
    growth: float

    def replace(self, **changes):
        return dataclasses.replace(self, **changes)


class ToyTreeModel(ModelDefaults):
    node_fields = ("mu",)
    state_class = ToyState

    def __init__(self, s=25.0, t=1.0, growth=1.0):
        self.s, self.t, self.growth = s, t, growth

    def sample_base(self, state, parents, rng):
        parents = np.atleast_1d(parents)
        return {"mu": state.mu[parents] + rng.standard_normal(parents.size) / np.sqrt(self.t)}

    def log_base(self, state, nodes=None):
        nodes = np.arange(1, state.parents.size) if nodes is None else np.atleast_1d(nodes)
        d = state.mu[nodes] - state.mu[state.parents[nodes]]
        return 0.5 * np.log(self.t / (2 * np.pi)) - 0.5 * self.t * d**2

    def log_lik_table(self, state, data, params=None, markers=None, paired=False):
        x = data.positions[:, 0] if markers is None else data.positions[markers, 0]
        mu = state.mu[1:] if params is None else np.asarray(params["mu"])
        d = x[:, None] - (mu if paired else mu[None, :])
        return 0.5 * np.log(self.s / (2 * np.pi)) - 0.5 * self.s * d**2

    def log_lik_data(self, state, data):
        d = data.positions[:, 0] - state.mu[state.indicators]
        return 0.5 * np.log(self.s / (2 * np.pi)) - 0.5 * self.s * d**2

    def _update_mu(self, state, data, rng):
        p, c, x = state.parents, state.indicators, data.positions[:, 0]
        depth = bnptree.core.tree.depths(p)
        for parity in (1, 0):
            mu = np.array(state.mu)
            for k in np.flatnonzero((depth % 2 == parity) & (depth > 0)):
                kids = p == k
                prec = self.t * (1 + kids.sum()) + self.s * np.sum(c == k)
                num = self.t * (mu[p[k]] + mu[kids].sum()) + self.s * x[c == k].sum()
                mu[k] = num / prec + rng.standard_normal() / np.sqrt(prec)
            state = state.replace(mu=mu)
        return state, p.size - 1, p.size - 1

    def blocks(self):
        return {"mu": Block("mu", "conjugate", update=self._update_mu)}

    def parameter_moves(self):
        return [Conjugate("mu")]

    def init_state(self, data, rng, how="single"):
        return ToyState(np.array([-1, 0]), np.ones(data.n_markers, dtype=np.int64),
                        np.array([0.0, data.positions[:, 0].mean()]), self.growth)

    def sample_prior(self, n_data, n_frames, rng, *, tree=None):
        parents, c = bnptree.TreePrior(self.growth).sample(n_data, rng)
        state = ToyState(parents, c, np.zeros(parents.size), self.growth)
        return self.sample_data(draw_nodes_in_tree_order(self, state, rng), rng)

    def sample_data(self, state, rng, data=None, latents=True):
        x = state.mu[state.indicators] + rng.standard_normal(state.indicators.size) / self.s**0.5
        return state, bnptree.PointData(x[:, None])


if __name__ == "__main__":
    quick, model = "--fast" in sys.argv, ToyTreeModel()
    res = geweke_test(model, model.default_kernel(), n_markers=5, n_frames=1, seed=1,
                      n_forward=1000 * (4 - 3 * quick), n_chains=100 * (4 - 3 * quick))
    print(f"Geweke test of the default kernel: max |z| = {res.max_abs_z:.2f}")
    state, data = model.sample_prior(60, 1, np.random.default_rng(3))
    trace = bnptree.sample(model, data, draws=100 if quick else 400, tune=50, chains=2,
                           seed=0, progress=False)
    print(f"true number of clusters {state.parents.size - 1}; posterior mean "
          f"{trace.posterior['n_sticks'].mean():.2f}")
