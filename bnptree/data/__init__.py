"""Data: readers for recordings (BVH, C3D, Hopkins 155, CSV, NPZ) through one registry of
formats (:func:`formats`, :func:`load`), synthetic sets (the arm) and the paper's occluding
bar."""

from .bvh import load_bvh, read_bvh
from .c3d_io import load_c3d, write_c3d
from .loaders import load_csv, load_hopkins, load_npz
from .occlusion import bar_edges, bar_mask, occlude
from .registry import Format, format_of, formats, load, reader
from .synthetic import articulated_arm

__all__ = ["Format", "articulated_arm", "bar_edges", "bar_mask", "format_of", "formats", "load",
           "load_bvh", "load_c3d", "load_csv", "load_hopkins", "load_npz", "occlude", "read_bvh",
           "reader", "write_c3d"]
