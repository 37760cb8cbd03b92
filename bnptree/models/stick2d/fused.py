"""The :class:`~bnptree.engine.protocols.FusedRestrictedScan` methods of the stick models,
for a model class that names its module of fused kernels (``fused_kernels``, with
``restricted_scan`` and ``launch_scans``) and the methods those kernels stand for
(``fused_steps``)."""

from __future__ import annotations

from ...engine.protocols import keeps_methods

__all__ = ["FusedScans"]


class FusedScans:
    """Restricted scans in one compiled call (docs/performance.md), unless a subclass
    replaces one of ``fused_steps``."""

    fused_kernels = None
    fused_steps: tuple = ()

    @property
    def fuses_restricted_scans(self) -> bool:
        """Whether restricted scans run fused: not for a subclass that replaces a step the
        fused kernels stand for."""
        owner = next(c for c in type(self).__mro__ if "fused_kernels" in vars(c))
        return keeps_methods(self, owner, self.fused_steps)

    def fused_restricted_scan(self, state, data, nodes, free, order, rng, *, target=None):
        """The restricted scan in one compiled call (the engine's generic steps are its
        oracle)."""
        return self.fused_kernels.restricted_scan(self, state, data, nodes, free, order, rng,
                                                  target=target)

    def fused_launch_scans(self, state, data, nodes, free, order, rng, n_scans: int):
        """A launch's restricted scans (and refinements) in one compiled call."""
        return self.fused_kernels.launch_scans(self, state, data, nodes, free, order, rng,
                                               n_scans)
