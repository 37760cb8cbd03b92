"""The fitted skeleton out of a trace: the MAP draw (or any draw) as a BVH file
(docs/data.md, "The skeleton out")."""

from __future__ import annotations

from ..data.bvh_write import write_bvh
from ..engine.protocols import Skeletal

__all__ = ["DEFAULT_FRAME_TIME", "export_bvh"]

DEFAULT_FRAME_TIME = 1 / 30  # seconds, where the data do not record a frame rate


def export_bvh(trace, path, *, chain: int | None = None, draw: int | None = None,
               units: str = "data", tol: float = 0.0) -> str:
    """Write the highest-log-joint draw of ``trace`` (or draw ``draw`` of ``chain``) as a
    BVH file: one joint per stick, nested as the tree, offsets from the stick lengths and
    per-frame rotation (and, where a joint moves off its parent's end, position) channels;
    ``units="data"`` in the data's own units, ``"model"`` in the model's. Returns the path.
    """
    if not isinstance(trace.model, Skeletal):
        raise ValueError(f"{type(trace.model).__name__} has no skeleton to export")
    if (chain is None) != (draw is None):
        raise ValueError("give both chain and draw, or neither (the MAP draw)")
    if chain is None:
        state = trace.map_state()
    else:
        if not (0 <= chain < trace.n_chains and 0 <= draw < trace.n_draws):
            raise ValueError(f"chain must be in [0, {trace.n_chains}) and draw in "
                             f"[0, {trace.n_draws}), got {chain}, {draw}")
        state = trace.state(chain, draw)
    rate = trace.data.frame_rate
    frame_time = DEFAULT_FRAME_TIME if rate is None else 1.0 / float(rate)
    return write_bvh(path, trace.model.skeleton(state, trace.data, units), frame_time, tol)
