"""A second model on the tree prior: a Gaussian diffusion tree for points in R^D.

Each node k has a mean ``mu_k ~ N(mu_parent, I / t_parent)``, a data precision
``s_k ~ Gamma(a_s, b_s)`` and a child precision ``t_k ~ Gamma(a_t, b_t)``; data are
``x_i ~ N(mu_{c_i}, I / s_{c_i})``. The root's mean is fixed (the origin or given) and it has
only a child precision ``t_0 ~ Gamma(a_0t, b_0t)``. The structure moves and the generic
conjugate moves run this model unchanged: it is the "reuse the tree prior for other data"
example (hierarchical clustering with a learned number of clusters and their hierarchy).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ...core import tree as _tree
from ...core.distributions import LOG_2PI, gamma_logpdf
from ...core.prior import TreePrior
from ...core.special import gamma_logpdf1
from ...engine.blocks import Block
from ...engine.kernel import Sequence
from ...engine.moves import Conjugate, Growth
from ...engine.nodes import NodeArrays, draw_nodes_in_tree_order
from ...engine.schedule import structure_moves
from .data import PointData
from .state import GaussianHyperparameters, GaussianTreeState

__all__ = ["GaussianTreeModel"]


class GaussianTreeModel:
    """Gaussian diffusion on the tree prior (see the module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> model = GaussianTreeModel()
    >>> state, data = model.sample_prior(10, 2, np.random.default_rng(0))
    >>> bool(np.isfinite(model.log_joint(state, data)))
    True
    """

    node_fields = ("mean", "s", "t")
    datum_fields = ()
    scalar_fields = ("growth",)
    state_class = GaussianTreeState
    missing = "marginalize"

    def __init__(self, hyper: GaussianHyperparameters | None = None, **overrides):
        if hyper is None:
            hyper = GaussianHyperparameters(**overrides)
        elif overrides:
            hyper = dataclasses.replace(hyper, **overrides)
        self.hyper = hyper

    def __repr__(self) -> str:
        return f"GaussianTreeModel({self.hyper!r})"

    def _root_mean(self, D: int) -> np.ndarray:
        rm = self.hyper.root_mean
        out = np.zeros(D) if rm is None else np.asarray(rm, dtype=float)
        if out.shape != (D,):
            raise ValueError(f"root_mean must have {D} entries, got {out.shape}")
        return out

    # -- base distribution ----------------------------------------------------------------
    def sample_base(self, state, parents, rng) -> NodeArrays:
        h = self.hyper
        parents = np.atleast_1d(np.asarray(parents, dtype=np.int64))
        B, D = parents.size, state.mean.shape[1]
        return {"s": rng.gamma(h.a_s, 1.0 / h.b_s, B), "t": rng.gamma(h.a_t, 1.0 / h.b_t, B),
                "mean": state.mean[parents] + rng.standard_normal((B, D))
                / np.sqrt(state.t[parents])[:, None]}

    def log_base(self, state, nodes=None) -> np.ndarray:
        h = self.hyper
        nodes = np.arange(1, state.parents.size) if nodes is None else np.atleast_1d(nodes)
        par = state.parents[nodes]
        D = state.mean.shape[1]
        tp = state.t[par]
        sq = np.sum((state.mean[nodes] - state.mean[par]) ** 2, axis=1)
        return (gamma_logpdf(state.s[nodes], h.a_s, h.b_s)
                + gamma_logpdf(state.t[nodes], h.a_t, h.b_t)
                + 0.5 * D * (np.log(tp) - LOG_2PI) - 0.5 * tp * sq)

    # -- likelihood -----------------------------------------------------------------------
    def log_lik_table(self, state, data, params=None, markers=None, paired=False):
        x = data.positions if markers is None else data.positions[markers]
        if params is None:
            params = {f: getattr(state, f)[1:] for f in self.node_fields}
        mu, s = np.asarray(params["mean"]), np.asarray(params["s"])
        D = x.shape[1]
        if paired:
            sq = np.sum((x[:, None, :] - mu) ** 2, axis=-1)
        else:
            sq = ((x**2).sum(1)[:, None] - 2 * x @ mu.T + (mu**2).sum(1)[None, :])
            s = s[None, :]
        return 0.5 * D * (np.log(s) - LOG_2PI) - 0.5 * s * sq

    def log_lik_data(self, state, data) -> np.ndarray:
        c = state.indicators
        D = data.positions.shape[1]
        sq = np.sum((data.positions - state.mean[c]) ** 2, axis=1)
        return 0.5 * D * (np.log(state.s[c]) - LOG_2PI) - 0.5 * state.s[c] * sq

    def sample_latents(self, state, data, markers, rng):
        return state  # no datum-level latents

    # -- conditionals ---------------------------------------------------------------------
    def mean_conditional(self, state, data, nodes):
        """Mean and precision of mu_k | rest: prec ``t_parent + n_k s_k + |H_k| t_k``."""
        p, c = state.parents, state.indicators
        K1 = p.size
        nodes = np.asarray(nodes, dtype=np.int64)
        n = np.bincount(c, minlength=K1)[nodes]
        xs = np.zeros((K1, state.mean.shape[1]))
        np.add.at(xs, c, data.positions)
        kids = np.zeros_like(xs)
        np.add.at(kids, p[1:], state.mean[1:])
        H = np.bincount(p[1:], minlength=K1)[nodes]
        tp = state.t[p[nodes]]
        prec = tp + n * state.s[nodes] + H * state.t[nodes]
        num = (tp[:, None] * state.mean[p[nodes]] + state.s[nodes][:, None] * xs[nodes]
               + state.t[nodes][:, None] * kids[nodes])
        return num / prec[:, None], prec

    def _update_mean(self, state, data, rng):
        depth = _tree.depths(state.parents)
        K1 = state.parents.size
        for parity in (1, 0):
            nodes = np.flatnonzero((depth % 2 == parity) & (np.arange(K1) > 0))
            if nodes.size:
                m, prec = self.mean_conditional(state, data, nodes)
                mean = np.array(state.mean)
                mean[nodes] = m + rng.standard_normal(m.shape) / np.sqrt(prec)[:, None]
                state = state.replace(mean=mean)
        return state, K1 - 1, K1 - 1

    def _update_s(self, state, data, rng):
        h = self.hyper
        K1 = state.parents.size
        c = state.indicators
        D = data.positions.shape[1]
        sq = np.sum((data.positions - state.mean[c]) ** 2, axis=1)
        shape = h.a_s + 0.5 * D * np.bincount(c, minlength=K1)
        rate = h.b_s + 0.5 * np.bincount(c, weights=sq, minlength=K1)
        s = np.array(state.s)
        s[1:] = rng.gamma(shape[1:], 1.0 / rate[1:])
        return state.replace(s=s), K1 - 1, K1 - 1

    def _update_t(self, state, data, rng):
        h = self.hyper
        p = state.parents
        K1, D = state.mean.shape
        sq = np.sum((state.mean[1:] - state.mean[p[1:]]) ** 2, axis=1)
        a = np.full(K1, h.a_t)
        b = np.full(K1, h.b_t)
        a[0], b[0] = h.a_0t, h.b_0t
        shape = a + 0.5 * D * np.bincount(p[1:], minlength=K1)
        rate = b + 0.5 * np.bincount(p[1:], weights=sq, minlength=K1)
        return state.replace(t=rng.gamma(shape, 1.0 / rate)), K1, K1

    def _update_growth(self, state, data, rng):
        gp = self.hyper.growth_prior
        if gp is None:
            return state, 0, 0
        lam = TreePrior(state.growth).update_growth(state.parents.size - 1,
                                                    state.indicators.size, rng, *gp)
        return state.replace(growth=lam), 1, 1

    def blocks(self) -> dict[str, Block]:
        """Conjugate blocks ``mean`` (by depth parity), ``s``, ``t``; ``growth``."""
        return {"mean": Block("mean", "conjugate", update=self._update_mean),
                "s": Block("s", "conjugate", update=self._update_s),
                "t": Block("t", "conjugate", update=self._update_t),
                "growth": Block("growth", "kernel", update=self._update_growth)}

    def parameter_moves(self):
        """Conjugate draws of every mean, s and t, then lambda."""
        return [Conjugate("mean"), Conjugate("s"), Conjugate("t"), Growth()]

    def default_kernel(self) -> Sequence:
        """The shared structure moves, then every parameter move."""
        return Sequence(*structure_moves(self), *self.parameter_moves())

    def propose_attachment(self, state, data, r: int, new_parent: int, rng):
        """Re-attach r under ``new_parent`` with mu_r redrawn from its conditional there."""
        m_old, p_old = self.mean_conditional(state, data, [r])
        moved = state.replace(parents=_tree.reattach(state.parents, r, new_parent))
        m_new, p_new = self.mean_conditional(moved, data, [r])
        mu = m_new[0] + rng.standard_normal(m_new.shape[1]) / np.sqrt(p_new[0])
        mean = np.array(state.mean)
        mean[r] = mu
        D = mu.size

        def lq(v, m, prec):
            return float(0.5 * D * (np.log(prec) - LOG_2PI) - 0.5 * prec * np.sum((v - m) ** 2))

        return (moved.replace(mean=mean), lq(mu, m_new[0], p_new[0]),
                lq(state.mean[r], m_old[0], p_old[0]))

    def param_scan(self, state, data, nodes, markers, rng, *, target=None):
        """Conjugate draws of mean, s and t for ``nodes`` in order, with their log density
        (or the density of moving to ``target``'s values)."""
        h = self.hyper
        x = data.positions
        D = x.shape[1]
        p, c = state.parents, state.indicators
        mean, s, t = np.array(state.mean), np.array(state.s), np.array(state.t)
        logq = 0.0
        for k in nodes:
            k = int(k)
            members = (c == k).nonzero()[0]
            kids = (p == k).nonzero()[0]
            # mu_k | rest (as :meth:`mean_conditional`, for one node)
            rho = p[k]
            tp = t[rho]
            prec = tp + members.size * s[k] + kids.size * t[k]
            m = (tp * mean[rho] + s[k] * x[members].sum(axis=0)
                 + t[k] * mean[kids].sum(axis=0)) / prec
            mu = (target.mean[k] if target is not None
                  else m + rng.standard_normal(D) / math.sqrt(prec))
            d = mu - m
            logq += 0.5 * D * (math.log(prec) - LOG_2PI) - 0.5 * prec * float(d @ d)
            mean[k] = mu
            r = x[members] - mu
            shape, rate = h.a_s + 0.5 * D * members.size, h.b_s + 0.5 * float((r * r).sum())
            v = target.s[k] if target is not None else rng.gamma(shape, 1.0 / rate)
            logq += gamma_logpdf1(float(v), shape, rate)
            s[k] = v
            r = mean[kids] - mu
            shape, rate = h.a_t + 0.5 * D * kids.size, h.b_t + 0.5 * float((r * r).sum())
            v = target.t[k] if target is not None else rng.gamma(shape, 1.0 / rate)
            logq += gamma_logpdf1(float(v), shape, rate)
            t[k] = v
        return state.replace(mean=mean, s=s, t=t), float(logq)

    def fit_nodes(self, state, data, nodes):
        """Means at the members' average (the parent's mean if none), precisions at the
        prior means."""
        h = self.hyper
        mean, s, t = np.array(state.mean), np.array(state.s), np.array(state.t)
        for k in nodes:
            members = state.indicators == k
            mean[k] = (data.positions[members].mean(0) if members.any()
                       else mean[state.parents[k]])
            s[k], t[k] = h.a_s / h.b_s, h.a_t / h.b_t
        return state.replace(mean=mean, s=s, t=t)

    # -- simulation -----------------------------------------------------------------------
    def sample_prior(self, n_data: int, n_dims: int, rng, *, tree=None):
        h = self.hyper
        I, D = int(n_data), int(n_dims)
        if h.growth_prior is not None and tree is None:
            growth = float(rng.gamma(h.growth_prior[0], 1.0 / h.growth_prior[1]))
        else:
            growth = h.growth
        parents, c = (TreePrior(growth).sample(I, rng) if tree is None
                      else _tree.validate(*tree))
        K1 = parents.size
        mean = np.zeros((K1, D))
        mean[0] = self._root_mean(D)
        s = np.full(K1, np.nan)
        t = np.full(K1, np.nan)
        t[0] = rng.gamma(h.a_0t, 1.0 / h.b_0t)
        state = GaussianTreeState(parents, c, mean, s, t, growth)
        state = draw_nodes_in_tree_order(self, state, rng)
        return self.sample_data(state, rng)

    def sample_data(self, state, rng, data=None, latents=True):
        c = state.indicators
        D = state.mean.shape[1]
        x = state.mean[c] + rng.standard_normal((c.size, D)) / np.sqrt(state.s[c])[:, None]
        labels = None if data is None else data.labels
        return state, PointData(x, labels=labels)

    def log_joint(self, state, data) -> float:
        h = self.hyper
        lp = TreePrior(state.growth).log_prob(state.parents, state.indicators)
        if h.growth_prior is not None:
            lp += float(gamma_logpdf(state.growth, *h.growth_prior))
        lp += float(gamma_logpdf(state.t[0], h.a_0t, h.b_0t))
        return lp + float(np.sum(self.log_base(state))) + float(
            np.sum(self.log_lik_data(state, data)))

    def log_joint_marginal(self, state, data) -> float:
        """The log joint (this model has no datum latents to integrate out)."""
        return self.log_joint(state, data)

    def init_state(self, data, rng, how: str = "single"):
        h = self.hyper
        I, D = data.positions.shape
        if how == "prior":
            state, _ = self.sample_prior(I, D, rng)
            return state
        if how != "single":
            raise ValueError(f"unknown init {how!r}; use 'single' or 'prior'")
        mu = data.positions.mean(0)
        var = max(float(np.mean((data.positions - mu) ** 2)), 1e-6)
        root = self._root_mean(D)
        return GaussianTreeState(np.array([-1, 0]), np.ones(I, dtype=np.int64),
                                 np.stack([root, mu]), np.array([np.nan, 1.0 / var]),
                                 np.array([h.a_0t / h.b_0t, h.a_t / h.b_t]), h.growth)

    # -- summaries ------------------------------------------------------------------------
    def statistics(self, state, data) -> dict[str, np.ndarray]:
        p, c = state.parents, state.indicators
        K = p.size - 1
        counts = _tree.node_counts(c, K + 1)
        return {"K": np.array(float(K)), "depth": np.array(float(_tree.tree_depth(p))),
                "root_children": np.array(float(np.sum(p[1:] == 0))),
                "largest_node": np.array(float(counts.max())),
                "growth": np.array(float(state.growth)), "t_root": np.array(state.t[0]),
                "s": np.log(state.s[c]), "t": np.log(state.t[c]), "mean": state.mean[c],
                "x": data.positions}

    def trace_summaries(self, state, data) -> dict[str, np.ndarray]:
        c = state.indicators
        return {"marker_mean": state.mean[c],
                "marker_depth": _tree.depths(state.parents)[c].astype(float)}

    def describe_nodes(self, state, data) -> list[str]:
        """Each node's mean, for summaries."""
        return ["mean (" + ", ".join(f"{v:.3g}" for v in m) + ")" for m in state.mean]

    def trace_dims(self, data) -> dict:
        dim = data.coordinate_dim
        return {"node_mean": ["node", dim], "marker_mean": ["marker", dim],
                "marker_depth": ["marker"]}

