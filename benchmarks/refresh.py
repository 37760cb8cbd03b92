"""How often the Gibbs indicators should draw fresh auxiliary sticks: on the arm from one
stick, the sweeps (and seconds) until the true 4-stick chain is first reached, per seed,
under the paper's default kernel with ``GibbsIndicators(refresh=R)`` for each R, and the
time of one Gibbs sweep (docs/moves.md, docs/performance.md).

    python benchmarks/refresh.py [--quick] [R ...]       (default R: 32 16 4 1)

``--quick`` runs 3 seeds for at most 50 sweeps (a smoke test).
"""

import sys
from functools import partial

import numpy as np

import bnptree
from bnptree.bench import time_call, time_to_structure
from bnptree.data import articulated_arm
from bnptree.models.stick2d.model import stick_structure_moves


def main(refreshes, n_seeds, max_sweeps):
    model = bnptree.StickFigureModel.paper()
    data, truth = articulated_arm()
    model.warm_up()
    print(f"arm from one stick, seeds 0-{n_seeds - 1}, at most {max_sweeps} sweeps")
    for refresh in refreshes:
        kernel = bnptree.Sequence(*stick_structure_moves(model, refresh),
                                  *model.parameter_moves())
        gibbs = partial(kernel.moves[0].step, truth, model, data, np.random.default_rng(0))
        ms = 1e3 * time_call(gibbs, 10**6, budget=1.0)  # calls for a second
        runs = [time_to_structure(model, data, truth, s, max_sweeps, np.inf, kernel)
                for s in range(n_seeds)]
        sweeps = np.array([np.inf if r[1] is None else r[1] for r in runs])
        secs = np.array([r[0] for r in runs])
        # quartiles as order statistics: seeds that never reach it count as infinitely many
        q1, q3 = np.quantile(sweeps, [0.25, 0.75], method="inverted_cdf")
        print(f"  refresh {refresh:3d}: Gibbs sweep {ms:.2f} ms; sweeps to the true chain: "
              f"median {np.median(sweeps):.0f}, quartiles {q1:.0f}-{q3:.0f}, "
              f"{int(np.isinf(sweeps).sum())} not reached; "
              f"median {np.median(secs):.2f} s", flush=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    quick = "--quick" in args
    values = [int(a) for a in args if a != "--quick"] or ([32, 4] if quick else [32, 16, 4, 1])
    main(values, 3 if quick else 36, 50 if quick else 600)
