"""C3D optical motion-capture files (the optional extra ``pip install "bnptree[c3d]"``): a
reader to MarkerData through ezc3d, the biomechanics community's C3D library (or the
``c3d`` package where ezc3d is not installed), and a writer (used by the tests)."""

from __future__ import annotations

import warnings

import numpy as np

from ..core.markers import MarkerData
from .recording import drop_sparse, project, select_frames, strip_prefixes, view_matrix
from .registry import reader

__all__ = ["MODEL_OUTPUTS", "PLANES", "load_c3d", "write_c3d"]

PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2), "yx": (1, 0), "zy": (2, 1), "zx": (2, 0)}
# POINT parameters that list the labels of model outputs stored as points (Vicon Plug-in
# Gait and similar: joint angles, forces, moments, powers, scalars, reactions)
MODEL_OUTPUTS = ("ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS")


def _c3d():
    try:
        import c3d
    except ImportError:  # pragma: no cover - exercised only without the extra
        raise ValueError("reading C3D files needs the optional package 'c3d': "
                         "pip install \"bnptree[c3d]\"") from None
    return c3d


def read_c3d_points(path, backend: str | None = None):
    """``(positions (I, F, 3) with NaN in gaps, names, point rate)`` from a C3D file
    (:func:`read_c3d` without the outputs and units)."""
    xyz, names, rate, _, _ = read_c3d(path, backend)
    return xyz, names, rate


def read_c3d(path, backend: str | None = None):
    """``(positions (I, F, 3) with NaN in gaps, names, point rate, the labels of model
    outputs, units)`` from a C3D file, read with ezc3d (``backend="ezc3d"``, the default
    when it is installed) or the ``c3d`` package (``"c3d"``)."""
    if backend is None:
        try:
            import ezc3d  # noqa: F401
            backend = "ezc3d"
        except ImportError:
            backend = "c3d"
    if backend not in ("ezc3d", "c3d"):
        raise ValueError(f"backend must be 'ezc3d' or 'c3d', got {backend!r}")
    try:
        out = _read_ezc3d(path) if backend == "ezc3d" else _read_c3d_package(path)
    except Exception as exc:  # OSError, struct.error and friends from a missing or damaged file
        raise ValueError(f"{path}: not a readable C3D file ({type(exc).__name__}: {exc})"
                         ) from None
    xyz, names, rate, outputs, units = out
    if xyz.shape[1] == 0:
        raise ValueError(f"{path}: the file has no frames")
    if len(names) != xyz.shape[0]:
        names = [f"marker{i}" for i in range(xyz.shape[0])]
    return xyz, names, rate, outputs, units


def _read_ezc3d(path):
    import ezc3d

    c = ezc3d.c3d(str(path))
    P = c["parameters"]["POINT"]
    names = [str(n).strip() for n in P["LABELS"]["value"]]
    k = 2
    while f"LABELS{k}" in P:  # more than 255 points continue in LABELS2, LABELS3, ...
        names += [str(n).strip() for n in P[f"LABELS{k}"]["value"]]
        k += 1
    rate = float(np.ravel(P["RATE"]["value"])[0])
    pts = np.asarray(c["data"]["points"], dtype=float)  # (4, I, F)
    xyz = np.moveaxis(pts[:3], 0, -1).copy()
    residuals = np.asarray(c["data"]["meta_points"]["residuals"], dtype=float)[0]
    xyz[residuals < 0] = np.nan  # a negative residual marks a gap
    outputs = {str(v).strip() for g in MODEL_OUTPUTS if g in P for v in P[g]["value"]}
    units = str(P["UNITS"]["value"][0]).strip() if "UNITS" in P and P["UNITS"]["value"] else None
    return xyz, names[: xyz.shape[0]], rate, outputs, units


def _read_c3d_package(path):
    c3d = _c3d()
    with open(path, "rb") as fh, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reader = c3d.Reader(fh)
        names = [str(n).strip() for n in reader.point_labels]
        rate = float(reader.point_rate)
        outputs = set()
        for g in MODEL_OUTPUTS:
            param = reader.get(f"POINT:{g}")
            if param is not None:
                outputs |= {str(v).strip() for v in param.string_array}
        units_param = reader.get("POINT:UNITS")
        units = units_param.string_value.strip() if units_param is not None else None
        frames = [p for _, p, _ in reader.read_frames(copy=True)]
    if not frames:  # read_c3d reports it
        return np.zeros((len(names), 0, 3)), names, rate, outputs, units
    pts = np.stack(frames, axis=1)  # (I, F, 5): x, y, z, residual, cameras
    xyz = pts[..., :3].astype(float)
    xyz[pts[..., 3] < 0] = np.nan
    return xyz, names, rate, outputs, units


@reader("c3d", (".c3d",), "C3D optical motion capture (needs the c3d extra)")
def load_c3d(path, view="side", plane: str | None = None, start: int = 0,
             stop: int | None = None, n_frames: int | None = 35, min_observed: float = 0.5,
             drop_empty: bool = True, normalize: bool = True, centre: str = "frame",
             scale: float | str = "auto", outputs: bool = False, backend: str | None = None):
    """A C3D file as :class:`~bnptree.MarkerData`: marker labels (without a subject prefix
    such as ``liu:``) kept as ``names``, gaps as NaN; frames ``start`` to ``stop`` spread to
    ``n_frames`` (None: all); seen from ``view`` (``"side"``, found from the data;
    ``"front"``; ``"3d"`` keeps (I, F, 3); a 2 x 3 matrix; docs/data.md) or projected onto
    ``plane`` (two of x, y, z, e.g. ``"xz"``). Markers observed in fewer than
    ``min_observed`` of the frames are dropped with a warning; with ``drop_empty=False`` a
    marker never observed is an error instead. ``centre`` and ``scale`` go to
    ``MarkerData.from_raw`` (default: each frame centred, for walks). Model outputs that
    a file stores as points (Plug-in Gait's joint angles, forces, moments, powers: the
    labels its POINT parameters list under :data:`MODEL_OUTPUTS`) are left out unless
    ``outputs=True``. ``backend`` picks the library (ezc3d when installed, else ``c3d``);
    the file's point units are kept in ``units``."""
    if plane is not None and plane not in PLANES:
        raise ValueError(f"plane must be one of {', '.join(PLANES)}, got {plane!r}")
    xyz, names, rate, model_outputs, units = read_c3d(path, backend)
    if not outputs and model_outputs:
        keep = np.array([n not in model_outputs for n in names])
        if not keep.any():
            raise ValueError(f"{path}: every point is a model output; outputs=True keeps them")
        xyz, names = xyz[keep], [n for n, k in zip(names, keep, strict=True) if k]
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
        data = MarkerData.from_raw(raw, names=names, frame_rate=rate, centre=centre,
                                   scale=scale)
    else:
        data = MarkerData(raw, names=names, frame_rate=rate)
    data.units = units
    return data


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
