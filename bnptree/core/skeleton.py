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

from . import tree as _tree

__all__ = ["Skeleton", "tree_skeleton"]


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


def tree_skeleton(parents, lengths, positions, rotations, scale: float = 1.0,
                  offset=None) -> Skeleton:
    """A skeleton from a tree's per-node arrays (node 0 the root): ``positions`` (K+1, F, 3),
    ``rotations`` (K+1, F, 3, 3), ``lengths`` (K+1,). Joints are named ``root`` and
    ``stick<k>`` after the nodes and put in breadth-first order; positions are mapped to
    ``positions * scale + offset`` (offset (F, 3), default 0) and lengths to
    ``lengths * scale``."""
    order = _tree.topological_order(parents)
    index = np.empty(order.size, dtype=int)
    index[order] = np.arange(order.size)
    par = np.asarray(parents)
    new_parents = np.array([-1 if k == 0 else index[par[k]] for k in order])
    pos = np.swapaxes(np.asarray(positions, dtype=float)[order], 0, 1) * scale
    if offset is not None:
        pos = pos + np.asarray(offset, dtype=float)[:, None, :]
    names = tuple("root" if k == 0 else f"stick{k}" for k in order)
    return Skeleton(names, new_parents, np.asarray(lengths, dtype=float)[order] * scale, pos,
                    np.swapaxes(np.asarray(rotations, dtype=float)[order], 0, 1).copy())
