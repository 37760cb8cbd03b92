"""A chain's draws as a structure of arrays (:class:`ChainRecord`), built draw by draw
(:class:`RecordBuilder`) and written atomically.

Per-node fields of all draws are concatenated (draws have different numbers of nodes),
per-datum fields stacked, scalars kept per draw."""

from __future__ import annotations

import dataclasses
import json
import os

import numpy as np

__all__ = ['ChainRecord', 'RecordBuilder']


@dataclasses.dataclass
class ChainRecord:
    """The draws of one chain (structure of arrays; see the module docstring)."""

    chain: int
    n_nodes: np.ndarray  # (D,) K+1 of each draw
    node: dict  # field -> (sum of K+1, ...)
    datum: dict  # field -> (D, I, ...)
    scalar: dict  # field -> (D,)
    move_names: list
    counts: np.ndarray  # (D, n_moves, 2) proposed, accepted
    warmup: np.ndarray  # (D,) bool
    rng_state: dict | None = None  # the chain's generator state after the last draw
    # replica exchange: the hot rungs' states after the last draw, as
    # {"<rung>__<field>": array} (rung 1, 2, ...; empty without a ladder)
    replicas: dict = dataclasses.field(default_factory=dict)

    @property
    def n_draws(self) -> int:
        return int(self.n_nodes.size)

    def state_fields(self, d: int) -> dict:
        """The fields of draw ``d`` as a dict (for ``StateClass(**fields)``)."""
        off = np.concatenate([[0], np.cumsum(self.n_nodes)])
        out = {k: np.array(v[off[d]: off[d + 1]]) for k, v in self.node.items()}
        out.update({k: np.array(v[d]) for k, v in self.datum.items()})
        out.update({k: float(v[d]) for k, v in self.scalar.items() if k not in ("lp", "loglik")})
        return out

    def replica_states(self, state_class) -> list:
        """The hot rungs' states after the last draw (replica exchange; [] without)."""
        rungs: dict = {}
        for key, v in self.replicas.items():
            r, field = key.split("__", 1)
            rungs.setdefault(int(r), {})[field] = float(v) if np.ndim(v) == 0 else np.array(v)
        return [state_class(**rungs[r]) for r in sorted(rungs)]

    @classmethod
    def concat(cls, parts: list[ChainRecord]) -> ChainRecord:
        if len(parts) == 1:
            return parts[0]
        names = list(dict.fromkeys(n for p in parts for n in p.move_names))
        counts = []
        for p in parts:
            c = np.zeros((p.n_draws, len(names), 2), dtype=np.int64)
            for j, n in enumerate(p.move_names):
                c[:, names.index(n)] = p.counts[:, j]
            counts.append(c)
        return cls(
            chain=parts[0].chain,
            n_nodes=np.concatenate([p.n_nodes for p in parts]),
            node={k: np.concatenate([p.node[k] for p in parts]) for k in parts[0].node},
            datum={k: np.concatenate([p.datum[k] for p in parts]) for k in parts[0].datum},
            scalar={k: np.concatenate([p.scalar[k] for p in parts]) for k in parts[0].scalar},
            move_names=names,
            counts=np.concatenate(counts),
            warmup=np.concatenate([p.warmup for p in parts]),
            rng_state=parts[-1].rng_state,
            replicas=parts[-1].replicas,
        )

    # -- disk -----------------------------------------------------------------------------
    def save(self, path: str) -> None:
        """Write atomically: to a temporary file, fsync, then rename into place."""
        arrays = {"n_nodes": self.n_nodes, "counts": self.counts, "warmup": self.warmup}
        arrays.update({f"node__{k}": v for k, v in self.node.items()})
        arrays.update({f"datum__{k}": v for k, v in self.datum.items()})
        arrays.update({f"scalar__{k}": v for k, v in self.scalar.items()})
        arrays.update({f"replica__{k}": v for k, v in self.replicas.items()})
        meta = {"chain": self.chain, "move_names": self.move_names,
                "rng_state": _jsonable(self.rng_state)}
        arrays["meta"] = np.array(json.dumps(meta))
        os.makedirs(os.path.dirname(path), exist_ok=True)
        tmp = path + ".tmp"
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        _fsync_dir(os.path.dirname(path))

    @classmethod
    def load(cls, path: str) -> ChainRecord:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            get = {k: z[k] for k in z.files}
        pick = lambda prefix: {k[len(prefix):]: v for k, v in get.items()  # noqa: E731
                               if k.startswith(prefix)}
        return cls(chain=int(meta["chain"]), n_nodes=get["n_nodes"], node=pick("node__"),
                   datum=pick("datum__"), scalar=pick("scalar__"),
                   move_names=list(meta["move_names"]), counts=get["counts"],
                   warmup=get["warmup"], rng_state=meta["rng_state"],
                   replicas=pick("replica__"))


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def _fsync_dir(path: str) -> None:
    try:
        fd = os.open(path or ".", os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


class RecordBuilder:
    """Accumulates draws of one chain into a :class:`ChainRecord`."""

    def __init__(self, chain: int, model):
        self.chain = chain
        self.node_fields = ("parents",) + tuple(model.node_fields)
        self.datum_fields = ("indicators",) + tuple(model.datum_fields)
        self.scalar_fields = tuple(model.scalar_fields)
        self.rows = []

    def add(self, state, lp: float, loglik: float, info, warmup: bool) -> None:
        self.rows.append((state, lp, loglik, dict(info.counts) if info is not None else {},
                          warmup))

    def __len__(self) -> int:
        return len(self.rows)

    def build(self, rng_state, replicas=()) -> ChainRecord:
        """The draws so far as a record (and the builder emptied); ``replicas``: the hot
        rungs' current states under replica exchange, kept for a resume."""
        states = [r[0] for r in self.rows]
        node = {f: np.concatenate([getattr(s, f) for s in states]) for f in self.node_fields}
        # a datum field may be None in states that do not use it (e.g. no imputation)
        datum = {f: np.stack([getattr(s, f) for s in states]) for f in self.datum_fields
                 if states and getattr(states[0], f) is not None}
        scalar = {f: np.array([getattr(s, f) for s in states], dtype=float)
                  for f in self.scalar_fields}
        scalar["lp"] = np.array([r[1] for r in self.rows], dtype=float)
        scalar["loglik"] = np.array([r[2] for r in self.rows], dtype=float)
        names = list(dict.fromkeys(n for r in self.rows for n in r[3]))
        counts = np.zeros((len(self.rows), len(names), 2), dtype=np.int64)
        for d, r in enumerate(self.rows):
            for n, pa in r[3].items():
                counts[d, names.index(n)] = pa
        rec = ChainRecord(self.chain, np.array([s.parents.size for s in states], dtype=np.int64),
                          node, datum, scalar, names, counts,
                          np.array([r[4] for r in self.rows], dtype=bool), rng_state,
                          self._replica_arrays(replicas))
        self.rows = []
        return rec

    def _replica_arrays(self, replicas) -> dict:
        out = {}
        for r, st in enumerate(replicas, start=1):
            for f in self.node_fields + self.datum_fields + self.scalar_fields:
                v = getattr(st, f)
                if v is not None:
                    out[f"{r}__{f}"] = np.asarray(v)
        return out
