"""Readers of tables and arrays: Hopkins 155 ``.mat`` tracks, CSV and NPZ files.

Every reader brings the data to model units with ``MarkerData.from_raw`` (by default each
frame centred and the cloud scaled to radius 1; both recorded, docs/data.md) unless
``normalize=False``; ``centre`` and ``scale`` choose other normalisations.
"""

from __future__ import annotations

import csv

import numpy as np

from ..core.markers import MarkerData
from .registry import reader

__all__ = ["finish", "load_csv", "load_hopkins", "load_npz"]

def finish(raw, normalize, names=None, labels=None, frame_rate=None, centre="frame",
           scale="auto"):
    """MarkerData for the model (``normalize``: :meth:`MarkerData.from_raw` with ``centre``
    and ``scale``) or exactly as given."""
    if normalize:
        return MarkerData.from_raw(raw, names=names, labels=labels, frame_rate=frame_rate,
                                   centre=centre, scale=scale)
    return MarkerData(raw, names=names, labels=labels, frame_rate=frame_rate)


@reader("hopkins", (".mat",), "Hopkins 155 feature tracks (*_truth.mat)")
def load_hopkins(path, coordinates: str = "pixel", flip_y: bool = True,
                 normalize: bool = True, centre: str = "frame",
                 scale: float | str = "auto") -> MarkerData:
    """A Hopkins 155 ``*_truth.mat`` file (Tron & Vidal 2007): feature tracks from video.

    The file holds ``y`` (3 x P x F, homogeneous pixel coordinates), ``x`` (the same in
    normalised camera coordinates, K^-1 y) and ``s`` (P,), the motion group of each track,
    which becomes ``labels``. ``coordinates`` picks ``"pixel"`` (y) or ``"normalized"`` (x);
    ``flip_y`` turns the image's downward vertical axis upwards.
    """
    from scipy.io import loadmat

    if coordinates not in ("pixel", "normalized"):
        raise ValueError(f"coordinates must be 'pixel' or 'normalized', got {coordinates!r}")
    try:
        mat = loadmat(path)
    except FileNotFoundError:
        raise
    except Exception as exc:  # scipy raises several types for damaged files
        raise ValueError(f"{path}: not a readable MATLAB file ({exc})") from None
    key = "y" if coordinates == "pixel" else "x"
    for k in (key, "s"):
        if k not in mat:
            raise ValueError(f"{path}: no '{k}' array; is this a Hopkins 155 *_truth.mat file?")
    h = np.asarray(mat[key], dtype=float)
    if h.ndim != 3 or h.shape[0] != 3:
        raise ValueError(f"{path}: '{key}' must be 3 x points x frames, got {h.shape}")
    w = h[2]
    if np.any(w == 0):
        raise ValueError(f"{path}: a homogeneous coordinate is zero")
    raw = np.stack([h[0] / w, h[1] / w], axis=-1)  # (P, F, 2)
    if flip_y:
        raw[..., 1] = -raw[..., 1]
    labels = np.asarray(mat["s"]).ravel().astype(np.int64)
    if labels.size != raw.shape[0]:
        raise ValueError(f"{path}: {labels.size} labels for {raw.shape[0]} tracks")
    return finish(raw, normalize, labels=labels, centre=centre, scale=scale)


@reader("csv", (".csv",), "a table with columns marker, frame, x, y")
def load_csv(path, normalize: bool = True, frame_rate=None, centre: str = "frame",
             scale: float | str = "auto") -> MarkerData:
    """A CSV file with a header and columns ``marker, frame, x, y`` (extra columns ignored).

    Markers are named by their ``marker`` values (in order of first appearance); frames are
    integers from 0. A (marker, frame) pair that does not appear is unobserved (NaN); empty
    x and y cells are unobserved too.
    """
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        need = {"marker", "frame", "x", "y"}
        if reader.fieldnames is None or not need <= set(reader.fieldnames):
            raise ValueError(f"{path}: need the columns marker, frame, x, y; got "
                             f"{reader.fieldnames}")
        rows = list(reader)
    if not rows:
        raise ValueError(f"{path}: no rows")
    names, frames, xy = [], [], []
    index = {}
    for n, row in enumerate(rows, start=2):
        try:
            f = int(row["frame"])
            x = float(row["x"]) if row["x"].strip() else np.nan
            y = float(row["y"]) if row["y"].strip() else np.nan
        except (TypeError, ValueError):
            raise ValueError(f"{path}, line {n}: frame must be an integer and x, y numbers"
                             ) from None
        if f < 0:
            raise ValueError(f"{path}, line {n}: negative frame {f}")
        m = row["marker"]
        if np.isnan(x) != np.isnan(y) or np.isinf(x) or np.isinf(y):
            raise ValueError(f"{path}, line {n}: marker {m!r}, frame {f}: x and y must both be "
                             "numbers, or both empty for an unobserved entry")
        if m not in index:
            index[m] = len(names)
            names.append(m)
        frames.append((index[m], f))
        xy.append((x, y))
    I, F = len(names), max(f for _, f in frames) + 1
    raw = np.full((I, F, 2), np.nan)
    seen = np.zeros((I, F), dtype=bool)
    for (i, f), v in zip(frames, xy, strict=True):
        if seen[i, f]:
            raise ValueError(f"{path}: marker {names[i]!r}, frame {f} appears twice")
        seen[i, f] = True
        raw[i, f] = v
    return finish(raw, normalize, names=names, frame_rate=frame_rate, centre=centre,
                  scale=scale)


@reader("npz", (".npz",), "a NumPy archive with positions (I, F, 2)")
def load_npz(path, normalize: bool = True, centre: str = "frame",
             scale: float | str = "auto") -> MarkerData:
    """An ``.npz`` file with ``positions`` (I, F, 2) (or a single array), and optionally
    ``labels`` (I,), ``names`` (I,) and ``frame_rate``."""
    try:
        z = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise
    except Exception as exc:
        raise ValueError(f"{path}: not a readable .npz file ({exc})") from None
    with z:
        keys = list(z.files)
        if "positions" in keys:
            raw = z["positions"]
        elif len(keys) == 1:
            raw = z[keys[0]]
        else:
            raise ValueError(f"{path}: no 'positions' array (found {keys})")
        labels = z["labels"] if "labels" in keys else None
        names = [str(n) for n in z["names"]] if "names" in keys else None
        rate = float(z["frame_rate"]) if "frame_rate" in keys else None
    return finish(np.asarray(raw, dtype=float), normalize, names=names, labels=labels,
                  centre=centre, scale=scale,
                   frame_rate=rate)
