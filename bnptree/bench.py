"""Speed of the sampler: one table, printed.

    bnptree bench [--quick]        (or: python benchmarks/run.py [--quick])

Sections: the machine, library versions and BLAS threads; every compiled kernel beside the
numpy code it replaced (its oracle), timed in the same run, with the ratio; time per call of
every move of the default kernel and of a full sweep, compiled and numpy, on the arm
(I = 32, F = 33) and at giraffe size (a model draw with I = 58, F = 30 and 10 sticks);
full-sweep time over a scaling series in I x F (and its fitted exponent) and in K; the
kernels' compile cost (a fresh process with an empty and with a warm on-disk cache, and
the warm-up in one process against the two shares ``sample()`` compiles side by side); on
the arm from the single-node start, the median over seeds of the seconds until the true
4-stick chain is first reached, and ESS per second of lp and n_sticks (ArviZ); the 3-D
model's kernels and its full sweep beside the 2-D sweep on the CMU walk; the peak
memory of the largest case. ``--quick`` runs a small version of every section in well under
a minute (CI runs it as a smoke test, not as a timed test).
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


def interleaved(fns, rounds, budget):
    """Mean seconds per call of each of ``fns``, timed in alternating rounds of about
    ``budget`` seconds each, so that the machine's drift during the run affects all of them
    alike (for ratios of costs that vary from call to call)."""
    total = [0.0] * len(fns)
    calls = [0] * len(fns)
    for fn in fns:
        fn()  # warm up
    for _ in range(rounds):
        for j, fn in enumerate(fns):
            t0 = time.perf_counter()
            while True:
                fn()
                calls[j] += 1
                if time.perf_counter() - t0 > budget:
                    break
            total[j] += time.perf_counter() - t0
    return [t / n for t, n in zip(total, calls, strict=True)], calls


def header():
    import arviz
    import numba
    import scipy
    import threadpoolctl

    import bnptree

    print(f"cores: {os.cpu_count()}  python {sys.version.split()[0]}  numpy {np.__version__}  "
          f"scipy {scipy.__version__}  numba {numba.__version__}  arviz {arviz.__version__}  "
          f"threadpoolctl {threadpoolctl.__version__}  bnptree {bnptree.__version__}")
    threads = {v: os.environ[v] for v in BLAS_THREADS if v in os.environ}
    blas = sorted({(p["internal_api"], p["num_threads"])
                   for p in threadpoolctl.threadpool_info() if p["user_api"] == "blas"})
    print("BLAS threads: " + (", ".join(f"{k}={v}" for k, v in threads.items()) or
                              "no variable set") + "; in use: "
          + ", ".join(f"{api} {n}" for api, n in blas)
          + " (bnptree.sample runs each chain with 1; docs/performance.md)")


def side_by_side(label, fn, repeat, budget=None, width=34, numpy_fn=None):
    """Time ``fn`` under the compiled and the numpy backend (or ``numpy_fn``, the numpy
    code it replaced); print both and the ratio."""
    from .core import backend

    fast = 1e3 * time_call(fn, repeat, budget)
    with backend.use("numpy"):
        slow = 1e3 * time_call(fn if numpy_fn is None else numpy_fn, max(2, repeat // 4),
                               budget)
    print(f"  {label:{width}s} {fast:10.3f} {slow:10.3f} {slow / fast:7.1f}x")
    return fast, slow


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

    # a structure move's cost depends on the pair or node it draws: means over many calls
    repeat, budget = 10 * repeat, 3.0
    print(f"\n{label}: per move (ms per call, the mean of up to {repeat} calls or "
          f"{budget:.0f} s)")
    print(f"  {'move':34s} {'compiled':>10s} {'numpy':>10s} {'ratio':>8s}")
    for move in kernel.moves:
        name = move.name
        if isinstance(move, bnptree.Sometimes):  # timed per call of the move it runs
            name = (move.move.name.replace("split-merge-", "")
                    + (f" s={move.move.n_scans}" if isinstance(move.move, SplitMergeBase)
                       else "") + f" ({move.probability:.0%} of sweeps)")
            move = move.move
        side_by_side(name, call(move), repeat, budget)
    side_by_side("every parameter move together", call(bnptree.parameter_kernel(model)),
                 repeat, budget)
    fast, slow = side_by_side(f"full sweep (K = {state.n_nodes})", call(kernel), repeat,
                              budget)
    print(f"  full default sweeps per second: {1e3 / fast:.0f} compiled, "
          f"{1e3 / slow:.0f} numpy")
    return fast


def kernel_table(model, data, state, repeat, rng):
    """Each compiled kernel against its oracle, on the arm's state."""
    from .core.prior import TreePrior
    from .core.vonmises import vonmises_sample
    from .engine.restricted import Restriction, restricted_scan
    from .models.stick2d import base, scan
    from .models.stick2d.fits import align_rotations
    from .models.stick2d.moves import Rotations

    print("\nkernels on the arm (ms per call)")
    print(f"  {'kernel':34s} {'compiled':>10s} {'numpy':>10s} {'ratio':>8s}")
    nodes = np.arange(1, state.n_nodes)
    B = 10 * state.n_nodes
    parent = state.theta[rng.integers(0, state.n_nodes, 32 * B)]
    kappa = np.full(10_000, 5.0)
    side_by_side("von Mises, 10^4 draws (numpy's own)", lambda: vonmises_sample(0.0, kappa, rng),
                 repeat, numpy_fn=lambda: rng.vonmises(0.0, kappa))
    side_by_side(f"theta chains (B = {32 * B}, F = {data.n_frames})",
                 lambda: base.sample_theta_chain(model, parent, rng), repeat)
    side_by_side("likelihood table (I x K)", lambda: model.log_lik_table(state, data),
                 repeat)
    drawn = model.sample_base(state, rng.integers(0, state.n_nodes, 10 * data.n_markers), rng)
    paired = {f: v.reshape((data.n_markers, 10) + v.shape[1:]) for f, v in drawn.items()}
    side_by_side("likelihood table, paired (I x 10)",
                 lambda: model.log_lik_table(state, data, paired, paired=True), repeat)
    counts = np.bincount(state.indicators, minlength=state.n_nodes)
    side_by_side("exact tree weights", lambda: TreePrior(1.0).reduced_weights(
        state.parents, counts), repeat)
    side_by_side(f"parameter scan ({nodes.size} nodes)",
                 lambda: scan.param_scan(model, state, data, nodes, None, rng), repeat)
    side_by_side(f"launch alignment ({nodes.size} nodes)",
                 lambda: align_rotations(model, state, data, nodes), repeat)
    pair = (int(nodes[0]), int(nodes[1]))
    owned = np.flatnonzero(np.isin(state.indicators, pair))
    anchors = np.array([np.flatnonzero(state.indicators == k)[0] for k in pair])
    rx = Restriction(nodes=pair, free=np.setdiff1d(owned, anchors), anchors=anchors)
    side_by_side(f"restricted scan (2 nodes, {rx.free.size} free)",
                 lambda: restricted_scan(model, state, data, rx, rng), repeat)
    side_by_side("rotations move", lambda: Rotations().step(state, model, data, rng), repeat)


WALK = os.path.join("data", "walks", "cmu_07_01.c3d")


def _walk_views():
    """The CMU walk's side view and 3-D markers (41 markers, 35 frames) when the shared data
    are here (``$BNPTREE_SHARED``, else ../shared), else None."""
    root = os.environ.get("BNPTREE_SHARED", os.path.join(os.getcwd(), "..", "shared"))
    path = os.path.join(root, WALK)
    if not os.path.exists(path):
        return None
    from .data import load

    try:
        return load(path, n_frames=35), load(path, n_frames=35, view="3d")
    except ValueError:  # no C3D reader installed
        return None


def three_d_table(repeat, rng) -> None:
    """The 3-D model beside the 2-D one on the walk (or, without the shared data, on
    walk-sized draws): its kernels against their oracles and the full sweep of each model on
    the same tree (the body parts' sticks under the root)."""
    import bnptree
    from bnptree.models.stick2d.fits import fit_sticks as fit_2d
    from bnptree.models.stick3d import StickFigure3DModel, base, scan, updates
    from bnptree.models.stick3d.fits import fit_sticks as fit_3d

    from .diagnostics import body_parts

    m2, m3 = bnptree.StickFigureModel.paper(), StickFigure3DModel.paper()
    views = _walk_views()
    if views is not None:
        d2, d3 = views
        parts = body_parts(d3.names)
        where = "the CMU walk, 41 markers x 35 frames"
    else:
        tree = (np.array([-1, 0, 0, 0, 0, 0, 0, 0]), np.repeat(np.arange(1, 8), 6)[:41])
        _, d2 = m2.sample_prior(41, 35, rng, tree=tree)
        _, d3 = m3.sample_prior(41, 35, rng, tree=tree)
        parts = tree[1]
        where = "walk-sized draws (I = 41, F = 35; the shared data are not here)"
    tree = (np.concatenate([[-1], np.zeros(int(parts.max()), dtype=int)]), parts)
    s2, s3 = fit_2d(m2, d2, *tree), fit_3d(m3, d3, *tree)
    for _ in range(3):  # parameter sweeps only: both states keep the parts' tree
        s2, _ = bnptree.parameter_kernel(m2).step(s2, m2, d2, rng)
        s3, _ = bnptree.parameter_kernel(m3).step(s3, m3, d3, rng)
    k2, k3 = m2.default_kernel(), m3.default_kernel()
    print(f"\n3-D model on {where} (ms per call)")
    print(f"  {'kernel or move':34s} {'compiled':>10s} {'numpy':>10s} {'ratio':>8s}")
    nodes = np.arange(1, s3.parents.size)
    side_by_side("rotation update (every site)",
                 lambda: updates.update_R(m3, s3, d3, rng), repeat)
    side_by_side("rotation chains (8 auxiliary sticks)",
                 lambda: base.sample_rotation_chain(m3, s3.R[np.zeros(8, dtype=int)], rng),
                 repeat)
    side_by_side("split-merge scan (every stick)",
                 lambda: scan.param_scan(m3, s3, d3, nodes, None, rng), repeat)
    sweep3, sweep2 = (lambda: k3.step(s3, m3, d3, rng)), (lambda: k2.step(s2, m2, d2, rng))
    side_by_side(f"3-D full sweep (K = {s3.n_nodes})", sweep3, repeat)
    side_by_side(f"2-D full sweep, side view (K = {s2.n_nodes})", sweep2, repeat)
    # a sweep's cost varies with the proposals it draws: the ratio from many sweeps of
    # each, in alternating rounds
    (f3, f2), (n3, n2) = interleaved([sweep3, sweep2], 2 if repeat < 10 else 6,
                                     0.1 if repeat < 10 else 1.0)
    print(f"  3-D sweep / 2-D sweep (compiled, {n3} and {n2} sweeps in alternating rounds): "
          f"{1e3 * f3:.2f} / {1e3 * f2:.2f} ms = {f3 / f2:.2f}")


def compile_cost(quick: bool) -> None:
    """Import and first full sweep in a fresh process: with an empty on-disk cache
    (compiling every kernel), then with the cache it left."""
    import subprocess
    import tempfile

    code = ("import time; t0 = time.perf_counter(); import numpy as np, bnptree; "
            "from bnptree.data import articulated_arm; d, _ = articulated_arm(); "
            "m = bnptree.StickFigureModel.paper(); r = np.random.default_rng(0); "
            "s = m.init_state(d, r, 'single'); k = bnptree.default_kernel(m); "
            "t1 = time.perf_counter(); [k.step(s, m, d, r) for _ in range(3)]; "
            "t2 = time.perf_counter(); k.step(s, m, d, r); t3 = time.perf_counter(); "
            "print(t1 - t0, t2 - t1 - 2 * (t3 - t2))")
    print("\ncompile cost (a fresh process; seconds)")
    with tempfile.TemporaryDirectory() as cache:
        runs = ([("warm cache", {})] if quick else
                [("empty cache", {"NUMBA_CACHE_DIR": cache}),
                 ("warm cache", {"NUMBA_CACHE_DIR": cache})])
        for label, extra in runs:
            out = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, **extra),
                                 capture_output=True, text=True, check=True).stdout.split()
            print(f"  {label:12s} import {float(out[0]):6.2f}   first sweep beyond a "
                  f"steady one {float(out[1]):6.2f}")
    print("  (bnptree.sample compiles or loads once in the parent before its worker "
          "processes fork)")
    if quick:
        return
    # the model's warm-up in one process, and as bnptree.sample runs it with two worker
    # processes (two shares compiled side by side), each from an empty cache
    setup = ("import time, numpy as np, bnptree; from bnptree.data import articulated_arm; "
             "d, _ = articulated_arm(); m = bnptree.StickFigureModel.paper(); "
             "t = time.perf_counter(); ")
    calls = {"warm-up, one process": "m.warm_up()",
             "sample(), 2 chains x 2 sweeps": ("bnptree.sample(m, d, draws=1, tune=1, "
                                               "chains=2, seed=0, progress=False)")}
    for label, call in calls.items():
        with tempfile.TemporaryDirectory() as cache:
            out = subprocess.run([sys.executable, "-c", setup + call
                                  + "; print(time.perf_counter() - t)"],
                                 env=dict(os.environ, NUMBA_CACHE_DIR=cache),
                                 capture_output=True, text=True, check=True).stdout.split()
        print(f"  empty cache  {label:32s} {float(out[-1]):6.2f}")


def sweep_ms(model, I, F, K, repeat, rng, budget, compare=False):
    """ms per full default sweep on a model draw of a K-stick chain (with ``compare``, also
    under the numpy backend: ``(compiled, numpy)``)."""
    import bnptree

    from .core import backend

    state, data = model.sample_prior(I, F, rng, tree=chain_tree(I, K))
    state = warmed_state(model, data, (state.parents, state.indicators), rng, 2)
    kernel = bnptree.default_kernel(model)
    fast = 1e3 * time_call(lambda: kernel.step(state, model, data, rng), repeat, budget)
    if not compare:
        return fast
    with backend.use("numpy"):
        return fast, 1e3 * time_call(lambda: kernel.step(state, model, data, rng), 2, budget)


def time_to_structure(model, data, truth, seed, max_sweeps, max_seconds, kernel=None):
    """Seconds (and sweeps) from the single-stick start until the true tree and segmentation
    are first reached, under ``kernel`` (default: the model's default kernel); (inf, None)
    when not within ``max_sweeps`` or ``max_seconds``."""
    import bnptree
    from bnptree.core.tree import canonical_form

    target = canonical_form(truth.parents, truth.indicators)
    rng = np.random.default_rng(seed)
    kernel = bnptree.default_kernel(model) if kernel is None else kernel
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
    model = bnptree.StickFigureModel.paper()
    rng = np.random.default_rng(0)
    repeat = 3 if quick else 20

    data, truth = articulated_arm()
    state = warmed_state(model, data, (truth.parents, truth.indicators), rng, 5)
    kernel_table(model, data, state, repeat, rng)
    per_move_table("arm (I = 32, F = 33)", model, data, state, repeat, rng)
    if not quick:
        g_state, g_data = model.sample_prior(58, 30, rng, tree=chain_tree(58, 10))
        g_state = warmed_state(model, g_data, (g_state.parents, g_state.indicators), rng, 3)
        per_move_table("giraffe size (I = 58, F = 30)", model, g_data, g_state, repeat, rng)
    three_d_table(repeat, rng)

    print("\nfull sweep against I x F (chain of 4 sticks)")
    sizes_I = [32, 64] if quick else [32, 128, 512, 2000]
    sizes_F = [30] if quick else [30, 100, 300]
    rows = []
    for F in sizes_F:
        for I in sizes_I:
            ms = sweep_ms(model, I, F, 4, 2 if quick else 5, rng, 20.0)
            rows.append((I, F, ms))
            print(f"  I = {I:5d}  F = {F:4d}  I*F = {I * F:7d}  {ms:10.2f} ms")
    fast, slow = sweep_ms(model, max(sizes_I), max(sizes_F), 4, 2 if quick else 5, rng,
                          20.0, compare=True)
    print(f"  I = {max(sizes_I)}, F = {max(sizes_F)} again: compiled {fast:.1f} ms, numpy "
          f"{slow:.1f} ms, {slow / fast:.1f}x")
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

    compile_cost(quick)

    print("\narm from the single-node start")
    seeds = [0] if quick else list(range(12))
    reached = [time_to_structure(model, data, truth, s, 30 if quick else 600,
                                 10 if quick else 60) for s in seeds]
    secs = np.array([r[0] for r in reached])
    for s, (sec, sweeps) in zip(seeds, reached, strict=True):
        print(f"  seed {s}: true 4-stick chain first reached after "
              + (f"{sec:.2f} s ({sweeps} sweeps)" if sweeps else "(not reached)"))
    print(f"  median seconds to the true structure: {np.median(secs):.2f} "
          f"({np.isfinite(secs).sum()} of {len(seeds)} seeds reached it)")
    draws, tune = (10, 5) if quick else (300, 300)
    import warnings

    rates = []
    for seed in [0] if quick else range(4):
        t0 = time.perf_counter()
        trace = bnptree.sample(model, data, draws=draws, tune=tune, chains=2, seed=seed,
                               progress=False)
        elapsed = time.perf_counter() - t0
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ess_lp = float(az.ess(np.asarray(trace.sample_stats["lp"])))
            ess_k = float(az.ess(np.asarray(trace.posterior["n_sticks"], dtype=float)))
        rates.append((ess_lp / elapsed, ess_k / elapsed))
        print(f"  seed {seed}: 2 chains x ({tune} + {draws}) sweeps in {elapsed:.1f} s: ESS/s "
              f"lp {ess_lp / elapsed:.2f}, n_sticks {ess_k / elapsed:.2f}")
    print(f"  median ESS/s over {len(rates)} seeds: lp {np.median([r[0] for r in rates]):.2f}, "
          f"n_sticks {np.median([r[1] for r in rates]):.2f} (a seed whose chains disagree, "
          f"one in a local mode, has an ESS near 1)")

    print("\nmemory")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"  peak resident memory of this process (largest case I = {max(sizes_I)}, "
          f"F = {max(sizes_F)}): {peak:.0f} MB")


if __name__ == "__main__":  # pragma: no cover
    main(quick="--quick" in sys.argv)
