"""sample(): determinism across executors, dask, checkpoints, resume, SIGKILL, bad input."""

import concurrent.futures as cf
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from trace_checks import same

import bnptree
from bnptree import StickFigureModel, parameter_kernel
from bnptree.data import articulated_arm
from bnptree.engine.move import Move, MoveInfo


@pytest.fixture(scope="module")
def small():
    model = StickFigureModel.paper()
    _, data = model.sample_prior(6, 3, np.random.default_rng(5))
    return model, data


def run(small, **kw):
    model, data = small
    args = dict(draws=15, tune=3, chains=3, seed=11, progress=False)
    args.update(kw)
    return bnptree.sample(model, data, **args)


def test_the_default_start_is_the_models(small):
    """init=None: the model's DefaultStart (the 3-D model's rigid groups), else one stick."""
    from bnptree.engine.protocols import DefaultStart, implements

    model3 = bnptree.StickFigure3DModel.paper()
    _, data3 = model3.sample_prior(12, 4, np.random.default_rng(2))
    assert implements(model3, DefaultStart) and model3.default_start() == "rigid"
    assert not implements(small[0], DefaultStart)
    for model, data, default, other in ((model3, data3, "rigid", "single"),
                                        (*small, "single", "rigid")):
        lp = {init: np.asarray(bnptree.sample(
            model, data, draws=2, tune=0, chains=1, seed=3, init=init,
            progress=False).sample_stats["lp"]) for init in (None, default, other)}
        assert np.array_equal(lp[None], lp[default])
        assert not np.array_equal(lp[None], lp[other])


def test_same_seed_same_trace_whatever_the_executor(small):
    t1 = run(small, cores=1)
    t2 = run(small, cores=3)
    with cf.ThreadPoolExecutor(2) as ex:
        t3 = run(small, executor=ex)
    same(t1, t2)
    same(t1, t3)
    t4 = run(small, seed=12)
    assert not np.array_equal(t1.records[0].scalar["lp"], t4.records[0].scalar["lp"])
    # chains differ from each other
    assert not np.array_equal(t1.records[0].scalar["lp"], t1.records[1].scalar["lp"])


class _BlasThreads(Move):
    """Records the BLAS thread limit it runs under."""

    name = "blas-threads"
    seen: list = []

    def step(self, state, model, data, rng):
        from threadpoolctl import threadpool_info

        self.seen.append(max(p["num_threads"] for p in threadpool_info()
                             if p["user_api"] == "blas"))
        return state, MoveInfo.single(self.name, 1, 1)


def test_chains_run_with_one_blas_thread_by_default(small):
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=2, user_api="blas"):
        run(small, kernel=_BlasThreads(), chains=1, draws=2, tune=0)
        assert set(_BlasThreads.seen) == {1}
        _BlasThreads.seen.clear()
        run(small, kernel=_BlasThreads(), chains=1, draws=2, tune=0, blas_threads=None)
        assert set(_BlasThreads.seen) == {2}  # left as it was
    _BlasThreads.seen.clear()


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_draws(small):
    distributed = pytest.importorskip("distributed")
    local = run(small, cores=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = run(small, executor=client.get_executor())
    same(local, remote)


def test_resume_equals_an_uninterrupted_run(small, tmp_path):
    full = run(small, draws=20)
    store = str(tmp_path / "run")
    part = run(small, draws=8, checkpoint=store, checkpoint_every=3)
    assert part.n_draws == 8
    loaded = bnptree.load_trace(store)
    same(part, loaded)
    resumed = bnptree.resume(store, draws=20, progress=False)
    same(full, resumed)
    same(full, bnptree.load_trace(store))
    with pytest.raises(ValueError, match="already holds a run"):
        run(small, checkpoint=store)
    # asking for fewer draws than the store holds runs nothing and loses nothing
    again = bnptree.resume(store, draws=5, progress=False)
    same(full, again)


def test_sigkill_leaves_a_readable_store(tmp_path):
    store = str(tmp_path / "killed")
    script = textwrap.dedent(f"""
        import numpy as np, bnptree
        from bnptree.data import articulated_arm
        data, _ = articulated_arm()
        bnptree.sample(bnptree.StickFigureModel.paper(), data, draws=100000, tune=0, chains=2,
                       seed=3, progress=False, checkpoint={store!r}, checkpoint_every=5)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], start_new_session=True)
    try:
        deadline = time.time() + 120
        while time.time() < deadline:
            segs = [f for d in ("chain-000", "chain-001")
                    if os.path.isdir(os.path.join(store, d))
                    for f in os.listdir(os.path.join(store, d)) if f.endswith(".npz")]
            if len(segs) >= 6:
                break
            time.sleep(0.2)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    trace = bnptree.load_trace(store)
    assert trace.n_chains == 2
    for c, rec in enumerate(trace.records):
        folder = os.path.join(store, f"chain-{c:03d}")
        ends = sorted(int(f[6:15]) for f in os.listdir(folder) if f.endswith(".npz"))
        assert rec.n_draws == ends[-1] and rec.n_draws % 5 == 0
    assert trace.n_draws >= 5
    # and the killed run resumes
    resumed = bnptree.resume(store, draws=trace.n_draws + 5, progress=False)
    assert resumed.n_draws == trace.n_draws + 5


def test_arviz_export_groups_dims_and_dtypes(small, tmp_path):
    import arviz as az

    model, data = small
    data = data.with_mask(np.pad(np.ones((5, 3), bool), ((0, 1), (0, 0)),
                                 constant_values=True) & (np.arange(3) != 1))
    trace = bnptree.sample(model, data, draws=30, tune=2, chains=2, seed=4, progress=False)
    idata = trace.to_arviz(nodes=True)
    major = int(az.__version__.split(".")[0])
    post = idata.posterior if major < 1 else idata["posterior"]
    stats = idata.sample_stats if major < 1 else idata["sample_stats"]
    if major >= 1:
        import xarray as xr

        assert isinstance(idata, xr.DataTree)
    else:
        assert isinstance(idata, az.InferenceData)
    for v in ("n_sticks", "depth", "growth", "marker_length", "node_s_x", "node_T",
              "missing_predictive"):
        assert v in post
    assert post["n_sticks"].dims == ("chain", "draw")
    assert post["n_sticks"].dtype.kind == "i"
    assert post["node_T"].dims == ("chain", "draw", "node", "frame", "xy")
    assert post["marker_joint"].dims == ("chain", "draw", "marker", "frame", "xy")
    assert post["node_s_x"].dtype == np.float64
    assert {"lp", "accept_rotations", "accept_translations"} <= set(stats.data_vars)
    # padding: node entries beyond K are NaN
    K = post["n_sticks"].values
    ns = post["node_s_T"].values
    assert np.all(np.isnan(ns[..., -1][K < ns.shape[-1] - 1]))
    # missing predictive is NaN exactly where observed
    mp = post["missing_predictive"].values[0, 0]
    assert np.all(np.isnan(mp[data.mask]) ) and np.all(np.isfinite(mp[~data.mask]))
    post_ds = post.to_dataset() if major >= 1 else post
    stats_ds = stats.to_dataset() if major >= 1 else stats
    assert np.isfinite(float(az.rhat(stats_ds[["lp"]])["lp"]))
    ess = az.ess(post_ds[["growth", "lp"]] if "lp" in post_ds else post_ds[["node_s_T"]])
    assert float(np.nanmin(ess["node_s_T"].values)) > 0
    summ = az.summary(idata, var_names=["lp"], group="sample_stats")
    assert len(summ) >= 1
    # round trip through disk
    path = trace.to_netcdf(str(tmp_path / "trace.nc"))
    back = bnptree.sampling.read_netcdf(path)
    bpost = back.posterior if major < 1 else back["posterior"]
    np.testing.assert_array_equal(bpost["n_sticks"].values, post["n_sticks"].values)
    np.testing.assert_allclose(bpost["node_T"].values, post["node_T"].values, equal_nan=True)


def test_default_arviz_export_summarises_without_warnings(small):
    import warnings

    import arviz as az

    model, data = small
    trace = bnptree.sample(model, data, draws=30, tune=2, chains=2, seed=4, progress=False)
    idata = trace.to_arviz()
    major = int(az.__version__.split(".")[0])
    post = idata.posterior if major < 1 else idata["posterior"]
    # the NaN-padded, label-dependent node arrays only on request
    assert not [v for v in post.data_vars if v.startswith("node_")]
    assert "n_sticks" in post and "marker_length" in post and "indicators" not in post
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        summ = az.summary(idata, var_names=[v for v in post.data_vars
                                            if v not in ("n_sticks", "depth")])
    assert len(summ) >= data.n_markers


def test_map_state_and_exact_reconstruction(small):
    model, data = small
    trace = run(small)
    best = trace.map_state()
    lp = trace.sample_stats["lp"]
    K = trace.posterior["n_sticks"]
    values, counts = np.unique(K, return_counts=True)
    modal = values[np.argmax(counts)]
    # the highest log joint among the draws with the most frequent number of sticks
    assert best.n_nodes == modal
    assert model.log_joint(best, data) == pytest.approx(np.max(lp[K == modal]))
    overall = trace.map_state(n_sticks=None)
    assert model.log_joint(overall, data) == pytest.approx(np.nanmax(lp))
    for k in values:
        assert trace.map_state(n_sticks=int(k)).n_nodes == k
    with pytest.raises(ValueError, match="no post-warm-up draw has 99 sticks"):
        trace.map_state(n_sticks=99)
    with pytest.raises(ValueError, match="'modal', an integer or None"):
        trace.map_state(n_sticks="mode")
    st = trace.state(1, 4)
    assert model.log_joint(st, data) == pytest.approx(lp[1, 4])


def test_init_options(small):
    model, data = small
    t = run(small, init="prior", chains=1)
    assert t.n_draws == 15
    state = model.init_state(data, np.random.default_rng(0), "single")
    assert state.n_nodes == 1
    t2 = run(small, init=state, chains=1, tune=0)
    assert t2.records[0].n_draws == 15


@pytest.mark.parametrize("kw, message", [
    (dict(draws=0), "draws"), (dict(chains=0), "chains"), (dict(tune=-1), "tune"),
    (dict(kernel=42), "not a move"), (dict(init="random"), "init"),
    (dict(executor="pool"), "Executor"), (dict(checkpoint_every=0), "checkpoint_every"),
    (dict(blas_threads=0), "blas_threads"),
])
def test_bad_arguments_raise(small, kw, message):
    with pytest.raises(ValueError, match=message):
        run(small, **kw)


def test_sample_on_the_arm_runs_and_exports():
    data, _ = articulated_arm()
    model = StickFigureModel.paper()
    trace = bnptree.sample(model, data, kernel=parameter_kernel(model), draws=20, tune=5,
                           chains=2, seed=0, progress=False)
    assert trace.posterior["marker_joint"].shape == (2, 20, 32, 33, 2)
    rates = trace.acceptance_rates()
    assert rates["rotations"] > 0.5 and rates["translations"] == 1.0


def test_progress_in_a_log_is_a_few_plain_lines():
    import io

    from bnptree.sampling.progress import progress_bar

    log = io.StringIO()
    with progress_bar(200, "chain 0", stream=log) as bar:
        for t in range(200):
            bar.update(1)
            bar.set_postfix_str(f"K={t % 5}")
    lines = log.getvalue().splitlines()
    assert len(lines) == 10 and "\r" not in log.getvalue()
    assert lines[0].startswith("chain 0: 20/200 (10%)") and "s left" in lines[0]
    assert lines[-1].startswith("chain 0: 200/200 (100%)") and "about 0 s left" in lines[-1]
    # a resumed run counts from where it stands
    log = io.StringIO()
    with progress_bar(100, "chain 1", stream=log, initial=50) as bar:
        bar.update(50)
    assert log.getvalue().splitlines()[-1].startswith("chain 1: 100/100")


def test_sampling_with_progress_into_a_pipe(tmp_path):
    script = ("import numpy as np, bnptree\n"
              "m = bnptree.StickFigureModel.paper()\n"
              "_, d = m.sample_prior(5, 3, np.random.default_rng(0))\n"
              "bnptree.sample(m, d, kernel=bnptree.parameter_kernel(m), draws=20, tune=0,"
              " chains=1, seed=0, progress=True)\n")
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    progress = [ln for ln in r.stderr.splitlines() if ln.startswith("chain 0:")]
    assert len(progress) == 10 and "\r" not in r.stderr


def test_learned_scales_are_held_for_the_first_half_of_the_warm_up(tmp_path):
    # the stick model's warmup_kernel (StagedWarmUp): without the scales move for tune // 2
    # sweeps, then the default kernel; an explicit kernel runs as given from the start
    model = StickFigureModel.paper(scale_prior=(2.0, 2.0))
    data, _ = articulated_arm(seed=0)
    args = dict(draws=3, tune=8, chains=1, seed=1, progress=False)
    rec = bnptree.sample(model, data, checkpoint=str(tmp_path / "run"), **args).records[0]
    omega = rec.scalar["omega"]
    scales = rec.move_names.index("scales")
    assert np.all(omega[:4] == omega[0]) and np.all(rec.counts[:4, scales, 0] == 0)
    assert np.all(omega[4:] != omega[0]) and np.all(rec.counts[4:, scales, 0] == 2)
    given = bnptree.sample(model, data, model.default_kernel(), **args).records[0]
    assert given.scalar["omega"][0] != omega[0]
    # resuming keeps the staged warm-up: the same draws as an uninterrupted longer run
    resumed = bnptree.resume(str(tmp_path / "run"), draws=5, progress=False)
    longer = bnptree.sample(model, data, **dict(args, draws=5))
    same(resumed, longer)
    # the paper's model has no staged warm-up
    assert StickFigureModel.paper().warmup_kernel() is None


class _LoggedWarmUp(StickFigureModel):
    """The stick model, writing each warm-up call's process and share to a file."""

    log = None

    def warm_up(self, part=0, parts=1):
        with open(self.log, "a") as f:
            f.write(f"{os.getpid()} {part} {parts}\n")
        super().warm_up(part, parts)


def test_two_shares_of_the_warm_up_compile_in_two_processes(small, tmp_path):
    """With two worker processes, a helper compiles the warm-up's second share while the
    sampler compiles the first, then the sampler loads all (docs/performance.md); the draws
    are those of a run without the helper."""
    _, data = small
    model = _LoggedWarmUp.paper()
    model.log = str(tmp_path / "calls")
    trace = bnptree.sample(model, data, draws=3, tune=2, chains=2, cores=2, seed=4,
                           progress=False)
    calls = [line.split() for line in open(model.log).read().splitlines()]
    me = str(os.getpid())
    assert sorted(c[1:] for c in calls) == [["0", "1"], ["0", "2"], ["1", "2"]]
    assert [c[1:] for c in calls if c[0] == me] == [["0", "2"], ["0", "1"]]
    assert [c[0] for c in calls if c[1:] == ["1", "2"]] != [me]  # another process
    same(trace, bnptree.sample(small[0], data, draws=3, tune=2, chains=2, cores=1, seed=4,
                               progress=False))


def test_warm_up_shares_partition_the_steps():
    from bnptree.core.backend import run_share

    done = []
    steps = [(c, lambda i=i: done.append(i)) for i, c in enumerate([8.0, 1.0, 2.0, 3.0, 2.5])]
    shares = []
    for part in range(2):
        done.clear()
        run_share(steps, part, 2)
        shares.append(list(done))
    assert shares == [[0], [1, 2, 3, 4]]  # the costliest alone, in the steps' order
    done.clear()
    run_share(steps)
    assert done == [0, 1, 2, 3, 4]
    for part, parts in [(2, 2), (-1, 2), (0, 0), (0.5, 2)]:
        with pytest.raises(ValueError, match="part must be"):
            run_share(steps, part, parts)
