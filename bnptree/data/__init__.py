"""Data: readers for recordings (Hopkins 155, CSV, NPZ), synthetic sets (the arm) and the
paper's occluding bar."""

from .loaders import FORMATS, load, load_csv, load_hopkins, load_npz
from .occlusion import bar_edges, bar_mask, occlude
from .synthetic import articulated_arm

__all__ = ["FORMATS", "articulated_arm", "bar_edges", "bar_mask", "load", "load_csv",
           "load_hopkins", "load_npz", "occlude"]
