"""The on-disk store of a run (docs/sampling.md): ``run.pkl`` (model, data, kernel,
settings) and a directory per chain of ``.npz`` segments, one per checkpoint, each written
to a temporary name and renamed into place, so appending is atomic and a killed run leaves
only complete segments."""

from __future__ import annotations

import importlib
import os
import pickle

from .record import ChainRecord
from .trace import Trace

__all__ = ['load_trace', 'read_chain', 'read_run', 'segment_path', 'write_run']

RUN_FILE = "run.pkl"


# -- the on-disk store --------------------------------------------------------------------
def segment_path(root: str, chain: int, end: int) -> str:
    return os.path.join(root, f"chain-{chain:03d}", f"draws-{end:09d}.npz")


def write_run(root: str, payload: dict) -> None:
    os.makedirs(root, exist_ok=True)
    tmp = os.path.join(root, RUN_FILE + ".tmp")
    with open(tmp, "wb") as fh:
        pickle.dump(payload, fh)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, os.path.join(root, RUN_FILE))


def read_run(root: str) -> dict:
    path = os.path.join(root, RUN_FILE)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{root} is not a bnptree trace store (no {RUN_FILE})")
    with open(path, "rb") as fh:
        return pickle.load(fh)


def read_chain(root: str, chain: int) -> ChainRecord | None:
    """All complete segments of one chain, concatenated (None if it has none)."""
    folder = os.path.join(root, f"chain-{chain:03d}")
    if not os.path.isdir(folder):
        return None
    files = sorted(f for f in os.listdir(folder) if f.endswith(".npz"))
    if not files:
        return None
    return ChainRecord.concat([ChainRecord.load(os.path.join(folder, f)) for f in files])


def load_trace(path: str) -> Trace:
    """Read a checkpoint store written by ``bnptree.sample(..., checkpoint=path)``."""
    run = read_run(path)
    records = [r for c in range(run["settings"]["chains"]) if (r := read_chain(path, c))]
    if not records:
        raise ValueError(f"{path} holds no draws yet")
    module, name = run["state_class"]
    state_class = getattr(importlib.import_module(module), name)
    return Trace(records, run["model"], run["data"], state_class, run["settings"])
