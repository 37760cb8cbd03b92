"""What the sampling tests compare: two traces draw for draw."""

import numpy as np


def same(t1, t2):
    """The two traces hold the same draws, bit for bit, and the same move counts."""
    assert t1.n_chains == t2.n_chains and t1.n_draws == t2.n_draws
    for r1, r2 in zip(t1.records, t2.records, strict=True):
        np.testing.assert_array_equal(r1.n_nodes, r2.n_nodes)
        for group in ("node", "datum", "scalar"):
            a, b = getattr(r1, group), getattr(r2, group)
            assert a.keys() == b.keys()
            for k in a:
                np.testing.assert_array_equal(a[k], b[k], err_msg=k)
        np.testing.assert_array_equal(r1.counts, r2.counts)
