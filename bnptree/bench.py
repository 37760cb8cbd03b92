"""Speed of the sampler: one table, printed.

    bnptree bench [--quick]        (or: python benchmarks/run.py [--quick])

Sections: the machine and library versions; time per call of every move of the default
kernel and of a full sweep on the arm (I = 32, F = 33) and at giraffe size (a model draw with
I = 58, F = 30 and 10 sticks); full-sweep time over a scaling series in I x F (and its fitted
exponent) and in K; on the arm from the single-node start, the median over seeds of the
seconds until the true 4-stick chain is first reached, and ESS per second of lp and n_sticks
(ArviZ); the peak memory of the largest case. ``--quick`` runs a small version of every
section in well under a minute (CI runs it as a smoke test, not as a timed test).
"""

import os
import resource
import sys
import time

import numpy as np

from .engine.moves import SplitMergeBase

BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def time_call(fn, repeat, budget=None):
    """Mean seconds per call over ``repeat`` calls (fewer if ``budget`` seconds run out)."""
    fn()  # warm up
    t0 = time.perf_counter()
    n = 0
    while n < repeat:
        fn()
        n += 1
        if budget is not None and time.perf_counter() - t0 > budget:
            break
    return (time.perf_counter() - t0) / n


def header():
    import arviz
    import scipy

    import bnptree

    print(f"cores: {os.cpu_count()}  python {sys.version.split()[0]}  numpy {np.__version__}  "
          f"scipy {scipy.__version__}  arviz {arviz.__version__}  bnptree {bnptree.__version__}")
    threads = {v: os.environ[v] for v in BLAS_THREADS if v in os.environ}
    print("BLAS threads: " + (", ".join(f"{k}={v}" for k, v in threads.items()) or
                              "library default (set OPENBLAS_NUM_THREADS=1 to compare; "
                              "docs/performance.md)"))


def chain_tree(I, K):
    """A chain of K sticks with the I data split evenly (a fixed tree for the series)."""
    parents = np.arange(-1, K)
    indicators = 1 + (np.arange(I) * K) // I
    return parents, indicators


def warmed_state(model, data, tree, rng, sweeps):
    """A state on ``data`` after a few parameter sweeps from a rigid fit of ``tree``."""
    import bnptree
    from bnptree.models.stick2d.fits import fit_sticks

    state = fit_sticks(model, data, *tree)
    kernel = bnptree.parameter_kernel(model)
    for _ in range(sweeps):
        state, _ = kernel.step(state, model, data, rng)
    return state


def per_move_table(label, model, data, state, repeat, rng):
    import bnptree

    kernel = bnptree.default_kernel(model)

    def call(move):
        return lambda: move.step(state, model, data, rng)

    for move in kernel.moves:
        name, note = move.name, ""
        if isinstance(move, bnptree.Sometimes):  # timed per call of the move it runs
            note = f"   (per call; runs on {move.probability:.0%} of the sweeps)"
            move = move.move
            name = move.name.replace("split-merge-", "") + (
                f" s={move.n_scans}" if isinstance(move, SplitMergeBase) else "")
        ms = 1e3 * time_call(call(move), repeat)
        print(f"  {label:24s} {name:16s} {ms:10.2f}{note}")
    # the neighbour split-merge with other launch lengths, not part of the full sweep below
    for n_scans in (3, 10):
        move = bnptree.moves.NeighbourSplitMerge(n_scans=n_scans)
        print(f"  {label:24s} {'neighbour s=' + str(n_scans):16s} "
              f"{1e3 * time_call(call(move), repeat):10.2f}   (per call, not in the kernel)")
    ms = 1e3 * time_call(call(kernel), repeat)
    print(f"  {label:24s} {'full sweep':16s} {ms:10.2f}   (K = {state.n_nodes})")
    return ms


def sweep_ms(model, I, F, K, repeat, rng, budget):
    import bnptree

    state, data = model.sample_prior(I, F, rng, tree=chain_tree(I, K))
    state = warmed_state(model, data, (state.parents, state.indicators), rng, 2)
    kernel = bnptree.default_kernel(model)
    return 1e3 * time_call(lambda: kernel.step(state, model, data, rng), repeat, budget)


def time_to_structure(model, data, truth, seed, max_sweeps, max_seconds):
    """Seconds (and sweeps) until the true tree and segmentation are first reached."""
    import bnptree
    from bnptree.core.tree import canonical_form

    target = canonical_form(truth.parents, truth.indicators)
    rng = np.random.default_rng(seed)
    kernel = bnptree.default_kernel(model)
    state = model.init_state(data, rng, "single")
    t0 = time.perf_counter()
    for sweep in range(1, max_sweeps + 1):
        state, _ = kernel.step(state, model, data, rng)
        if canonical_form(state.parents, state.indicators) == target:
            return time.perf_counter() - t0, sweep
        if time.perf_counter() - t0 > max_seconds:
            break
    return np.inf, None


def main(quick: bool = False) -> None:
    import arviz as az

    import bnptree
    from bnptree.data import articulated_arm

    header()
    model = bnptree.StickFigureModel()
    rng = np.random.default_rng(0)
    repeat = 3 if quick else 20

    print("\nper move (ms per call)")
    print(f"  {'problem':24s} {'move':16s} {'ms/call':>10s}")
    data, truth = articulated_arm()
    state = warmed_state(model, data, (truth.parents, truth.indicators), rng, 5)
    per_move_table("arm (I=32, F=33)", model, data, state, repeat, rng)
    if not quick:
        g_state, g_data = model.sample_prior(58, 30, rng, tree=chain_tree(58, 10))
        g_state = warmed_state(model, g_data, (g_state.parents, g_state.indicators), rng, 3)
        per_move_table("giraffe size (I=58,F=30)", model, g_data, g_state, repeat, rng)

    print("\nfull sweep against I x F (chain of 4 sticks)")
    sizes_I = [32, 64] if quick else [32, 128, 512, 2000]
    sizes_F = [30] if quick else [30, 100, 300]
    rows = []
    for F in sizes_F:
        for I in sizes_I:
            ms = sweep_ms(model, I, F, 4, 2 if quick else 5, rng, 20.0)
            rows.append((I, F, ms))
            print(f"  I = {I:5d}  F = {F:4d}  I*F = {I * F:7d}  {ms:10.2f} ms")
    IF = np.array([r[0] * r[1] for r in rows], dtype=float)
    T = np.array([r[2] for r in rows])
    slope = np.polyfit(np.log(IF), np.log(T), 1)[0]
    print(f"  fitted exponent of sweep time in I*F: {slope:.2f}")

    print("\nfull sweep against K (I = 128, F = 30)")
    Ks = [2, 4] if quick else [2, 4, 8, 16]
    tk = [sweep_ms(model, 128, 30, K, 2 if quick else 5, rng, 20.0) for K in Ks]
    for K, ms in zip(Ks, tk, strict=True):
        print(f"  K = {K:3d}  {ms:10.2f} ms")
    print(f"  fitted exponent of sweep time in K: "
          f"{np.polyfit(np.log(Ks), np.log(tk), 1)[0]:.2f}")

    print("\narm from the single-node start")
    seeds = [0] if quick else [0, 1, 2, 3, 4]
    reached = [time_to_structure(model, data, truth, s, 30 if quick else 600,
                                 10 if quick else 60) for s in seeds]
    secs = np.array([r[0] for r in reached])
    for s, (sec, sweeps) in zip(seeds, reached, strict=True):
        print(f"  seed {s}: true 4-stick chain first reached after "
              + (f"{sec:.2f} s ({sweeps} sweeps)" if sweeps else "(not reached)"))
    print(f"  median seconds to the true structure: {np.median(secs):.2f} "
          f"({np.isfinite(secs).sum()} of {len(seeds)} seeds reached it)")
    draws, tune = (10, 5) if quick else (300, 300)
    t0 = time.perf_counter()
    trace = bnptree.sample(model, data, draws=draws, tune=tune, chains=2, seed=0,
                           progress=False)
    elapsed = time.perf_counter() - t0
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ess_lp = float(az.ess(np.asarray(trace.sample_stats["lp"])))
        ess_k = float(az.ess(np.asarray(trace.posterior["n_sticks"], dtype=float)))
    print(f"  2 chains x ({tune} + {draws}) sweeps in {elapsed:.1f} s: ESS/s lp "
          f"{ess_lp / elapsed:.2f}, n_sticks {ess_k / elapsed:.2f}")

    print("\nmemory")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"  peak resident memory of this process (largest case I = {max(sizes_I)}, "
          f"F = {max(sizes_F)}): {peak:.0f} MB")


if __name__ == "__main__":  # pragma: no cover
    main(quick="--quick" in sys.argv)
