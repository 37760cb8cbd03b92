"""What readers of optical recordings (TRC, C3D) share: frame selection, label clean-up,
markers missing in most frames, and the view, found from the data (docs/data.md).

Positions here are (I, F, 3) in the file's units with NaN in gaps.
"""

from __future__ import annotations

import re
import warnings

import numpy as np

__all__ = ["VIEWS", "check_view", "drop_sparse", "project", "select_frames", "side_view",
           "strip_prefixes", "up_axis", "view_matrix"]

VIEWS = ("side", "front", "3d")


def select_frames(n_total: int, start: int = 0, stop: int | None = None,
                  n_frames: int | None = None) -> np.ndarray:
    """Frames ``start`` to ``stop`` (exclusive), spread evenly to ``n_frames`` (None, or more
    than there are: all of them)."""
    stop = n_total if stop is None else int(stop)
    if not 0 <= int(start) < stop <= n_total:
        raise ValueError(f"need 0 <= start < stop <= {n_total}, got start={start}, stop={stop}")
    frames = np.arange(int(start), stop)
    if n_frames is not None:
        if int(n_frames) < 2:
            raise ValueError(f"n_frames must be at least 2, got {n_frames}")
        if int(n_frames) < frames.size:
            frames = frames[np.round(np.linspace(0, frames.size - 1,
                                                 int(n_frames))).astype(int)]
    if frames.size < 2:
        raise ValueError(f"a recording needs at least 2 frames, got {frames.size}")
    return frames


def strip_prefixes(names) -> list[str]:
    """Labels without a subject prefix such as ``liu:`` (``liu:LFIN`` -> ``LFIN``)."""
    return [re.sub(r"^[^:]*:", "", str(n)).strip() for n in names]


def drop_sparse(xyz, names, path, min_observed: float = 0.5):
    """Drop the markers observed in fewer than ``min_observed`` of the frames, with a
    warning that names them; ``(xyz, names)`` of the rest."""
    seen = ~np.isnan(xyz[..., 0])
    keep = seen.mean(axis=1) >= min_observed
    if not keep.all():
        gone = [n for n, k in zip(names, keep, strict=True) if not k]
        warnings.warn(f"{path}: dropped {len(gone)} marker(s) observed in fewer than "
                      f"{min_observed:.0%} of the frames: {', '.join(gone)}", stacklevel=3)
    if not keep.any():
        raise ValueError(f"{path}: no marker is observed in {min_observed:.0%} of the frames")
    return xyz[keep], [n for n, k in zip(names, keep, strict=True) if k]


def up_axis(xyz) -> int:
    """The vertical axis, from the data: the one along which the figure is longest on
    average over frames (a standing or walking body is taller than it is wide or deep)."""
    extent = np.nanmean(np.nanmax(xyz, axis=0) - np.nanmin(xyz, axis=0), axis=0)  # (3,)
    return int(np.argmax(extent))


def check_view(view, names=VIEWS):
    """A given 2 x 3 projection matrix as an array, or a view name from ``names`` (None
    means ``"3d"``: no projection); a ValueError otherwise."""
    options = f"{', '.join(names)} or a 2 x 3 matrix"
    if view is None and "3d" in names:
        return "3d"
    if not isinstance(view, str):
        P = np.asarray(view, dtype=float)
        if P.shape != (2, 3):
            raise ValueError(f"view must be {options}, got shape {P.shape}")
        return P
    if view not in names:
        raise ValueError(f"view must be {options}, got {view!r}")
    return view


def side_view(travel, up: int, front: bool = False) -> np.ndarray:
    """The 2 x 3 projection onto (the ground direction ``travel``, the vertical ``up``);
    ``front`` looks along ``travel`` instead of across it."""
    travel = np.asarray(travel, dtype=float)
    if front:
        travel = np.array([-travel[1], travel[0]])
    P = np.zeros((2, 3))
    P[0, [a for a in range(3) if a != up]] = travel
    P[1, up] = 1.0
    return P


def view_matrix(xyz, view="side", up: int | None = None):
    """The 2 x 3 orthographic projection of a view (None for ``"3d"``).

    ``"side"`` looks across the direction of travel (the principal direction of the
    figure's centre over the frames in the ground plane; on a treadmill, where the centre
    barely travels, the direction the body faces: across its widest horizontal axis), with
    the vertical (``up``, default :func:`up_axis`) upwards; ``"front"`` looks along it; a
    2 x 3 matrix is used as given.
    """
    view = check_view(view)
    if not isinstance(view, str):
        return view
    if view == "3d":
        return None
    up = up_axis(xyz) if up is None else int(up)
    ground = [a for a in range(3) if a != up]
    centre = np.nanmean(xyz[..., ground], axis=0)  # (F, 2)
    path = centre - centre.mean(axis=0)
    height = float(np.nanmean(np.nanmax(xyz[..., up], axis=0) - np.nanmin(xyz[..., up], axis=0)))
    if np.sqrt(np.mean(np.sum(path**2, axis=1))) > 0.25 * height:
        travel = np.linalg.svd(path, full_matrices=False)[2][0]
    else:  # on the spot: face across the widest horizontal axis of the body
        spread = (xyz[..., ground] - centre).reshape(-1, 2)
        spread = spread[~np.isnan(spread[:, 0])]
        travel = np.linalg.svd(spread - spread.mean(axis=0), full_matrices=False)[2][1]
    return side_view(travel, up, front=view == "front")


def project(xyz, P, path):
    """``xyz`` (I, F, 3) seen through ``P`` (2 x 3); an error if the view collapses the
    markers onto a line."""
    x = np.einsum("ab,ifb->ifa", P, xyz)
    ok = ~np.isnan(x[..., 0])
    pts = x[ok]
    if pts.shape[0] < 3 or np.linalg.matrix_rank(pts - pts.mean(axis=0), tol=1e-9 * (
            1 + np.abs(pts).max())) < 2:
        raise ValueError(f"{path}: this view puts every marker on one line; choose another "
                         "view")
    return x
