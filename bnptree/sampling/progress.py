"""Progress bars for running chains (tqdm on stderr, or nothing)."""

from __future__ import annotations

import contextlib
import sys

__all__ = ["progress_bar"]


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
