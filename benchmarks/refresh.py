"""How often the Gibbs indicators should draw fresh auxiliary sticks: on the arm from one
stick, the sweeps (and seconds) until the true 4-stick chain is first reached, per seed,
under the paper's default kernel with ``GibbsIndicators(refresh=R)`` for each R, and the
time of one Gibbs sweep (docs/moves.md, docs/performance.md).

    python benchmarks/refresh.py [--quick] [R ...]       (default R: 32 16 4 1)

``--quick`` runs 3 seeds for at most 50 sweeps (a smoke test).
"""

import sys
import time

import numpy as np

import bnptree
from bnptree.core.tree import canonical_form
from bnptree.data import articulated_arm
from bnptree.moves import GibbsIndicators


def kernel_with(model, refresh):
    """The model's default kernel with the indicators' refresh count replaced."""
    return bnptree.Sequence(*[GibbsIndicators(n_aux=m.n_aux, refresh=refresh)
                              if isinstance(m, GibbsIndicators) else m
                              for m in model.default_kernel().moves])


def sweeps_to_truth(model, kernel, data, target, seed, max_sweeps):
    """Sweeps and seconds from the single-stick start until the tree is ``target``
    (inf when not within ``max_sweeps``)."""
    rng = np.random.default_rng(seed)
    state = model.init_state(data, rng, "single")
    t0 = time.perf_counter()
    for sweep in range(1, max_sweeps + 1):
        state, _ = kernel.step(state, model, data, rng)
        if canonical_form(state.parents, state.indicators) == target:
            return sweep, time.perf_counter() - t0
    return np.inf, np.inf


def main(refreshes, n_seeds, max_sweeps):
    model = bnptree.StickFigureModel.paper()
    data, truth = articulated_arm()
    target = canonical_form(truth.parents, truth.indicators)
    model.warm_up()
    print(f"arm from one stick, seeds 0-{n_seeds - 1}, at most {max_sweeps} sweeps")
    for refresh in refreshes:
        kernel = kernel_with(model, refresh)
        gibbs = kernel.moves[0]
        rng = np.random.default_rng(0)
        state = truth
        n, t0 = 0, time.perf_counter()
        while n < 20 or time.perf_counter() - t0 < 1.0:
            gibbs.step(state, model, data, rng)
            n += 1
        ms = 1e3 * (time.perf_counter() - t0) / n
        runs = [sweeps_to_truth(model, kernel, data, target, s, max_sweeps)
                for s in range(n_seeds)]
        sweeps = np.array([r[0] for r in runs])
        secs = np.array([r[1] for r in runs])
        print(f"  refresh {refresh:3d}: Gibbs sweep {ms:.2f} ms; sweeps to the true chain: "
              f"median {np.median(sweeps):.0f}, quartiles {np.quantile(sweeps, 0.25):.0f}-"
              f"{np.quantile(sweeps, 0.75):.0f}, {int(np.isinf(sweeps).sum())} not reached; "
              f"median {np.median(secs):.2f} s", flush=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    quick = "--quick" in args
    values = [int(a) for a in args if a != "--quick"] or ([32, 4] if quick else [32, 16, 4, 1])
    main(values, 3 if quick else 36, 50 if quick else 600)
