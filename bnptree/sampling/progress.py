"""Progress of running chains: a tqdm bar on a terminal; elsewhere (a log file, a pipe, a
notebook's captured output) one compact line at every tenth of the run, with the time
elapsed and an estimate of the time left; or nothing."""

from __future__ import annotations

import contextlib
import sys
import time

__all__ = ["progress_bar"]


class _NullBar:
    def update(self, n: int = 1) -> None:
        pass

    def set_postfix_str(self, s: str, refresh: bool = True) -> None:
        pass


class _LineBar:
    """Writes ``desc: n/total (pct), elapsed, about T left; postfix`` at each tenth."""

    def __init__(self, total: int, desc: str, stream, initial: int = 0, steps: int = 10):
        self.total, self.desc, self.stream = max(int(total), 1), desc, stream
        self.n = self.start = int(initial)
        self.t0 = time.perf_counter()
        self.marks = [round(self.total * k / steps) for k in range(1, steps + 1)]
        self.postfix = ""

    def update(self, n: int = 1) -> None:
        before, self.n = self.n, self.n + n
        if any(before < m <= self.n for m in self.marks):
            self._write()

    def set_postfix_str(self, s: str, refresh: bool = True) -> None:
        self.postfix = s

    def _write(self) -> None:
        elapsed = time.perf_counter() - self.t0
        done = self.n - self.start
        left = elapsed / done * (self.total - self.n) if done > 0 else float("nan")
        text = (f"{self.desc}: {self.n}/{self.total} ({100 * self.n / self.total:.0f}%), "
                f"{elapsed:.1f} s, about {left:.0f} s left")
        if self.postfix:
            text += f"; {self.postfix}"
        print(text, file=self.stream, flush=True)


@contextlib.contextmanager
def progress_bar(total: int, desc: str, enabled: bool = True, position: int = 0,
                 stream=None, initial: int = 0):
    """A tqdm bar on ``stream`` (default stderr) when it is a terminal, compact lines when it
    is not, or a no-op bar when disabled; ``initial`` steps are already done (a resumed
    run)."""
    stream = sys.stderr if stream is None else stream
    if not enabled:
        yield _NullBar()
        return
    if not (hasattr(stream, "isatty") and stream.isatty()):
        yield _LineBar(total, desc, stream, initial)
        return
    from tqdm.auto import tqdm

    bar = tqdm(total=total, desc=desc, position=position, file=stream, leave=True,
               dynamic_ncols=True, mininterval=0.5, initial=initial)
    try:
        yield bar
    finally:
        bar.close()
