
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


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
