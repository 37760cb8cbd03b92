"""Moves: the Move protocol, MoveInfo, and the registry of named moves.

A move is anything with ``step(state, model, data, rng) -> (state, MoveInfo)``. ``MoveInfo``
counts proposals and acceptances per named move, so combinators can merge the counts of the
moves they run and every move's acceptance rate reaches the trace.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Mapping
from types import MappingProxyType

__all__ = ["Move", "MoveInfo", "make", "names", "register", "registered"]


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

    def merge(self, other: MoveInfo) -> MoveInfo:
        """Counts of both, summed where the names agree."""
        out = dict(self.counts)
        for k, (p, a) in other.counts.items():
            p0, a0 = out.get(k, (0, 0))
            out[k] = (p0 + p, a0 + a)
        return MoveInfo(MappingProxyType(out))

    def acceptance(self, name: str) -> float:
        """Accepted / proposed for one move (NaN when it proposed nothing)."""
        p, a = self.counts.get(name, (0, 0))
        return a / p if p else float("nan")


class Move:
    """Base class of the built-in moves (a template: subclasses implement ``step``).

    Subclasses set ``name`` (the key their counts are reported under).
    """

    name: str = "move"

    def step(self, state, model, data, rng):  # pragma: no cover - abstract
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


_REGISTRY: dict[str, type] = {}


def register(name: str):
    """Class decorator registering a move under ``name`` (usable in ``make`` and schedules)."""
    if not isinstance(name, str) or not name:
        raise ValueError("a move's registry name must be a non-empty string")

    def deco(cls):
        if not callable(getattr(cls, "step", None)):
            raise ValueError(f"{cls!r} has no step(state, model, data, rng) method")
        _REGISTRY[name] = cls
        return cls

    return deco


def names() -> list[str]:
    """The names of all registered moves, sorted."""
    _load_builtins()
    return sorted(_REGISTRY)


def registered(name: str) -> type:
    _load_builtins()
    if name not in _REGISTRY:
        raise ValueError(f"unknown move {name!r}; registered moves: {', '.join(names())}")
    return _REGISTRY[name]


def make(name: str, **options):
    """Build the registered move ``name`` with ``options``.

    Raises
    ------
    ValueError
        For an unknown name (listing the registered ones) or options the move does not
        take (listing the ones it does).
    """
    cls = registered(name)
    sig = inspect.signature(cls)
    params = sig.parameters
    takes_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())
    bad = [k for k in options if k not in params and not takes_any]
    if bad:
        allowed = [k for k, p in params.items()
                   if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
        raise ValueError(f"move {name!r} does not take option(s) {', '.join(bad)}; "
                         f"it takes: {', '.join(allowed) or 'no options'}")
    try:
        return cls(**options)
    except TypeError as exc:
        raise ValueError(f"bad options for move {name!r}: {exc}") from None


def _load_builtins() -> None:
    from . import conjugate, growth, indicators, rotations, slice, splitmerge, subtree  # noqa: F401  (registers the built-ins)
