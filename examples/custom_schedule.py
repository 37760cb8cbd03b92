"""Compose your own schedule and register your own move.

    python examples/custom_schedule.py [--fast]
"""

import sys

import numpy as np

import bnptree
from bnptree import Mixture, Repeat, Sequence, moves
from bnptree.data import articulated_arm
from bnptree.diagnostics import adjusted_rand_index


@moves.register("jitter-growth")
class JitterGrowth(moves.Move):
    """A user's move: a random-walk Metropolis update of lambda on the log scale."""

    def __init__(self, scale: float = 0.3):
        self.scale = scale

    def step(self, state, model, data, rng):
        from bnptree.core.distributions import gamma_logpdf
        from bnptree.core.prior import TreePrior

        a, b = model.hyper.growth_prior
        new = state.growth * np.exp(self.scale * rng.standard_normal())

        def logp(g):
            return (TreePrior(g).log_prob(state.parents, state.indicators)
                    + gamma_logpdf(g, a, b) + np.log(g))  # + log Jacobian of the log scale

        accept = np.log(rng.random()) < logp(new) - logp(state.growth)
        return (state.replace(growth=new) if accept else state,
                moves.MoveInfo.single(self.name, 1, int(accept)))


def main(fast: bool = False) -> None:
    data, _ = articulated_arm()
    model = bnptree.StickFigureModel(growth_prior=(1.0, 1.0))
    kernel = Sequence(
        "indicators",
        Mixture([("split-merge", 2.0), ("subtree", 1.0)]),
        Repeat(Sequence("translations", "rotations"), 2),
        "s_x", "s_yv", "s_T", "s_yh", "y",
        moves.make("jitter-growth", scale=0.5),
    )
    trace = bnptree.sample(model, data, kernel=kernel, draws=5 if fast else 200,
                           tune=2 if fast else 100, chains=2, seed=0, progress=not fast)
    K = np.asarray(trace.posterior["n_sticks"]).ravel()
    best = trace.map_state()
    print(f"{trace}: posterior P(K = k): "
          + ", ".join(f"{k}: {np.mean(K == k):.2f}" for k in np.unique(K)))
    print(f"MAP tree: {best.n_nodes} sticks, adjusted Rand index against the true sticks "
          f"{adjusted_rand_index(data.labels, best.indicators):.3f}")
    lam = trace.posterior["growth"]
    print(f"lambda: posterior mean {lam.mean():.2f}")
    for name, (p, a) in trace.move_counts(invalid=False).items():
        if p:
            print(f"  {name:18s} accepted {a} of {p}")


if __name__ == "__main__":
    main(fast="--fast" in sys.argv)
