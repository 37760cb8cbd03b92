"""What a move is: ``step(state, model, data, rng) -> (state, MoveInfo)``.

``MoveInfo`` counts proposals and acceptances per named move, so combinators can merge the
counts of the moves they run and every move's acceptance rate reaches the trace.
``metropolis_accept`` is the one Metropolis-Hastings test every proposal move uses.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np

__all__ = ["Move", "MoveInfo", "metropolis_accept"]


@dataclasses.dataclass(frozen=True)
class MoveInfo:
    """Proposal and acceptance counts, keyed by move name: ``{name: (proposed, accepted)}``."""

    counts: Mapping[str, tuple[int, int]] = dataclasses.field(default_factory=dict)

    @classmethod
    def single(cls, name: str, proposed: int, accepted: int) -> MoveInfo:
        return cls(MappingProxyType({name: (int(proposed), int(accepted))}))

    @classmethod
    def of(cls, prefix: str, counts: Mapping[str, tuple[int, int]]) -> MoveInfo:
        """Counts ``{part: (proposed, accepted)}`` reported as ``prefix.part``."""
        return cls(MappingProxyType({f"{prefix}.{k}": (int(p), int(a))
                                     for k, (p, a) in counts.items()}))

    @classmethod
    def combine(cls, infos) -> MoveInfo:
        """The counts of all of ``infos`` (None entries skipped), summed where the names
        agree: what merging them one after another gives, in one pass."""
        out: dict = {}
        for info in infos:
            if info is None:
                continue
            for k, (p, a) in info.counts.items():
                p0, a0 = out.get(k, (0, 0))
                out[k] = (p0 + p, a0 + a)
        return cls(MappingProxyType(out))

    def merge(self, other: MoveInfo) -> MoveInfo:
        """Counts of both, summed where the names agree."""
        return MoveInfo.combine((self, other))

    def acceptance(self, name: str) -> float:
        """Accepted / proposed for one move (NaN when it proposed nothing)."""
        p, a = self.counts.get(name, (0, 0))
        return a / p if p else float("nan")


def metropolis_accept(log_ratio: float, rng) -> bool:
    """The Metropolis-Hastings test: True with probability ``min(1, exp(log_ratio))``
    (one uniform from ``rng``)."""
    return bool(np.log(rng.random()) < log_ratio)


class Move:
    """Base class of the built-in moves (a template: subclasses implement ``step``).

    ``name`` is the key their counts are reported under; :func:`~bnptree.engine.registry.register`
    sets it to the registry name.
    """

    name: str = "move"

    def step(self, state, model, data, rng):  # pragma: no cover - abstract
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"
