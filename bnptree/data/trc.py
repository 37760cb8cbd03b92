"""TRC (OpenSim and gait-lab marker files): a plain-text table of 3-D marker positions.

Two header lines of metadata (``DataRate``, ``NumFrames``, ``NumMarkers``, ``Units``, ...),
then ``Frame# Time name1 (tab) (tab) name2 ...`` with each marker name over three columns, a
line ``X1 Y1 Z1 X2 ...``, then one row per frame. Real files separate the metadata by runs
of tabs and pad them with spaces, may put a blank line before the rows, and leave cells
empty in gaps; the reader copes with each.
"""

from __future__ import annotations

import numpy as np

from ..core.markers import MarkerData
from .recording import drop_sparse, project, select_frames, strip_prefixes, view_matrix
from .registry import reader

__all__ = ["load_trc", "read_trc"]


def read_trc(path):
    """``(positions (I, F, 3) with NaN in gaps, names, metadata dict)`` from a TRC file."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            lines = fh.read().splitlines()
    except OSError as exc:
        raise ValueError(f"{path}: not readable ({exc})") from None
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        raise ValueError(f"{path}: not a TRC file (no PathFileType header)")
    keys, values = lines[1].split(), lines[2].split()
    if len(keys) != len(values):
        raise ValueError(f"{path}: the metadata line has {len(values)} values for "
                         f"{len(keys)} names")
    meta = dict(zip(keys, values, strict=True))
    head = [c.strip() for c in lines[3].split("\t")]
    if len(head) < 3 or head[0] != "Frame#":
        raise ValueError(f"{path}: line 4 must start with Frame# and Time, then the markers")
    names = [c for c in head[2:] if c]
    if not names:
        raise ValueError(f"{path}: the file names no markers")
    rows = []
    for n, line in enumerate(lines[5:], start=6):
        if not line.strip():
            continue
        cells = line.split("\t")
        if len(cells) < 2 + 3 * len(names):
            raise ValueError(f"{path}, line {n}: {len(cells)} cells, expected "
                             f"{2 + 3 * len(names)} (Frame#, Time and x, y, z of "
                             f"{len(names)} markers); is the file truncated?")
        try:
            rows.append([float(c) if c.strip() else np.nan
                         for c in cells[2: 2 + 3 * len(names)]])
        except ValueError:
            raise ValueError(f"{path}, line {n}: a cell is not a number") from None
    if not rows:
        raise ValueError(f"{path}: the file has no frames")
    frames = int(float(meta.get("NumFrames", len(rows))))
    if len(rows) < frames:
        raise ValueError(f"{path}: {len(rows)} rows for NumFrames {frames}; is the file "
                         "truncated?")
    xyz = np.array(rows).reshape(len(rows), len(names), 3).transpose(1, 0, 2)
    return xyz, strip_prefixes(names), meta


@reader("trc", (".trc",), "TRC marker trajectories (OpenSim, gait labs)")
def load_trc(path, view="side", start: int = 0, stop: int | None = None,
             n_frames: int | None = 35, min_observed: float = 0.5, normalize: bool = True,
             centre: str = "frame", scale: float | str = "auto") -> MarkerData:
    """A TRC file as :class:`~bnptree.MarkerData`: frames ``start`` to ``stop`` spread to
    ``n_frames`` (None: all), markers observed in fewer than ``min_observed`` of them
    dropped (with a warning), seen from ``view`` (``"side"``, found from the data;
    ``"front"``; ``"3d"`` keeps (I, F, 3); or a 2 x 3 matrix; docs/data.md). ``centre`` and
    ``scale`` go to ``MarkerData.from_raw``; the file's ``Units`` are kept in ``units``."""
    xyz, names, meta = read_trc(path)
    frames = select_frames(xyz.shape[1], start, stop, n_frames)
    xyz, names = drop_sparse(xyz[:, frames], names, path, min_observed)
    P = view_matrix(xyz, view)
    raw = xyz if P is None else project(xyz, P, path)
    rate = float(meta["DataRate"]) if "DataRate" in meta else None
    if normalize:
        data = MarkerData.from_raw(raw, names=names, frame_rate=rate, centre=centre,
                                   scale=scale)
    else:
        data = MarkerData(raw, names=names, frame_rate=rate)
    data.units = meta.get("Units")
    return data
