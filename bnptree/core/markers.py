"""MarkerData: the observations every layer shares (docs/model.md sections 3 and 8).

Positions are (I, F, D) with D = 2 or 3 spatial coordinates, held in *model units*: the
paper's priors assume sticks about 0.6 units long (docs/model.md section 8), so raw
recordings are centred per frame and scaled; the offsets and the scale factor are kept so
that every result maps back to the user's units (:meth:`MarkerData.to_original`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["MarkerData"]


class MarkerData:
    """Marker trajectories: ``positions`` of shape (I, F, D) in model units (D = 2 or 3), NaN
    where unobserved.

    Parameters
    ----------
    positions : array (I, F, D)
        Marker positions in model units. An unobserved entry is a whole coordinate tuple of
        NaN.
    names : sequence of str, optional
        One name per marker.
    frame_rate : float, optional
        Frames per second of the recording.
    labels : array (I,) of int, optional
        A ground-truth segmentation (e.g. the bone or motion group of each marker).
    offset : array (F, D), optional
        Per-frame offsets subtracted from the raw data (default zeros).
    scale : float
        The raw data were divided by this factor after centring (default 1).

    Raises
    ------
    ValueError
        For wrong shapes, infinite values, half-missing pairs, a marker never observed, fewer
        than 2 frames, or mismatched names/labels; the message names the marker or frame.

    Examples
    --------
    >>> import numpy as np
    >>> raw = np.random.default_rng(0).normal(size=(4, 5, 2)) * 100
    >>> data = MarkerData.from_raw(raw)
    >>> np.allclose(data.to_original(data.positions), raw)
    True
    """

    def __init__(self, positions, *, names: Sequence[str] | None = None, frame_rate=None,
                 labels=None, offset=None, scale: float = 1.0, _checked: bool = False):
        x = np.array(positions, dtype=float)
        if not _checked:
            _validate_positions(x, names)
        self.positions = x
        self.positions.setflags(write=False)
        I, F, D = x.shape
        self.mask = ~np.isnan(x[..., 0])
        self.mask.setflags(write=False)
        self.filled = np.where(self.mask[..., None], x, 0.0)
        self.filled.setflags(write=False)
        self.n_observed = self.mask.sum(axis=1)
        # float copies for the likelihoods (made once: the samplers read them every move)
        self.mask_float = self.mask.astype(float)
        self.n_observed_float = self.n_observed.astype(float)
        for a in (self.n_observed, self.mask_float, self.n_observed_float):
            a.setflags(write=False)
        self.names = None if names is None else [str(n) for n in names]
        if self.names is not None and len(self.names) != I:
            raise ValueError(f"names has {len(self.names)} entries for {I} markers")
        self.frame_rate = None if frame_rate is None else float(frame_rate)
        if self.frame_rate is not None and not self.frame_rate > 0:
            raise ValueError(f"frame_rate must be positive, got {frame_rate}")
        if labels is not None:
            labels = np.asarray(labels)
            if labels.shape != (I,):
                raise ValueError(f"labels must have shape ({I},), got {labels.shape}")
            labels = labels.astype(np.int64)
        self.labels = labels
        self.offset = np.zeros((F, D)) if offset is None else np.array(offset, dtype=float)
        if self.offset.shape != (F, D) or not np.all(np.isfinite(self.offset)):
            raise ValueError(
                f"offset must be a finite ({F}, {D}) array, got shape {self.offset.shape}")
        self.scale = float(scale)
        if not (self.scale > 0 and np.isfinite(self.scale)):
            raise ValueError(f"scale must be a positive finite number, got {scale}")

    # -- construction ---------------------------------------------------------------------
    @classmethod
    def from_raw(cls, raw, centre: str = "frame", scale: float | str = "auto", **kwargs):
        """Positions (I, F, D) in the recording's units, translated (and optionally rescaled)
        for the model (docs/data.md); the offset and scale are kept, so results map back.

        ``centre`` is ``"frame"`` (the default: subtract each frame's mean over its observed
        markers, as the paper does for the giraffe and the walker), ``"global"`` (subtract one
        point, the mean of every observed position, so that what stays fixed in the
        recording, such as an arm's pivot, stays fixed) or ``"none"`` (``True`` and ``False``
        mean ``"frame"`` and ``"none"``). ``scale`` is
        ``"auto"`` (the default: divide by the root mean square distance of the markers from
        the centre, so that the cloud has radius about 1, the units the paper's priors
        assume) or a factor to divide by (1: keep the file's units, for a model that learns
        its scales, docs/model.md section 8).
        """
        x = np.array(raw, dtype=float)
        _validate_positions(x, kwargs.get("names"))
        F, D = x.shape[1], x.shape[2]
        if isinstance(centre, bool):  # True / False: per frame / not at all
            centre = "frame" if centre else "none"
        if centre == "frame":
            empty = np.flatnonzero(np.all(np.isnan(x[..., 0]), axis=0))
            if empty.size:
                raise ValueError(f"frame {int(empty[0])} has no observed marker; cannot centre it")
            offset = np.nanmean(x, axis=0)
        elif centre == "global":
            offset = np.broadcast_to(np.nanmean(x, axis=(0, 1)), (F, D)).copy()
        elif centre == "none":
            offset = np.zeros((F, D))
        else:
            raise ValueError(f"centre must be 'global', 'frame' or 'none', got {centre!r}")
        centred = x - offset
        if isinstance(scale, str):
            if scale != "auto":
                raise ValueError(f"scale must be 'auto' or a positive number, got {scale!r}")
            rms = float(np.sqrt(np.nanmean(np.sum(centred**2, axis=-1))))
            s = rms if rms > 0 else 1.0
        else:
            s = float(scale)
            if not (s > 0 and np.isfinite(s)):
                raise ValueError(f"scale must be a positive finite number, got {scale}")
        return cls(centred / s, offset=offset, scale=s, _checked=True, **kwargs)

    def with_positions(self, positions) -> MarkerData:
        """A copy with new model-unit positions (same mask, names, labels and units map);
        a ValueError unless they are finite wherever the data are observed."""
        x = np.array(positions, dtype=float)
        if x.shape != self.positions.shape:
            raise ValueError(f"positions must have shape {self.positions.shape}, got {x.shape}")
        if self.has_missing:
            x[~self.mask] = np.nan
            filled = np.where(self.mask[..., None], x, 0.0)
        else:
            filled = x
        if not np.all(np.isfinite(filled)):
            raise ValueError("positions must be finite where the data are observed")
        # the rest is shared: the same mask, counts and their float copies (read-only), the
        # names, labels and units map
        new = object.__new__(MarkerData)
        new.__dict__.update(self.__dict__)
        x.setflags(write=False)
        filled.setflags(write=False)
        new.positions, new.filled = x, filled
        return new

    def with_mask(self, mask) -> MarkerData:
        """A copy in which the entries where ``mask`` is False are unobserved (NaN)."""
        m = np.asarray(mask, dtype=bool)
        if m.shape != self.mask.shape:
            raise ValueError(f"mask must have shape {self.mask.shape}, got {m.shape}")
        x = np.array(self.positions)
        x[~m] = np.nan
        return MarkerData(x, names=self.names, frame_rate=self.frame_rate, labels=self.labels,
                          offset=self.offset, scale=self.scale)

    # -- units ----------------------------------------------------------------------------
    def to_original(self, positions):
        """Map model-unit positions (..., F, D) back to the raw data's units."""
        return np.asarray(positions, dtype=float) * self.scale + self.offset

    def to_model(self, raw):
        """Map raw positions (..., F, D) to model units."""
        return (np.asarray(raw, dtype=float) - self.offset) / self.scale

    # -- shape ----------------------------------------------------------------------------
    @property
    def n_markers(self) -> int:
        return self.positions.shape[0]

    @property
    def n_frames(self) -> int:
        return self.positions.shape[1]

    @property
    def n_dims(self) -> int:
        """D, the number of spatial coordinates (2 or 3)."""
        return self.positions.shape[2]

    @property
    def coordinate_dim(self) -> str:
        """The name of the coordinate dimension in traces: ``"xy"`` or ``"xyz"``."""
        return "xyz"[: self.n_dims]

    @property
    def has_missing(self) -> bool:
        return not bool(self.mask.all())

    def __repr__(self) -> str:
        miss = int((~self.mask).sum())
        return (f"MarkerData(I={self.n_markers}, F={self.n_frames}, D={self.n_dims}, "
                f"missing={miss}, "
                f"scale={self.scale:g})")


def _marker(i, names) -> str:
    """How an error names marker i: its index, and its name when it has one."""
    i = int(i)
    return f"marker {i} ({names[i]!r})" if names is not None and i < len(names) else f"marker {i}"


def _validate_positions(x: np.ndarray, names=None) -> None:
    if x.ndim != 3 or x.shape[2] not in (2, 3):
        raise ValueError("positions must have shape (markers, frames, 2) or (markers, frames, 3), "
                         f"got {x.shape}")
    I, F, _ = x.shape
    if I < 1:
        raise ValueError("positions hold no markers")
    if F < 2:
        raise ValueError(f"need at least 2 frames, got {F}")
    inf = np.argwhere(np.isinf(x))
    if inf.size:
        i, f, _ = inf[0]
        raise ValueError(f"{_marker(i, names)}, frame {f}: position is infinite")
    nan = np.isnan(x)
    half = np.argwhere(nan.any(axis=-1) & ~nan.all(axis=-1))
    if half.size:
        i, f = half[0]
        raise ValueError(f"{_marker(i, names)}, frame {f}: only some coordinates are missing "
                         "(an unobserved entry must be a whole coordinate tuple)")
    never = np.flatnonzero(np.all(np.isnan(x[..., 0]), axis=1))
    if never.size:
        raise ValueError(f"{_marker(never[0], names)} is never observed")
