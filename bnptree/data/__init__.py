"""Data: readers for recordings (Hopkins 155, CSV, NPZ) and synthetic sets (the arm)."""

from .loaders import FORMATS, load, load_csv, load_hopkins, load_npz
from .synthetic import articulated_arm

__all__ = ["FORMATS", "articulated_arm", "load", "load_csv", "load_hopkins", "load_npz"]
