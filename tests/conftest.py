
import matplotlib
import numpy as np
import pytest
from threadpoolctl import threadpool_limits

matplotlib.use("Agg")

# one BLAS thread per test worker: the suite runs two workers on two cores, and the tests'
# matrices are small (bnptree.sample sets the same for its chains; docs/performance.md)
threadpool_limits(limits=1, user_api="blas")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
