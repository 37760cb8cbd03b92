"""Running chains and keeping their draws: ``sample``, ``resume``, traces, the on-disk store
and the ArviZ export."""

from .export import export_bvh
from .run import resume, sample
from .store import load_trace
from .trace import Trace, read_netcdf

__all__ = ["Trace", "export_bvh", "load_trace", "read_netcdf", "resume", "sample"]
