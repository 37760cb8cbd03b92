
import multiprocessing

import matplotlib
import numpy as np
import pytest
from threadpoolctl import threadpool_limits

matplotlib.use("Agg")

# one BLAS thread per test worker: the suite runs two workers on two cores, and the tests'
# matrices are small (bnptree.sample sets the same for its chains; docs/performance.md)
threadpool_limits(limits=1, user_api="blas")


def pytest_configure(config):
    """With test workers (``-n``), compile the models' kernels into numba's on-disk cache
    before the workers start, in two processes at once, so that the workers load them
    instead of each compiling every kernel it meets first (docs/performance.md)."""
    if hasattr(config, "workerinput") or not config.getoption("numprocesses", None):
        return
    from bnptree.core import backend

    if not backend.compiled() or "fork" not in multiprocessing.get_all_start_methods():
        return
    helper = multiprocessing.get_context("fork").Process(target=_compile_share, args=(1,))
    helper.start()
    _compile_share(0)
    helper.join()


def _compile_share(part: int) -> None:
    """Share ``part`` of two: the 2-D model's and the other share of the 3-D model's (each
    model's costliest kernel falls in its share 0, so the two processes finish together)."""
    from bnptree import StickFigure3DModel, StickFigureModel

    StickFigureModel().warm_up(part, 2)
    StickFigure3DModel().warm_up(1 - part, 2)


def pytest_collection_modifyitems(config, items):
    """Under test workers (``-n``), order the tests for the work-stealing scheduler, which
    hands each of N workers a contiguous 1/N of the list and, once a worker runs dry, moves
    the tail of another's queue to it: the slow tests dealt in turn to the N parts, each part
    starting with its slow tests and ending with its quick ones, so that the work stolen at
    the end is quick and the workers finish together. Every worker computes the same order
    from the same collection; without workers the order is the files'."""
    n = _workers(config)
    if n < 2:
        return
    slow = [item for item in items if item.get_closest_marker("slow")]
    quick = [item for item in items if not item.get_closest_marker("slow")]
    items[:] = [item for part in range(n) for item in slow[part::n] + quick[part::n]]


def _workers(config) -> int:
    """The number of test workers (0 without ``-n``)."""
    if hasattr(config, "workerinput"):
        return int(config.workerinput["workercount"])
    return int(config.getoption("numprocesses", None) or 0)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
