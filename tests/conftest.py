import os

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

SHARED = os.path.join(os.path.dirname(__file__), "..", "..", "shared")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
