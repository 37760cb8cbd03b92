"""C3D optical motion-capture files through the ``c3d`` package (the optional extra
``pip install "bnptree[c3d]"``): a reader to MarkerData and a writer (used by the tests)."""

from __future__ import annotations

import warnings

import numpy as np

from ..core.markers import MarkerData
from .recording import drop_sparse, project, select_frames, strip_prefixes, view_matrix
from .registry import reader

__all__ = ["PLANES", "load_c3d", "write_c3d"]

PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2), "yx": (1, 0), "zy": (2, 1), "zx": (2, 0)}


def _c3d():
    try:
        import c3d
    except ImportError:  # pragma: no cover - exercised only without the extra
        raise ValueError("reading C3D files needs the optional package 'c3d': "
                         "pip install \"bnptree[c3d]\"") from None
    return c3d


def read_c3d_points(path):
    """``(positions (I, F, 3) with NaN in gaps, names, point rate)`` from a C3D file."""
    c3d = _c3d()
    try:
        with open(path, "rb") as fh, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            reader = c3d.Reader(fh)
            names = [str(n).strip() for n in reader.point_labels]
            rate = float(reader.point_rate)
            frames = [p for _, p, _ in reader.read_frames(copy=True)]
    except (OSError, ValueError, KeyError, IndexError, EOFError, AssertionError) as exc:
        raise ValueError(f"{path}: not a readable C3D file ({exc})") from None
    except Exception as exc:  # struct.error and friends from a damaged file
        raise ValueError(f"{path}: not a readable C3D file ({type(exc).__name__}: {exc})"
                         ) from None
    if not frames:
        raise ValueError(f"{path}: the file has no frames")
    pts = np.stack(frames, axis=1)  # (I, F, 5): x, y, z, residual, cameras
    xyz = pts[..., :3].astype(float)
    xyz[pts[..., 3] < 0] = np.nan  # a negative residual marks a gap
    if len(names) != xyz.shape[0]:
        names = [f"marker{i}" for i in range(xyz.shape[0])]
    return xyz, names, rate


@reader("c3d", (".c3d",), "C3D optical motion capture (needs the c3d extra)")
def load_c3d(path, view="side", plane: str | None = None, start: int = 0,
             stop: int | None = None, n_frames: int | None = 35, min_observed: float = 0.5,
             drop_empty: bool = True, normalize: bool = True, centre: str = "frame",
             scale: float | str = "auto"):
    """A C3D file as :class:`~bnptree.MarkerData`: marker labels (without a subject prefix
    such as ``liu:``) kept as ``names``, gaps as NaN; frames ``start`` to ``stop`` spread to
    ``n_frames`` (None: all); seen from ``view`` (``"side"``, found from the data;
    ``"front"``; ``"3d"`` keeps (I, F, 3); a 2 x 3 matrix; docs/data.md) or projected onto
    ``plane`` (two of x, y, z, e.g. ``"xz"``). Markers observed in fewer than
    ``min_observed`` of the frames are dropped with a warning; with ``drop_empty=False`` a
    marker never observed is an error instead. ``centre`` and ``scale`` go to
    ``MarkerData.from_raw`` (default: each frame centred, for walks)."""
    if plane is not None and plane not in PLANES:
        raise ValueError(f"plane must be one of {', '.join(PLANES)}, got {plane!r}")
    xyz, names, rate = read_c3d_points(path)
    names = strip_prefixes(names)
    xyz = xyz[:, select_frames(xyz.shape[1], start, stop, n_frames)]
    seen = ~np.all(np.isnan(xyz[..., 0]), axis=1)
    if not drop_empty and not seen.all():
        raise ValueError(f"{path}: marker {names[int(np.argmin(seen))]!r} is never observed")
    if not seen.any():
        raise ValueError(f"{path}: no marker is observed in any frame")
    xyz, names = drop_sparse(xyz, names, path, min_observed)
    if plane is not None:
        raw = xyz[..., list(PLANES[plane])]
    else:
        P = view_matrix(xyz, view)
        raw = xyz if P is None else project(xyz, P, path)
    if normalize:
        return MarkerData.from_raw(raw, names=names, frame_rate=rate, centre=centre,
                                   scale=scale)
    return MarkerData(raw, names=names, frame_rate=rate)


def write_c3d(path, positions, names=None, rate: float = 100.0) -> None:
    """Write 3-D marker positions (I, F, 3), NaN for gaps, to a C3D file."""
    c3d = _c3d()
    x = np.asarray(positions, dtype=float)
    if x.ndim != 3 or x.shape[2] != 3:
        raise ValueError(f"positions must have shape (I, F, 3), got {x.shape}")
    I, F, _ = x.shape
    names = [f"marker{i}" for i in range(I)] if names is None else [str(n) for n in names]
    if len(names) != I:
        raise ValueError(f"need {I} names, got {len(names)}")
    writer = c3d.Writer(point_rate=float(rate))
    frames = []
    for f in range(F):
        p = np.zeros((I, 5), dtype=np.float32)
        gap = np.isnan(x[:, f, 0])
        p[:, :3] = np.where(gap[:, None], 0.0, x[:, f])
        p[gap, 3] = -1.0
        frames.append((p, np.zeros((0, 0), dtype=np.float32)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "no analog data": markers only, by design
        writer.add_frames(frames)
        writer.set_point_labels(names)
        with open(path, "wb") as fh:
            writer.write(fh)
