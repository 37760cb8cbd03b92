"""A move of your own (docs/moves.md): write it, register it, prove it exact with a Geweke
test (and watch the test catch a broken copy), then run it inside a schedule.

The move is a random-walk Metropolis update of the growth parameter lambda on the log scale,
for the stick model with a Gamma prior on lambda.

    python examples/custom_move.py [--fast]
"""

import sys

import numpy as np

import bnptree
from bnptree import moves
from bnptree.core.distributions import gamma_logpdf
from bnptree.data import articulated_arm
from bnptree.diagnostics import geweke_test
from bnptree.engine import metropolis_accept


@moves.register("log-walk-growth")
class LogWalkGrowth(moves.Move):
    """lambda' = lambda e^(scale z), accepted on p(tree | lambda) p(lambda) lambda."""

    def __init__(self, scale: float = 0.3):
        self.scale = scale

    def log_target(self, model, state, growth):
        """log p(tree | lambda) + log p(lambda) + log lambda (the log scale's Jacobian)."""
        prior = bnptree.TreePrior(growth).log_prob(state.parents, state.indicators)
        return prior + gamma_logpdf(growth, *model.hyper.growth_prior) + np.log(growth)

    def step(self, state, model, data, rng):
        new = state.growth * np.exp(self.scale * rng.standard_normal())
        log_ratio = self.log_target(model, state, new) - self.log_target(model, state,
                                                                          state.growth)
        accepted = metropolis_accept(log_ratio, rng)
        return (state.replace(growth=new) if accepted else state,
                moves.MoveInfo.single(self.name, 1, int(accepted)))


class WithoutJacobian(LogWalkGrowth):
    """A broken copy: the log-scale Jacobian left out."""

    def log_target(self, model, state, growth):
        return super().log_target(model, state, growth) - np.log(growth)


def main(fast: bool = False) -> None:
    model = bnptree.StickFigureModel.paper(growth_prior=(2.0, 2.0))
    size = dict(n_markers=5, n_frames=2, n_forward=1000 if fast else 4000,
                n_chains=100 if fast else 400, n_steps=10 if fast else 20, seed=1,
                statistics=lambda state, data: {"growth": np.array(state.growth),
                                                "log_growth": np.log(state.growth)})
    good = geweke_test(model, bnptree.Repeat(moves.make("log-walk-growth"), 5), **size)
    bad = geweke_test(model, bnptree.Repeat(WithoutJacobian(), 5), **size)
    print(f"Geweke max |z|: the move {good.max_abs_z:.2f}, the broken copy "
          f"{bad.max_abs_z:.2f} (worst: {bad.worst(1)[0][0]})")

    data, _ = articulated_arm()
    kernel = bnptree.Sequence(*model.default_kernel().moves, "log-walk-growth")
    trace = bnptree.sample(model, data, kernel=kernel, draws=10 if fast else 200,
                           tune=5 if fast else 100, chains=2, seed=0, progress=False)
    lam = trace.posterior["growth"]
    rate = trace.acceptance_rates()["log-walk-growth"]
    print(f"lambda: posterior mean {lam.mean():.2f} (sd {lam.std():.2f}); "
          f"sticks: {np.bincount(trace.posterior['n_sticks'].ravel()).argmax()} most often; "
          f"the move accepted {rate:.0%} of its proposals")


if __name__ == "__main__":
    main(fast="--fast" in sys.argv)
