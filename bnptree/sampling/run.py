"""Running chains: ``sample``, ``resume``; seeds, parallel executors, progress, checkpoints.

Each chain gets an independent child seed from ``numpy.random.SeedSequence(seed).spawn``, and
its whole run depends only on that seed, so results are identical whatever executor or number
of processes runs the chains, and after an interrupted run is resumed from its checkpoint
(the store keeps every chain's generator state).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import inspect
import multiprocessing
import os

import numpy as np

from ..core import backend
from ..core.checks import check_int
from ..engine.exchange import Ladder, swap_step
from ..engine.kernel import as_move
from ..engine.move import MoveInfo
from ..engine.protocols import (
    Compiled,
    DefaultStart,
    Observations,
    StagedWarmUp,
    TreeModel,
    implements,
)
from ..engine.schedule import default_kernel
from .progress import progress_bar
from .record import ChainRecord, RecordBuilder
from .store import read_chain, read_run, segment_path, write_run
from .trace import Trace

__all__ = ["resume", "sample"]

INITS = ("prior", "rigid", "single")


@dataclasses.dataclass(kw_only=True)
class _ChainJob:
    """Everything one chain's run needs (picklable, for process pools)."""

    chain: int
    model: object
    data: object
    kernel: object
    total: int  # tune + draws
    tune: int
    start: int  # draws already done
    state: object  # the state to continue from (None: initialise)
    init: object
    rng_state: dict
    checkpoint: str | None
    every: int
    progress: bool
    blas_threads: int | None = 1
    warmup: object = None  # the kernel of the first tune // 2 sweeps (None: ``kernel``)
    ladder: object = None  # replica exchange: the rungs (None: one state per chain)
    replicas: list | None = None  # the hot rungs' states to continue from


def _initial_state(model, data, init, rng):
    if isinstance(init, str):
        if init not in INITS:
            raise ValueError(f"init must be one of {INITS} or a state, got {init!r}")
        return model.init_state(data, rng, init)
    if not isinstance(init, model.state_class):
        raise ValueError(f"init must be one of {INITS} or a state, got {type(init)!r}")
    return init


def _run_chain(job: _ChainJob):
    """Run one chain from ``job.start`` to ``job.total`` draws; returns its ChainRecord."""
    model, data, kernel = job.model, job.data, job.kernel
    rng = np.random.default_rng()
    rng.bit_generator.state = job.rng_state
    state = job.state
    if state is None:
        state = _initial_state(model, data, job.init, rng)
    ladder = job.ladder
    hot = []
    if ladder is not None:  # every hot rung starts where the cold one does
        hot = job.replicas if job.replicas is not None else [
            model.retemper(state, float(b))[0] for b in ladder.betas[1:]]
    builder = RecordBuilder(job.chain, model)
    parts = []
    with _blas_limit(job.blas_threads), progress_bar(
            job.total, f"chain {job.chain}", enabled=job.progress, position=job.chain,
            initial=job.start) as bar:
        for t in range(job.start, job.total):
            move = job.warmup if job.warmup is not None and t < job.tune // 2 else kernel
            state, info = move.step(state, model, data, rng)
            if ladder is not None:
                state, hot, info = _exchange(ladder, move, state, hot, data, rng, t, info)
            lp = model.log_joint(state, data)
            loglik = float(np.sum(model.log_lik_data(state, data)))
            builder.add(state, lp, loglik, info, warmup=t < job.tune)
            bar.update(1)
            if job.progress and (t % 10 == 0 or t + 1 == job.total):
                bar.set_postfix_str(f"K={state.parents.size - 1} lp={lp:.1f}")
            if job.checkpoint and ((t + 1) % job.every == 0 or t + 1 == job.total):
                rec = builder.build(rng.bit_generator.state, hot)
                rec.save(segment_path(job.checkpoint, job.chain, t + 1))
                parts.append(rec)
    if len(builder):
        parts.append(builder.build(rng.bit_generator.state, hot))
    return ChainRecord.concat(parts) if parts else None


def _exchange(ladder, move, state, hot, data, rng, t, info):
    """One replica-exchange step after the cold rung's: every hot rung stepped by ``move``
    under its tempered model, then swaps of adjacent rungs (even pairs at even t); the
    cold rung's info with the swaps' counts (``exchange.i-j``)."""
    hot = [move.step(s, m, data, rng)[0] for s, m in zip(hot, ladder.models[1:], strict=True)]
    states, x = swap_step(ladder, [state, *hot], data, rng, parity=t)
    counts = {f"{r}-{r + 1}": (int(x.proposed[r]), int(x.accepted[r]))
              for r in range(x.proposed.size) if x.proposed[r]}
    return states[0], states[1:], info.merge(MoveInfo.of("exchange", counts))


def _blas_limit(threads):
    """At most ``threads`` BLAS threads while a chain runs (None: the library's setting).
    The sampler's matrices are small, and threads of several chains contend for the cores."""
    if threads is None:
        return contextlib.nullcontext()
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=threads, user_api="blas")


def _warm_up(job, ctx=None) -> None:
    """Before the workers fork, compile the kernels once (or load them from numba's on-disk
    cache), so that every worker inherits them: the model's own warm-up (:class:`Compiled`),
    with a forked helper process (``ctx``) compiling the second of two shares into the
    cache meanwhile when the model's warm-up takes shares; or else one sweep of ``job``'s
    kernel from its start on a scratch Generator. The chains' own generators are not
    touched."""
    if isinstance(job.model, Compiled):
        if ctx is not None and _takes_shares(job.model.warm_up):
            helper = ctx.Process(target=job.model.warm_up, args=(1, 2), daemon=True)
            helper.start()
            job.model.warm_up(0, 2)
            helper.join()  # (had it failed, the call below compiles what it left)
        job.model.warm_up()  # loads the helper's share from the cache
        return
    rng = np.random.default_rng(0)
    state = job.state if job.state is not None else _initial_state(job.model, job.data,
                                                                   job.init, rng)
    with _blas_limit(job.blas_threads):
        job.kernel.step(state, job.model, job.data, rng)


def _takes_shares(warm_up) -> bool:
    """Whether a model's ``warm_up`` takes ``(part, parts)`` (:class:`Compiled`)."""
    try:
        inspect.signature(warm_up).bind(1, 2)
    except (TypeError, ValueError):
        return False
    return True


def _run(jobs, executor, cores):
    if executor is not None:
        if not isinstance(executor, cf.Executor):
            raise ValueError(f"executor must be a concurrent.futures.Executor, got "
                             f"{type(executor)!r}")
        return list(executor.map(_run_chain, jobs))
    n = len(jobs) if cores is None else min(cores, len(jobs))
    if n <= 1:
        return [_run_chain(j) for j in jobs]
    # fork where the platform has it: scripts need no ``if __name__ == "__main__"`` guard and
    # user-defined moves need not be importable (OpenBLAS and numpy are fork-safe). Pass an
    # executor built on another start method to avoid fork.
    ctx = (multiprocessing.get_context("fork")
           if "fork" in multiprocessing.get_all_start_methods() else None)
    if ctx is not None and backend.compiled():
        _warm_up(jobs[0], ctx)
    with cf.ProcessPoolExecutor(max_workers=n, mp_context=ctx) as pool:
        return list(pool.map(_run_chain, jobs))


def sample(model, data, kernel=None, *, draws: int = 1000, tune: int = 200, chains: int = 4,
           seed=None, init=None, progress: bool = True, checkpoint: str | None = None,
           executor=None, cores: int | None = None, checkpoint_every: int = 50,
           blas_threads: int | None = 1, ladder: Ladder | None = None) -> Trace:
    """Run MCMC chains and return a :class:`~bnptree.trace.Trace`.

    Parameters
    ----------
    model
        A model (e.g. :class:`~bnptree.StickFigureModel`).
    data : MarkerData
        The observations.
    kernel : move, optional
        Any move or combinator (default: ``default_kernel(model)``, after the model's
        ``warmup_kernel()`` for the first half of the warm-up when it has one,
        :class:`~bnptree.engine.protocols.StagedWarmUp`).
    draws, tune : int
        Kept draws per chain, and warm-up draws before them (kept in the store, flagged).
    chains : int
        Number of independent chains.
    seed : int or SeedSequence, optional
        Reproduces the run exactly; each chain gets ``SeedSequence(seed).spawn(chains)[c]``.
    init : {"single", "rigid", "prior"}, state or None
        ``"single"``: one stick holding every marker, fitted to them; ``"rigid"`` (stick
        models): sticks fitted to groups of markers that keep their distances, a different
        number of groups per chain (docs/sampling.md); ``"prior"``: a draw from the prior;
        or a given state (used for every chain). None: the model's default start
        (:class:`~bnptree.engine.protocols.DefaultStart`; ``"rigid"`` for the 3-D stick
        model), else ``"single"``.
    progress : bool
        A progress bar per chain (sticks, log joint, acceptance rates).
    checkpoint : str, optional
        A directory: every ``checkpoint_every`` draws each chain appends its new draws and
        its generator state atomically. ``resume(path, draws=...)`` continues the run.
    executor : concurrent.futures.Executor, optional
        Runs the chains (e.g. ``dask.distributed.Client.get_executor()``); default: a process
        pool of ``cores`` processes (all chains in parallel), or in-process for one chain.
    blas_threads : int or None
        BLAS threads per chain while it runs (threadpoolctl; docs/performance.md); None
        leaves them as the BLAS library set them.
    ladder : Ladder, optional
        Replica exchange (:func:`bnptree.engine.exchange.geometric_ladder`, built for this
        ``model``): each chain also runs one tempered state per hot rung, stepped by the same
        kernel under that rung's model, and adjacent rungs swap states after every sweep
        (docs/sampling.md). The trace holds the cold rung's draws, which target the model's
        posterior; swap counts appear as ``exchange.i-j`` moves. Costs a sweep per rung.

    Examples
    --------
    >>> import bnptree
    >>> from bnptree.data import articulated_arm
    >>> data, _ = articulated_arm()
    >>> trace = bnptree.sample(bnptree.StickFigureModel(), data, draws=20, tune=5, chains=2,
    ...                        seed=0, progress=False)
    >>> trace.posterior["n_sticks"].shape
    (2, 20)
    """
    draws = check_int("draws", draws)
    tune = check_int("tune", tune, 0)
    chains = check_int("chains", chains)
    every = check_int("checkpoint_every", checkpoint_every)
    if cores is not None:
        cores = check_int("cores", cores)
    if blas_threads is not None:
        blas_threads = check_int("blas_threads", blas_threads)
    if not isinstance(model, TreeModel):
        raise ValueError(f"{type(model).__name__} does not implement the TreeModel protocol "
                         "(docs/models.md lists what a model provides)")
    if not isinstance(data, Observations):
        raise ValueError(f"data must be MarkerData (or the model's data type), got "
                         f"{type(data)!r}")
    warmup = None
    if kernel is None and isinstance(model, StagedWarmUp):
        warmup = model.warmup_kernel()
    kernel = default_kernel(model) if kernel is None else as_move(kernel)
    if ladder is not None and not (isinstance(ladder, Ladder) and ladder.models
                                   and ladder.models[0] is model):
        raise ValueError("ladder must be a Ladder built for this model "
                         "(bnptree.engine.exchange.geometric_ladder(model, n_rungs, beta_min))")
    if init is None:
        init = model.default_start() if implements(model, DefaultStart) else "single"
    if not isinstance(init, str):
        _initial_state(model, data, init, None)
    elif init not in INITS:
        raise ValueError(f"init must be one of {INITS} or a state, got {init!r}")
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    children = ss.spawn(chains)
    settings = {"draws": draws, "tune": tune, "chains": chains, "entropy": ss.entropy,
                "checkpoint_every": every}
    if checkpoint is not None:
        if os.path.exists(os.path.join(checkpoint, "run.pkl")):
            raise ValueError(f"{checkpoint} already holds a run; use bnptree.resume() or "
                             "choose another directory")
        write_run(checkpoint, {"model": model, "data": data, "kernel": kernel,
                               "warmup": warmup, "init": init, "ladder": ladder,
                               "settings": settings, "children": children,
                               "state_class": (model.state_class.__module__,
                                               model.state_class.__qualname__)})
    jobs = [_ChainJob(chain=c, model=model, data=data, kernel=kernel, total=tune + draws,
                      tune=tune, start=0, state=None, init=init,
                      rng_state=np.random.default_rng(children[c]).bit_generator.state,
                      checkpoint=checkpoint, every=every, progress=progress,
                      blas_threads=blas_threads, warmup=warmup, ladder=ladder)
            for c in range(chains)]
    records = _run(jobs, executor, cores)
    return Trace(records, model, data, model.state_class, settings)


def resume(path: str, draws: int, *, progress: bool = True, executor=None,
           cores: int | None = None, blas_threads: int | None = 1) -> Trace:
    """Continue the run stored at ``path`` until every chain has ``draws`` kept draws.

    The result equals, bit for bit, an uninterrupted run of ``draws`` draws with the same
    seed. Chains that already have that many draws are left as they are. ``executor``,
    ``cores`` and ``blas_threads`` are as in :func:`sample`.
    """
    import importlib

    draws = check_int("draws", draws)
    if blas_threads is not None:
        blas_threads = check_int("blas_threads", blas_threads)
    run = read_run(path)
    st = run["settings"]
    module, name = run["state_class"]
    state_class = getattr(importlib.import_module(module), name)
    total = st["tune"] + draws
    jobs, have = [], []
    for c in range(st["chains"]):
        rec = read_chain(path, c)
        done = 0 if rec is None else rec.n_draws
        replicas = None
        if rec is None:
            rng_state = np.random.default_rng(run["children"][c]).bit_generator.state
            state = None
        else:
            rng_state = rec.rng_state
            state = state_class(**rec.state_fields(rec.n_draws - 1))
            if run.get("ladder") is not None:
                replicas = rec.replica_states(state_class)
        have.append(rec)
        # a chain that already has enough draws (e.g. it ran ahead before a kill) is kept
        jobs.append(_ChainJob(chain=c, model=run["model"], data=run["data"],
                              kernel=run["kernel"], total=max(total, done), tune=st["tune"],
                              start=done, state=state, init=run["init"], rng_state=rng_state,
                              checkpoint=path, every=st["checkpoint_every"],
                              progress=progress, blas_threads=blas_threads,
                              warmup=run.get("warmup"), ladder=run.get("ladder"),
                              replicas=replicas))
    todo = [j for j in jobs if j.start < j.total]
    new = dict(zip([j.chain for j in todo], _run(todo, executor, cores), strict=True))
    records = []
    for c, old in enumerate(have):
        parts = [r for r in (old, new.get(c)) if r is not None]
        records.append(ChainRecord.concat(parts))
    settings = dict(st, draws=max(draws, st["draws"]))
    run["settings"] = settings
    write_run(path, run)
    return Trace(records, run["model"], run["data"], state_class, settings)
