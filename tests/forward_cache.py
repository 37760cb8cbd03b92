"""Geweke tests that share their forward draws: tests of several moves against one joint
(same model, size, seed, tree and mask) draw the forward half once per worker process."""

import numpy as np

from bnptree.diagnostics import geweke_forward, geweke_test

_FORWARD = {}
_FORWARD_ARGS = ("n_markers", "n_frames", "n_forward", "seed", "tree", "mask", "statistics",
                 "second_moments")


def _hashable(v):
    if isinstance(v, tuple | list):
        return tuple(_hashable(a) for a in v)
    return np.asarray(v).tobytes() if isinstance(v, np.ndarray) else v


def shared_geweke_test(model, move, **kw):
    """:func:`geweke_test` with the forward draws computed once for each joint (the same
    result as without sharing; the library checks that the draws fit the test)."""
    fkw = {k: kw[k] for k in _FORWARD_ARGS if k in kw}
    key = (type(model), repr(model)) + tuple((k, _hashable(v)) for k, v in sorted(fkw.items()))
    if key not in _FORWARD:
        _FORWARD[key] = geweke_forward(model, **fkw)
    return geweke_test(model, move, forward=_FORWARD[key], **kw)
