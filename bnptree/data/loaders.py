"""Readers that turn files into :class:`~bnptree.MarkerData` (in model units).

``load(path, format=None, **options)`` picks the reader from the extension. Every reader
brings the data to model units with ``MarkerData.from_raw`` (per-frame centring and a
recorded scale, MODEL.md section 8) unless ``normalize=False``.
"""

from __future__ import annotations

import csv
import os

import numpy as np

from ..markers import MarkerData

__all__ = ["FORMATS", "load", "load_bvh", "load_c3d", "load_csv", "load_hopkins", "load_npz"]



def _finish(raw, normalize, names=None, labels=None, frame_rate=None):
    if normalize:
        return MarkerData.from_raw(raw, names=names, labels=labels, frame_rate=frame_rate)
    return MarkerData(raw, names=names, labels=labels, frame_rate=frame_rate)


def load_hopkins(path, coordinates: str = "pixel", flip_y: bool = True,
                 normalize: bool = True) -> MarkerData:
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
    return _finish(raw, normalize, labels=labels)


def load_csv(path, normalize: bool = True, frame_rate=None) -> MarkerData:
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
    return _finish(raw, normalize, names=names, frame_rate=frame_rate)


def load_npz(path, normalize: bool = True) -> MarkerData:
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
    return _finish(np.asarray(raw, dtype=float), normalize, names=names, labels=labels,
                   frame_rate=rate)


def load_bvh(path, **options) -> MarkerData:
    """A BVH motion-capture file with virtual markers (see :func:`bnptree.data.bvh.load_bvh`)."""
    from .bvh import load_bvh as _load

    return _load(path, **options)


def load_c3d(path, **options) -> MarkerData:
    """A C3D file (optional extra ``bnptree[c3d]``; see :func:`bnptree.data.c3d_io.load_c3d`)."""
    from .c3d_io import load_c3d as _load

    return _load(path, **options)


FORMATS = {"bvh": load_bvh, "c3d": load_c3d, "hopkins": load_hopkins, "csv": load_csv,
           "npz": load_npz}
EXTENSIONS = {".bvh": "bvh", ".c3d": "c3d", ".mat": "hopkins", ".csv": "csv", ".npz": "npz"}


def load(path, format: str | None = None, **options) -> MarkerData:
    """Read a file into MarkerData, choosing the reader from ``format`` or the extension.

    Formats: ``bvh``, ``c3d`` (optional extra), ``hopkins`` (.mat), ``csv``, ``npz``. Raises
    FileNotFoundError for a missing file and ValueError for an unknown format or a malformed
    file.
    """
    if not os.path.exists(path):
        raise FileNotFoundError(f"no such file: {path}")
    ext = os.path.splitext(str(path))[1].lower()
    if format is None:
        if ext not in EXTENSIONS:
            raise ValueError(f"cannot tell the format of {path!r} from its extension; pass "
                             f"format= one of {', '.join(FORMATS)}")
        format = EXTENSIONS[ext]
    if format not in FORMATS:
        raise ValueError(f"unknown format {format!r}; supported: {', '.join(FORMATS)}")
    return FORMATS[format](path, **options)
