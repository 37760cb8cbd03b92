"""Traces: every draw's full state (exact reconstruction), summaries, and ArviZ export.

A chain's draws are held as a :class:`ChainRecord`, a structure of arrays in which per-node
fields of all draws are concatenated (draws have different numbers of nodes) and per-datum
fields are stacked. :class:`Trace` gathers the chains and exposes fixed-size summaries as
``(chain, draw, ...)`` arrays: node-level arrays are padded with NaN along a ``node``
dimension. ``Trace.to_arviz()`` returns ``arviz.InferenceData`` under ArviZ 0.x and
``xarray.DataTree`` under ArviZ 1.x.

The on-disk store (see ``docs/sampling.md``) is a directory of ``.npz`` segments, one per
checkpoint and chain, each written to a temporary name and renamed into place, so appending
is atomic and a killed run leaves only complete segments.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import os
import pickle

import numpy as np

from ..core import tree as _tree

__all__ = ["ChainRecord", "Trace", "load_trace"]

RUN_FILE = "run.pkl"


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
        )

    # -- disk -----------------------------------------------------------------------------
    def save(self, path: str) -> None:
        """Write atomically: to a temporary file, fsync, then rename into place."""
        arrays = {"n_nodes": self.n_nodes, "counts": self.counts, "warmup": self.warmup}
        arrays.update({f"node__{k}": v for k, v in self.node.items()})
        arrays.update({f"datum__{k}": v for k, v in self.datum.items()})
        arrays.update({f"scalar__{k}": v for k, v in self.scalar.items()})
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
                   warmup=get["warmup"], rng_state=meta["rng_state"])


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
        self.rows = []

    def add(self, state, lp: float, loglik: float, info, warmup: bool) -> None:
        self.rows.append((state, lp, loglik, dict(info.counts) if info is not None else {},
                          warmup))

    def __len__(self) -> int:
        return len(self.rows)

    def build(self, rng_state) -> ChainRecord:
        states = [r[0] for r in self.rows]
        node = {f: np.concatenate([getattr(s, f) for s in states]) for f in self.node_fields}
        # a datum field may be None in states that do not use it (e.g. no imputation)
        datum = {f: np.stack([getattr(s, f) for s in states]) for f in self.datum_fields
                 if states and getattr(states[0], f) is not None}
        scalar = {"growth": np.array([s.growth for s in states], dtype=float),
                  "lp": np.array([r[1] for r in self.rows], dtype=float),
                  "loglik": np.array([r[2] for r in self.rows], dtype=float)}
        names = list(dict.fromkeys(n for r in self.rows for n in r[3]))
        counts = np.zeros((len(self.rows), len(names), 2), dtype=np.int64)
        for d, r in enumerate(self.rows):
            for n, pa in r[3].items():
                counts[d, names.index(n)] = pa
        rec = ChainRecord(self.chain, np.array([s.parents.size for s in states], dtype=np.int64),
                          node, datum, scalar, names, counts,
                          np.array([r[4] for r in self.rows], dtype=bool), rng_state)
        self.rows = []
        return rec


class Trace:
    """Draws of several chains of one run, with summaries and ArviZ export.

    Attributes
    ----------
    records : list of ChainRecord
        The raw draws (warm-up included, flagged).
    model, data
        What was sampled.
    state_class : type
        The model's state type (to rebuild states exactly).
    """

    def __init__(self, records, model, data, state_class, settings=None):
        self.records = sorted(records, key=lambda r: r.chain)
        self.model = model
        self.data = data
        self.state_class = state_class
        self.settings = dict(settings or {})
        self._summary = None

    # -- access ---------------------------------------------------------------------------
    @property
    def n_chains(self) -> int:
        return len(self.records)

    @property
    def n_draws(self) -> int:
        """Post-warm-up draws per chain (the smallest over chains)."""
        return min(int((~r.warmup).sum()) for r in self.records)

    def _index(self, chain: int, draw: int) -> int:
        rec = self.records[chain]
        kept = np.flatnonzero(~rec.warmup)
        return int(kept[draw])

    def state(self, chain: int, draw: int):
        """The exact state of a post-warm-up draw."""
        rec = self.records[chain]
        return self.state_class(**rec.state_fields(self._index(chain, draw)))

    def states(self, chain: int):
        """Iterate over a chain's post-warm-up states."""
        for d in range(self.n_draws):
            yield self.state(chain, d)

    def map_state(self):
        """The post-warm-up draw with the highest log joint, as a state."""
        lp = self.sample_stats["lp"]
        c, d = np.unravel_index(int(np.nanargmax(lp)), lp.shape)
        return self.state(int(c), int(d))

    # -- summaries ------------------------------------------------------------------------
    def _compute(self):
        C, D = self.n_chains, self.n_draws
        Kmax = max(int(r.n_nodes.max()) for r in self.records)
        I = self.data.n_markers
        post, stats = {}, {}
        first = self.state(0, 0)
        node_fields = [f for f in self.model.node_fields]
        post["n_sticks"] = np.zeros((C, D), dtype=np.int64)
        post["depth"] = np.zeros((C, D), dtype=np.int64)
        post["growth"] = np.zeros((C, D))
        post["indicators"] = np.zeros((C, D, I), dtype=np.int64)
        post["node_parent"] = np.full((C, D, Kmax), np.nan)
        post["node_size"] = np.full((C, D, Kmax), np.nan)
        for f in node_fields:
            shape = np.asarray(getattr(first, f)).shape[1:]
            post[f"node_{f}"] = np.full((C, D, Kmax) + shape, np.nan)
        extra = None
        for c in range(C):
            rec = self.records[c]
            kept = np.flatnonzero(~rec.warmup)[:D]
            for d, idx in enumerate(kept):
                st = self.state_class(**rec.state_fields(int(idx)))
                K1 = st.parents.size
                post["n_sticks"][c, d] = K1 - 1
                post["depth"][c, d] = _tree.tree_depth(st.parents)
                post["growth"][c, d] = st.growth
                post["indicators"][c, d] = st.indicators
                post["node_parent"][c, d, :K1] = st.parents
                post["node_size"][c, d, :K1] = np.bincount(st.indicators, minlength=K1)
                for f in node_fields:
                    post[f"node_{f}"][c, d, :K1] = getattr(st, f)
                summ = self.model.trace_summaries(st, self.data)
                if extra is None:
                    extra = {k: np.full((C, D) + np.shape(v), np.nan) for k, v in summ.items()}
                for k, v in summ.items():
                    extra[k][c, d] = v
            stats.setdefault("lp", np.zeros((C, D)))[c] = rec.scalar["lp"][kept]
            stats.setdefault("loglik", np.zeros((C, D)))[c] = rec.scalar["loglik"][kept]
        post.update(extra or {})
        names = list(dict.fromkeys(n for r in self.records for n in r.move_names))
        for n in names:
            acc = np.full((C, D), np.nan)
            prop = np.zeros((C, D), dtype=np.int64)
            for c, rec in enumerate(self.records):
                if n not in rec.move_names:
                    continue
                kept = np.flatnonzero(~rec.warmup)[:D]
                pa = rec.counts[kept, rec.move_names.index(n)]
                prop[c] = pa[:, 0]
                with np.errstate(invalid="ignore", divide="ignore"):
                    acc[c] = np.where(pa[:, 0] > 0, pa[:, 1] / np.maximum(pa[:, 0], 1), np.nan)
            stats[f"accept_{n}"] = acc
            stats[f"proposed_{n}"] = prop
        self._summary = (post, stats)

    @property
    def posterior(self) -> dict:
        """Summaries as ``(chain, draw, ...)`` arrays: ``n_sticks``, ``depth``, ``growth``,
        ``indicators``, padded ``node_*`` arrays, and the model's per-marker summaries."""
        if self._summary is None:
            self._compute()
        return self._summary[0]

    @property
    def sample_stats(self) -> dict:
        """``lp`` (log joint), ``loglik``, and ``accept_<move>`` / ``proposed_<move>``."""
        if self._summary is None:
            self._compute()
        return self._summary[1]

    def acceptance_rates(self, invalid: bool = True) -> dict:
        """Overall acceptance rate of every move (post-warm-up draws, all chains).

        ``invalid=False`` leaves out the counts of picks a move could not propose
        (split-merge's ``.merge_invalid``, the neighbour split-merge's ``.invalid``), whose
        rate is 0 by construction.
        """
        out = {}
        st = self.sample_stats
        for k in st:
            if k.startswith("proposed_"):
                n = k[len("proposed_"):]
                if not invalid and n.endswith("invalid"):
                    continue
                prop = st[k].sum()
                acc = np.nansum(st[f"accept_{n}"] * st[k])
                out[n] = float(acc / prop) if prop else float("nan")
        return out

    # -- ArviZ ----------------------------------------------------------------------------
    def _dims(self):
        dims = {"indicators": ["marker"], "node_parent": ["node"], "node_size": ["node"]}
        declared = self.model.trace_dims(self.data)
        for k, v in self.posterior.items():
            if k in dims:
                continue
            if k in declared:
                dims[k] = list(declared[k])
            elif k.startswith("node_"):
                dims[k] = ["node"] + [f"{k}_dim{j}" for j in range(v.ndim - 3)]
            elif v.ndim > 2:
                dims[k] = [f"{k}_dim{j}" for j in range(v.ndim - 2)]
        return dims

    def to_xarray(self) -> dict:
        """The groups as ``xarray.Dataset`` objects (posterior, sample_stats, observed_data)."""
        import xarray as xr

        C, D = self.n_chains, self.n_draws
        coords = {"chain": np.arange(C), "draw": np.arange(D)}
        dims = self._dims()

        def ds(group: dict, dimmap: dict):
            return xr.Dataset({k: (("chain", "draw") + tuple(dimmap.get(k, [])), v)
                               for k, v in group.items()}, coords=coords)

        pos = np.asarray(self.data.positions)
        # (marker, frame, coordinate) or (marker, coordinate); the data name the coordinate
        obs_dims = ("marker", "frame")[: pos.ndim - 1] + (self.data.coordinate_dim,)
        obs = xr.Dataset({"positions": (obs_dims, pos)})
        return {"posterior": ds(self.posterior, dims),
                "sample_stats": ds(self.sample_stats, {}), "observed_data": obs}

    def to_arviz(self):
        """``arviz.InferenceData`` (ArviZ 0.x) or ``xarray.DataTree`` (ArviZ 1.x)."""
        import arviz as az

        groups = self.to_xarray()
        if int(az.__version__.split(".")[0]) >= 1:
            import xarray as xr

            return xr.DataTree.from_dict(groups)
        return az.InferenceData(**groups)

    def to_netcdf(self, path: str) -> str:
        """Write the ArviZ export to a netCDF file; read it back with :func:`read_netcdf`."""
        self.to_arviz().to_netcdf(path)
        return path

    def __repr__(self) -> str:
        return (f"Trace(chains={self.n_chains}, draws={self.n_draws}, "
                f"model={type(self.model).__name__})")


def read_netcdf(path: str):
    """Read a file written by :meth:`Trace.to_netcdf` (InferenceData or DataTree)."""
    import arviz as az

    if int(az.__version__.split(".")[0]) >= 1:
        import xarray as xr

        return xr.open_datatree(path)
    return az.from_netcdf(path)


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
