"""A clear error where a translation's conditional is beyond double precision (both stick
models; docs/model.md section 6)."""

from __future__ import annotations

import contextlib

import numpy as np

__all__ = ["positive_definite"]


@contextlib.contextmanager
def positive_definite(state):
    """Turn LAPACK's "not positive definite" in a translation draw into a FloatingPointError
    that says why: the Gaussian conditional of a joint's translations has precision ``s_T``
    plus terms in the markers' noise precisions ``s_x``; where ``s_x`` exceeds ``s_T`` by
    more than double precision resolves (about 1e15), the matrix's factorisation cancels to
    nothing. Scales drawn from a vague scale prior can do that (``sample_prior`` of a model
    with the default ``scale_prior``)."""
    try:
        yield
    except np.linalg.LinAlgError as exc:
        s_x = np.asarray(state.s_x, dtype=float)[1:]
        s_T = np.asarray(state.s_T, dtype=float)
        raise FloatingPointError(
            f"a translation's conditional precision is not positive definite in double "
            f"precision ({exc}): the noise precisions s_x (up to {np.nanmax(s_x):.3g} here) "
            f"exceed the joint precisions s_T (down to {np.nanmin(s_T):.3g}) by more than "
            f"about 1e15, as scales drawn from a vague scale prior can make them; give the "
            f"model a proper scale_prior, or start the chain from the data") from exc
