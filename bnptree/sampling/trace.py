"""Traces: every draw's full state (exact reconstruction), summaries, and the ArviZ export.

:class:`Trace` gathers the chains' records (:mod:`.record`) and exposes fixed-size summaries
as ``(chain, draw, ...)`` arrays: node-level arrays are padded with NaN along a ``node``
dimension. ``Trace.to_arviz()`` returns ``arviz.InferenceData`` under ArviZ 0.x and
``xarray.DataTree`` under ArviZ 1.x."""

from __future__ import annotations

import warnings

import numpy as np

from ..core import tree as _tree

__all__ = ['Trace', 'read_netcdf']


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

    def map_index(self, n_sticks="modal") -> tuple[int, int]:
        """``(chain, draw)`` of :meth:`map_state`."""
        lp = np.array(self.sample_stats["lp"], dtype=float)
        if n_sticks is not None:
            K = np.asarray(self.posterior["n_sticks"])
            if isinstance(n_sticks, str):
                if n_sticks != "modal":
                    raise ValueError(f"n_sticks must be 'modal', an integer or None, got "
                                     f"{n_sticks!r}")
                values, counts = np.unique(K, return_counts=True)
                n_sticks = int(values[np.argmax(counts)])  # ties: the fewest sticks
            if not (K == n_sticks).any():
                raise ValueError(f"no post-warm-up draw has {n_sticks} sticks "
                                 f"(the draws have {sorted(set(K.ravel().tolist()))})")
            lp = np.where(K == n_sticks, lp, -np.inf)
        c, d = np.unravel_index(int(np.nanargmax(lp)), lp.shape)
        return int(c), int(d)

    def map_state(self, n_sticks="modal"):
        """The post-warm-up draw with the highest log joint, as a state: among the draws
        with the most frequent number of sticks (``"modal"``), with ``n_sticks`` sticks, or
        among all draws (``None``).

        Log joints of states with different numbers of sticks are densities in spaces of
        different dimension: a change of the data's units shifts them by an amount that
        grows with the number of sticks (docs/model.md section 8), so only within one K does
        "highest" not depend on the units."""
        return self.state(*self.map_index(n_sticks))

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
        for f in self.model.scalar_fields:
            post[f] = np.zeros((C, D))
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
                for f in self.model.scalar_fields:
                    post[f][c, d] = getattr(st, f)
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
        """Summaries as ``(chain, draw, ...)`` arrays: ``n_sticks``, ``depth``, the model's
        scalar fields (``growth``, ...),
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

    def move_counts(self, invalid: bool = True) -> dict:
        """``{move: (proposed, accepted)}`` summed over the post-warm-up draws of all chains
        (``invalid=False``: without the picks a move could not propose). For the Gibbs
        indicators, proposed counts marker visits and accepted the markers that changed
        node."""
        out = {}
        st = self.sample_stats
        for k in st:
            if k.startswith("proposed_"):
                n = k[len("proposed_"):]
                if not invalid and n.endswith("invalid"):
                    continue
                prop = int(st[k].sum())
                acc = int(round(float(np.nansum(st[f"accept_{n}"] * st[k]))))
                out[n] = (prop, acc)
        return out

    def acceptance_rates(self, invalid: bool = True) -> dict:
        """Overall acceptance rate of every move (post-warm-up draws, all chains).

        ``invalid=False`` leaves out the counts of picks a move could not propose
        (split-merge's ``.merge_invalid``, the neighbour split-merge's ``.invalid``), whose
        rate is 0 by construction.
        """
        return {n: a / p if p else float("nan")
                for n, (p, a) in self.move_counts(invalid).items()}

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

    def to_xarray(self, nodes: bool = False) -> dict:
        """The groups as ``xarray.Dataset`` objects (posterior, sample_stats, observed_data).

        The posterior holds what is comparable across draws: the number of sticks and the
        depth, and the scalars and per-marker summaries in which every entry varies (an entry
        that never changes has no R-hat or ESS). ``nodes=True`` adds everything else: what
        is labelled by node, whose labels differ between draws (the ``indicators`` and the
        ``node_*`` arrays, padded with NaN), and the constant entries. So
        ``az.summary(trace.to_arviz())`` summarises what it can, without warnings.
        """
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
        def summarisable(k, v):
            if k in ("n_sticks", "depth"):
                return True
            if k == "indicators" or k.startswith("node_"):
                return False
            v = np.asarray(v, dtype=float)
            return bool(np.all(np.nanmax(v, axis=(0, 1)) > np.nanmin(v, axis=(0, 1))))

        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN entries
            posterior = {k: v for k, v in self.posterior.items()
                         if nodes or summarisable(k, v)}
        return {"posterior": ds(posterior, dims),
                "sample_stats": ds(self.sample_stats, {}), "observed_data": obs}

    def to_arviz(self, nodes: bool = False):
        """``arviz.InferenceData`` (ArviZ 0.x) or ``xarray.DataTree`` (ArviZ 1.x); see
        :meth:`to_xarray` for ``nodes``."""
        import arviz as az

        groups = self.to_xarray(nodes=nodes)
        if int(az.__version__.split(".")[0]) >= 1:
            import xarray as xr

            return xr.DataTree.from_dict(groups)
        return az.InferenceData(**groups)

    def to_netcdf(self, path: str, nodes: bool = True) -> str:
        """Write the ArviZ export (with the node arrays by default) to a netCDF file; read it
        back with :func:`read_netcdf`."""
        self.to_arviz(nodes=nodes).to_netcdf(path)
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
