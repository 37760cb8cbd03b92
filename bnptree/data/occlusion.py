"""The paper's occluding bar (section 4, Figs. 5 and 9): a vertical band that passes from
left to right through the frames and hides every marker behind it."""

from __future__ import annotations

import numpy as np

from ..core.markers import MarkerData

__all__ = ["bar_edges", "bar_mask", "occlude"]


def bar_edges(data: MarkerData, width: float = 0.2, speed: float | None = None) -> np.ndarray:
    """Left and right edges of the bar at every frame, in the data's original units: (F, 2).

    ``width`` is a fraction of the horizontal extent of the data (all markers, all frames);
    ``speed`` is the fraction of that extent the bar moves per frame. By default the bar
    enters at the left edge of the data at the first frame and leaves at the right edge at the
    last, so the first and last frames are fully observed.
    """
    if not 0.0 < width < 1.0:
        raise ValueError(f"width must be a fraction of the data's extent in (0, 1), got {width!r}")
    if speed is not None and not (np.isfinite(speed) and speed > 0):
        raise ValueError(f"speed must be a positive fraction of the extent per frame, got "
                         f"{speed!r}")
    raw = data.to_original(data.positions)[..., 0]
    lo, hi = float(np.nanmin(raw)), float(np.nanmax(raw))
    extent = max(hi - lo, 1e-12)
    w = width * extent
    F = data.n_frames
    step = (extent + w) / (F - 1) if speed is None else speed * extent
    left = lo - w + step * np.arange(F)
    return np.column_stack([left, left + w])


def bar_mask(data: MarkerData, width: float = 0.2, speed: float | None = None) -> np.ndarray:
    """The observation mask (I, F) with the bar's markers hidden (``True`` = observed)."""
    edges = bar_edges(data, width, speed)
    raw = data.to_original(data.positions)[..., 0]
    with np.errstate(invalid="ignore"):
        hidden = (raw >= edges[:, 0]) & (raw <= edges[:, 1])
    return data.mask & ~hidden


def occlude(data: MarkerData, width: float = 0.2, speed: float | None = None) -> MarkerData:
    """``data`` with the markers behind the bar unobserved (see :func:`bar_edges`).

    Both missing-data modes of the stick model run on the result (``missing="marginalize"``
    integrates the hidden entries out; ``missing="impute"`` redraws them every sweep, as the
    paper does). A marker hidden in every frame is an error, as for any ``MarkerData``.
    """
    return data.with_mask(bar_mask(data, width, speed))
