"""Time per call of each move of the default kernel, and of a full sweep.

    python benchmarks/run.py [--quick]

Prints one table with the machine's core count and the library versions at the top.
(The full benchmark suite of the speed issue builds on this script.)
"""

import os
import sys
import time

import numpy as np


def time_call(fn, repeat):
    fn()  # warm up
    t = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - t) / repeat


def main(quick: bool = False) -> None:
    import arviz
    import scipy

    import bnptree
    from bnptree.data import articulated_arm

    print(f"cores: {os.cpu_count()}  python {sys.version.split()[0]}  numpy {np.__version__}  "
          f"scipy {scipy.__version__}  arviz {arviz.__version__}  bnptree {bnptree.__version__}")
    repeat = 3 if quick else 30
    cases = {"arm (I=32, F=33)": articulated_arm()}
    model = bnptree.StickFigureModel()
    if not quick:
        state, data = model.sample_prior(58, 30, np.random.default_rng(3))
        cases["model draw (I=58, F=30)"] = (data, None)
    print(f"{'problem':26s} {'move':16s} {'ms/call':>10s}")
    for label, (data, _) in cases.items():
        bench_problem(label, model, data, quick, repeat)


def bench_problem(label, model, data, quick, repeat):
    import bnptree

    rng = np.random.default_rng(0)
    kernel = bnptree.default_kernel(model)
    state = model.init_state(data, rng, "single")
    for _ in range(5 if quick else 30):  # a few sweeps so the tree is not trivial
        state, _ = kernel.step(state, model, data, rng)

    def call(move):
        return lambda: move.step(state, model, data, rng)

    for move in kernel.moves:
        print(f"{label:26s} {move.name:16s} {1e3 * time_call(call(move), repeat):10.2f}")
    ms = 1e3 * time_call(call(kernel), repeat)
    print(f"{label:26s} {'full sweep':16s} {ms:10.2f}   (K = {state.n_nodes})")

if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
