"""A fitted stick figure as a skeleton of joints (docs/data.md, "The skeleton out"): what a
model gives for export and what the BVH writer takes.

Joint j starts at ``positions[:, j]`` with the world orientation ``rotations[:, j]``; its
stick runs ``lengths[j]`` along the joint's local x axis, so it ends at ``positions + lengths
* rotations[..., :, 0]``. Joint 0 is the root (``parents[0] == -1``), and parents come
before their children.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Skeleton"]


class Skeleton(NamedTuple):
    """Joints of a stick figure over frames (see the module docstring)."""

    names: tuple
    parents: np.ndarray   # (J,) int, -1 for the root
    lengths: np.ndarray   # (J,)
    positions: np.ndarray  # (F, J, 3)
    rotations: np.ndarray  # (F, J, 3, 3)

    @property
    def n_joints(self) -> int:
        return self.parents.size

    @property
    def n_frames(self) -> int:
        return self.positions.shape[0]

    def ends(self) -> np.ndarray:
        """Where each stick ends, (F, J, 3)."""
        return self.positions + self.lengths[None, :, None] * self.rotations[..., :, 0]

    def checked(self) -> Skeleton:
        """The skeleton with arrays as float / int, or a ValueError naming what is wrong."""
        parents = np.asarray(self.parents, dtype=int)
        J = parents.size
        lengths = np.asarray(self.lengths, dtype=float)
        pos = np.asarray(self.positions, dtype=float)
        rot = np.asarray(self.rotations, dtype=float)
        names = tuple(str(n) for n in self.names)
        if J < 1 or parents[0] != -1 or np.any(parents[1:] < 0) or np.any(
                parents[1:] >= np.arange(1, J)):
            raise ValueError("a skeleton's joint 0 is the root (parent -1) and every other "
                             "joint's parent comes before it")
        if len(names) != J or len(set(names)) != J or any(
                not n or any(c.isspace() for c in n) for n in names):
            raise ValueError("a skeleton needs one unique name without spaces per joint")
        if lengths.shape != (J,) or np.any(~np.isfinite(lengths)) or np.any(lengths < 0):
            raise ValueError(f"lengths must be {J} finite non-negative numbers")
        if pos.ndim != 3 or pos.shape[1:] != (J, 3) or pos.shape[0] < 1:
            raise ValueError(f"positions must be (F, {J}, 3), got shape {pos.shape}")
        if rot.shape != pos.shape[:2] + (3, 3):
            raise ValueError(f"rotations must be {pos.shape[:2] + (3, 3)}, got {rot.shape}")
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(rot))):
            raise ValueError("a skeleton's positions and rotations must be finite")
        gram = np.einsum("fjab,fjac->fjbc", rot, rot)
        if not (np.allclose(gram, np.eye(3), atol=1e-8)
                and np.allclose(np.linalg.det(rot), 1.0, atol=1e-8)):
            raise ValueError("a skeleton's rotations must be rotation matrices")
        return Skeleton(names, parents, lengths, pos, rot)
