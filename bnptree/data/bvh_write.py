"""Writing a :class:`~bnptree.core.skeleton.Skeleton` as a BVH file that animation tools
open (docs/data.md, "The skeleton out").

One BVH joint per stick, nested as the tree. A joint's OFFSET is its parent's stick
(``[l_parent, 0, 0]``, the parent's end in the parent's frame); its rotation channels
(``Zrotation Xrotation Yrotation``, intrinsic, degrees) give its orientation relative to the
parent; where the joint moves off its parent's end in some frame, position channels carry
that displacement (in the parent's frame), so the file reproduces every joint exactly. The
root has all six channels; a leaf's stick is an End Site. Values are written to 17
significant digits.
"""

from __future__ import annotations

import numpy as np

from ..core.skeleton import Skeleton

__all__ = ["euler_zxy", "write_bvh"]

ROTATIONS = ("Zrotation", "Xrotation", "Yrotation")
POSITIONS = ("Xposition", "Yposition", "Zposition")


def euler_zxy(R) -> np.ndarray:
    """Angles (..., 3) in radians with ``R = Rz(a) Rx(b) Ry(c)``, b in [-pi/2, pi/2]; at
    b = +-pi/2 (gimbal lock) c is 0."""
    R = np.asarray(R, dtype=float)
    b = np.arcsin(np.clip(R[..., 2, 1], -1.0, 1.0))
    cb = np.hypot(R[..., 2, 0], R[..., 2, 2])
    lock = cb < 1e-12
    a = np.where(lock, np.arctan2(R[..., 1, 0], R[..., 0, 0]),
                 np.arctan2(-R[..., 0, 1], R[..., 1, 1]))
    c = np.where(lock, 0.0, np.arctan2(-R[..., 2, 0], R[..., 2, 2]))
    return np.stack([a, b, c], axis=-1)


def _local(sk: Skeleton):
    """Per joint and frame: the rotation relative to the parent (F, J, 3, 3) and the
    displacement from the parent's end in the parent's frame (F, J, 3)."""
    rot = np.array(sk.rotations)
    disp = np.zeros_like(sk.positions)
    local = rot.copy()
    for j in range(1, sk.n_joints):
        p = sk.parents[j]
        Rp_t = np.swapaxes(rot[:, p], 1, 2)
        local[:, j] = Rp_t @ rot[:, j]
        disp[:, j] = np.einsum("fab,fb->fa", Rp_t, sk.positions[:, j] - sk.positions[:, p])
        disp[:, j, 0] -= sk.lengths[p]
    disp[:, 0] = sk.positions[:, 0]
    return local, disp


def write_bvh(path, skeleton: Skeleton, frame_time: float = 1 / 30, tol: float = 0.0) -> str:
    """Write ``skeleton`` to ``path`` as BVH; returns the path.

    A non-root joint gets position channels when its displacement from the parent's end
    exceeds ``tol`` (in the skeleton's units) in some frame. Euler angles are unwrapped over
    frames, so animation tools interpolate without jumps of 360 degrees.
    """
    sk = skeleton.checked()
    if not (np.isfinite(frame_time) and frame_time > 0):
        raise ValueError(f"frame_time must be a positive number of seconds, got {frame_time}")
    local, disp = _local(sk)
    angles = np.degrees(np.unwrap(euler_zxy(local), axis=0))  # (F, J, 3)
    moving = np.max(np.abs(disp), axis=0).max(axis=1) > tol
    moving[0] = True
    children = [np.flatnonzero(sk.parents == j) for j in range(sk.n_joints)]
    lines, columns = ["HIERARCHY"], []

    def fmt(v) -> str:
        return " ".join(f"{float(x) + 0.0:.17g}" for x in v)  # no "-0"

    def joint(j: int, depth: int) -> None:
        pad = "\t" * depth
        head = "ROOT" if j == 0 else "JOINT"
        offset = np.zeros(3) if j == 0 else np.array([sk.lengths[sk.parents[j]], 0.0, 0.0])
        chans = (POSITIONS if moving[j] else ()) + ROTATIONS
        lines.extend([f"{pad}{head} {sk.names[j]}", f"{pad}{{",
                      f"{pad}\tOFFSET {fmt(offset)}",
                      f"{pad}\tCHANNELS {len(chans)} {' '.join(chans)}"])
        if moving[j]:
            columns.append(disp[:, j])
        columns.append(angles[:, j])
        for c in children[j]:
            joint(int(c), depth + 1)
        if children[j].size == 0:
            lines.extend([f"{pad}\tEnd Site", f"{pad}\t{{",
                          f"{pad}\t\tOFFSET {fmt([sk.lengths[j], 0.0, 0.0])}", f"{pad}\t}}"])
        lines.append(f"{pad}}}")

    joint(0, 0)
    motion = np.concatenate(columns, axis=1)
    lines.extend(["MOTION", f"Frames: {sk.n_frames}", f"Frame Time: {frame_time:.17g}"])
    lines.extend(fmt(row) for row in motion)
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    return str(path)
