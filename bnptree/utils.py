"""Small shared helpers (progress bars, argument checks)."""

from __future__ import annotations

import contextlib
import sys

import numpy as np

__all__ = ["check_int", "progress_bar"]


def check_int(name: str, value, minimum: int = 1) -> int:
    """``value`` as an int, or a ValueError naming ``name`` unless it is an integer >=
    ``minimum``."""
    if not isinstance(value, int | np.integer) or value < minimum:
        what = {0: "a non-negative integer", 1: "a positive integer"}.get(
            minimum, f"an integer >= {minimum}")
        raise ValueError(f"{name} must be {what}, got {value!r}")
    return int(value)


class _NullBar:
    def update(self, n: int = 1) -> None:
        pass

    def set_postfix_str(self, s: str, refresh: bool = True) -> None:
        pass


@contextlib.contextmanager
def progress_bar(total: int, desc: str, enabled: bool = True, position: int = 0):
    """A tqdm progress bar on stderr, or a no-op bar when disabled."""
    if not enabled:
        yield _NullBar()
        return
    from tqdm.auto import tqdm

    bar = tqdm(total=total, desc=desc, position=position, file=sys.stderr, leave=True,
               dynamic_ncols=True, mininterval=0.5)
    try:
        yield bar
    finally:
        bar.close()
