"""How rigid each labelled group of markers moves: the misfit of the best rigid, similarity
and affine map of its shape onto every frame (docs/diagnostics.md). A stick moves its
markers rigidly (docs/model.md section 2), so a group whose rigid misfit is well above the
marker noise cannot sit on one stick: its posterior splits it, whatever the groups say."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..core.markers import MarkerData

__all__ = ["GroupRigidity", "group_rigidity"]

class GroupRigidity(NamedTuple):
    """One group's misfits, in the recording's units: the median over frames of the root mean
    squared residual per coordinate (comparable with a marker noise sd) of its markers about
    the best map of the group's mean shape onto the frame."""

    label: int
    n_markers: int
    rigid: float  # rotation and translation
    similarity: float  # rotation, translation and one scale
    affine: float  # any linear map and translation


def _maps(P, Q) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The best rigid, similarity and affine linear parts A (Q - mean ~ (P - mean) A^T) for
    P, Q (n, D), and the centred P."""
    pc, qc = P - P.mean(axis=0), Q - Q.mean(axis=0)
    U, S, Vt = np.linalg.svd(qc.T @ pc)
    flip = np.ones(P.shape[1])
    flip[-1] = np.sign(np.linalg.det(U @ Vt)) or 1.0
    rot = (U * flip) @ Vt
    ss = float(np.sum(pc ** 2))
    scale = float(np.sum(S * flip)) / ss if ss > 0 else 1.0
    return rot, scale * rot, np.linalg.lstsq(pc, qc, rcond=None)[0].T, pc


def _misfits(P, Q) -> tuple[float, float, float]:
    """Root mean squared residual per coordinate of Q (n, D) about the best rigid,
    similarity and affine maps of P (n, D)."""
    *maps, pc = _maps(P, Q)
    qc = Q - Q.mean(axis=0)
    return tuple(float(np.sqrt(np.mean((qc - pc @ A.T) ** 2))) for A in maps)


def _mean_shape(x, seen, ref, D) -> np.ndarray:
    """The group's shape averaged over the frames after a rigid alignment of each onto the
    reference frame (one Procrustes pass; NaN for markers never aligned)."""
    total, count = np.zeros((x.shape[0], D)), np.zeros(x.shape[0])
    for f in range(x.shape[1]):
        both = seen[:, ref] & seen[:, f]
        if both.sum() < D + 1:
            continue
        rot = _maps(x[both, f], x[both, ref])[0]
        centre_f, centre_ref = x[both, f].mean(axis=0), x[both, ref].mean(axis=0)
        on = seen[:, f]
        total[on] += (x[on, f] - centre_f) @ rot.T + centre_ref
        count[on] += 1
    with np.errstate(invalid="ignore"):
        return total / count[:, None]


def group_rigidity(data: MarkerData, labels=None) -> list[GroupRigidity]:
    """For each group of ``labels`` (default ``data.labels``; 0 marks markers in no group), the
    misfit of its markers' motion under rigid, similarity and affine maps, in the recording's
    units (``data.scale`` undone). The group's mean shape (its frames rigidly aligned onto the
    frame that sees most of it, and averaged) is fitted to each frame on the markers seen
    there; frames seeing fewer than D + 1 of them are skipped (NaN where none is left)."""
    labels = data.labels if labels is None else labels
    if labels is None:
        raise ValueError("group_rigidity needs labels: pass them or load data that has them")
    labels = np.asarray(labels)
    if labels.shape != (data.n_markers,):
        raise ValueError(f"labels must have shape ({data.n_markers},), got {labels.shape}")
    D = data.n_dims
    out = []
    for g in np.unique(labels[labels != 0]):
        idx = np.flatnonzero(labels == g)
        x, seen = data.positions[idx], data.mask[idx]
        ref = int(np.argmax(seen.sum(axis=0)))
        shape = _mean_shape(x, seen, ref, D)
        known = ~np.isnan(shape[:, 0])
        rows = []
        for f in range(data.n_frames):
            on = seen[:, f] & known
            if on.sum() >= D + 1:
                rows.append(_misfits(shape[on], x[on, f]))
        med = np.median(rows, axis=0) * data.scale if rows else np.full(3, np.nan)
        out.append(GroupRigidity(int(g), int(idx.size), *map(float, med)))
    return out
