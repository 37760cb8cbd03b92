"""Data: readers for recordings (BVH, C3D, Hopkins 155, CSV, NPZ), synthetic sets (the arm) and the
paper's occluding bar."""

from .bvh import read_bvh
from .c3d_io import write_c3d
from .loaders import FORMATS, load, load_bvh, load_c3d, load_csv, load_hopkins, load_npz
from .occlusion import bar_edges, bar_mask, occlude
from .synthetic import articulated_arm

__all__ = ["FORMATS", "articulated_arm", "bar_edges", "bar_mask", "load", "load_bvh",
           "load_c3d", "load_csv", "load_hopkins", "load_npz", "occlude", "read_bvh",
           "write_c3d"]
