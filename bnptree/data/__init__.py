"""Data: readers for recordings (BVH, C3D, Hopkins 155, CSV, NPZ) through one registry of
formats (:func:`formats`, :func:`load`), synthetic sets (the arm) and the paper's occluding
bar.

The readers register when this package is imported; the synthetic sets and the occluding
bar, which need the models, are imported on first use."""

import importlib

from .bvh import load_bvh, read_bvh
from .bvh_write import write_bvh
from .c3d_io import load_c3d, write_c3d
from .loaders import load_csv, load_hopkins, load_npz
from .registry import Format, format_of, formats, load, reader
from .trc import load_trc, read_trc

_LAZY = {"articulated_arm": "synthetic", "articulated_arm_3d": "synthetic",
         "bar_edges": "occlusion", "bar_mask": "occlusion", "occlude": "occlusion"}

__all__ = ["Format", "articulated_arm", "articulated_arm_3d", "bar_edges", "bar_mask",
           "format_of", "formats", "load", "load_bvh", "load_c3d", "load_csv", "load_hopkins",
           "load_npz", "load_trc", "occlude", "read_bvh", "read_trc", "reader", "write_bvh",
           "write_c3d"]


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
