"""The :class:`~bnptree.engine.protocols.FusedRestrictedScan` and
:class:`~bnptree.engine.protocols.FusedProposal` methods of the stick models,
for a model class that names how its fused kernel is called (``fused_layout``,
:class:`.restricted_scan.FusedLayout`) and the methods that kernel stands for
(``fused_steps``)."""

from __future__ import annotations

from functools import cache

from ...engine.protocols import keeps_methods
from .restricted_scan import run_proposal, run_scans

__all__ = ["FusedScans"]


@cache
def _fuses(cls) -> bool:
    """Whether ``cls`` inherits every fused step from the class that names the layout."""
    owner = next(c for c in cls.__mro__ if "fused_layout" in vars(c))
    return keeps_methods(cls, owner, cls.fused_steps)


class FusedScans:
    """Restricted scans in one compiled call (docs/performance.md), unless a subclass
    replaces one of ``fused_steps``."""

    fused_layout = None
    fused_steps: tuple = ()

    @property
    def fuses_restricted_scans(self) -> bool:
        """Whether restricted scans run fused: not for a subclass that replaces a step the
        fused kernel stands for (answered once per class)."""
        return _fuses(type(self))

    def fused_restricted_scan(self, state, data, nodes, free, order, rng, *, target=None):
        """The restricted scan in one compiled call (the engine's generic steps are its
        oracle)."""
        return run_scans(self.fused_layout, self, state, data, nodes, free, order, rng, 1,
                         target)

    def fused_launch_scans(self, state, data, nodes, free, order, rng, n_scans: int):
        """A launch's restricted scans (and refinements) in one compiled call."""
        return run_scans(self.fused_layout, self, state, data, nodes, free, order, rng,
                         n_scans)[0]

    @property
    def fuses_proposals(self) -> bool:
        """Whether whole restricted proposals run fused: where the scans do and the layout
        has a proposal kernel."""
        return self.fused_layout.proposal is not None and self.fuses_restricted_scans

    def fused_proposal(self, starts, data, nodes, free, order, rng, n_scans: int, *,
                       target=None):
        """A whole restricted proposal from its launch starts in one compiled call (the
        engine's generic steps are its oracle)."""
        return run_proposal(self.fused_layout, self, starts, data, nodes, free, order, rng,
                            n_scans, target)
