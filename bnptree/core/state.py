"""What every model's state shares: a frozen dataclass of arrays with ``parents`` (K+1,) and
``indicators`` (I,), node 0 the root; K, deep copies and cheap replacements."""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["TreeState"]


class TreeState:
    """A base class for frozen dataclasses of arrays without ``__post_init__``."""

    @property
    def n_nodes(self) -> int:
        """K, the number of non-root nodes."""
        return self.parents.size - 1

    def copy(self):
        """A deep copy (every array copied)."""
        return dataclasses.replace(
            self, **{f.name: (np.array(getattr(self, f.name))
                              if isinstance(getattr(self, f.name), np.ndarray)
                              else getattr(self, f.name))
                     for f in dataclasses.fields(self)})

    def replace(self, **changes):
        """A new state with some fields replaced (the others shared): what
        ``dataclasses.replace`` does for these frozen dataclasses, at a fraction of its cost
        (the samplers replace fields dozens of times a sweep)."""
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        new.__dict__.update(changes)
        if len(new.__dict__) != len(self.__dict__):
            unknown = changes.keys() - self.__dict__.keys()
            raise TypeError(f"{type(self).__name__} has no field(s) {sorted(unknown)}")
        return new
