"""Where the hot loops run: compiled kernels (``"numba"``, the default) or the numpy code
they replace (``"numpy"``), which stays as their test oracle and gives the same draws from
the same seed up to rounding. Chosen per process by the environment variable
``BNPTREE_BACKEND``, or for a block of code with :func:`use`."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from .rng_handle import handle

__all__ = ["BACKENDS", "compiled", "fields", "frozen", "generator", "get", "ints", "run_share",
           "use"]

BACKENDS = ("numba", "numpy")


def _checked(name) -> str:
    if name not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {name!r}")
    return name


_current = _checked(os.environ.get("BNPTREE_BACKEND", "numba"))


def get() -> str:
    """The backend in use."""
    return _current


def compiled() -> bool:
    """True when the compiled kernels are in use."""
    return _current == "numba"


@contextmanager
def use(name: str) -> Iterator[None]:
    """Run a block with the given backend, restoring the previous one after it."""
    global _current
    previous, _current = _current, _checked(name)
    try:
        yield
    finally:
        _current = previous


# stands in for the Generator of a kernel evaluating a density it is given (nothing is
# drawn from it then: numba needs a Generator's type where the caller passed None)
_NO_DRAWS = np.random.default_rng(0)


def generator(rng):
    """``rng`` for a kernel's Generator argument: its handle (:mod:`.rng_handle`, cheaper
    to pass than the Generator), with a stand-in for None."""
    return handle(_NO_DRAWS if rng is None else rng)


def frozen(a, dtype=float) -> np.ndarray:
    """``a`` as a C-contiguous read-only array of ``dtype`` (a view where it already is
    one): kernels get their data arrays in one memory layout and flag, so each compiles
    once, not once per variant."""
    if (isinstance(a, np.ndarray) and a.dtype == dtype and a.flags.c_contiguous
            and not a.flags.writeable):
        return a  # already frozen (the data's arrays are made so once)
    v = np.ascontiguousarray(a, dtype=dtype).view()
    v.flags.writeable = False
    return v


def fields(source, names) -> tuple:
    """``source``'s attributes ``names`` as C-contiguous float64 arrays (a kernel's state
    arguments)."""
    return tuple([np.ascontiguousarray(getattr(source, f), dtype=float) for f in names])


def ints(*arrays) -> tuple:
    """The arrays as C-contiguous writeable int64 arrays (a kernel's labels and indices; a
    read-only one is copied, so that kernels compile for one array type)."""
    out = []
    for a in arrays:
        v = np.ascontiguousarray(a, dtype=np.int64)
        out.append(v if v.flags.writeable else v.copy())
    return tuple(out)


def run_share(steps, part: int = 0, parts: int = 1) -> None:
    """Call share ``part`` of ``parts`` of ``steps``, a sequence of ``(cost, call)``: the
    costliest first, each to the share with the least cost so far (so that processes
    compiling different shares at once finish together); all of them when ``parts`` is 1."""
    if not (isinstance(parts, int) and isinstance(part, int) and 0 <= part < parts):
        raise ValueError(f"part must be in 0..parts - 1, got part={part!r}, parts={parts!r}")
    load = [0.0] * parts
    mine = []
    for i in sorted(range(len(steps)), key=lambda i: -steps[i][0]):
        j = load.index(min(load))
        load[j] += steps[i][0]
        if j == part:
            mine.append(i)
    for i in sorted(mine):
        steps[i][1]()
