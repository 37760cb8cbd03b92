"""What generic code may ask of a model: one protocol every model implements, and small
capability protocols that individual moves need (docs/models.md has the checklist).

A model's state is a frozen dataclass of arrays (structure of arrays, node 0 the root) with at
least ``parents`` (K+1,), ``indicators`` (I,) and ``growth``. The model names its per-node
fields (``node_fields``: first axis of length K+1) and its per-datum fields (``datum_fields``:
first axis of length I; a field may be None in a state that does not use it), so generic code
can add, remove and relabel nodes (:mod:`bnptree.engine.nodes`) and record draws without
knowing what they hold; ``scalar_fields`` names its scalars (``growth`` and any others).

Every protocol is ``runtime_checkable``: a move asks ``implements(model, Flippable)`` (the
``isinstance`` check, remembered per class) rather than probing the model for attribute names.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from .blocks import Block
from .nodes import NodeArrays

__all__ = [
    "BlockTables",
    "Compiled",
    "DefaultStart",
    "FusedProposal",
    "FusedRestrictedScan",
    "Flippable",
    "HalfTurnable",
    "Observations",
    "LaunchRefinable",
    "LaunchVariants",
    "MovableAnchor",
    "Reattachable",
    "Skeletal",
    "SplitMergeable",
    "Temperable",
    "TreeModel",
    "VectorParameters",
    "implements",
    "keeps_methods",
]

_IMPLEMENTS: dict = {}


def keeps_methods(cls, base, names) -> bool:
    """Whether the class ``cls`` inherits the methods ``names`` from ``base`` unchanged."""
    return all(getattr(cls, n) is getattr(base, n) for n in names)


def implements(obj, protocol) -> bool:
    """``isinstance(obj, protocol)``, remembered for ``obj``'s class (a runtime protocol check
    costs microseconds, and moves ask once per step); classes with ``__getattr__`` are
    checked every time."""
    cls = type(obj)
    key = (cls, protocol)
    known = _IMPLEMENTS.get(key)
    if known is None:
        known = isinstance(obj, protocol)
        if not hasattr(cls, "__getattr__"):
            _IMPLEMENTS[key] = known
    return known


@runtime_checkable
class Observations(Protocol):
    """What generic code reads of the data: ``positions`` (I, ...) with NaN where
    unobserved, the ``mask`` of observed entries, ``n_markers``, ``has_missing``, the
    optional ground-truth ``labels`` (I,), and the name of the coordinate dimension in
    traces (``coordinate_dim``; :class:`~bnptree.MarkerData` is one)."""

    positions: np.ndarray
    mask: np.ndarray
    labels: np.ndarray | None
    coordinate_dim: str

    @property
    def n_markers(self) -> int: ...

    @property
    def has_missing(self) -> bool: ...


@runtime_checkable
class TreeModel(Protocol):
    """A model on the tree prior: what indicators, parameter moves, sampling, traces and the
    Geweke test use (docs/model.md section 1 for the prior every model shares).

    - ``sample_base(state, parents, rng)`` draws one child's parameters under each parent
      (the base distribution G(phi_child | phi_parent)); ``log_base(state, nodes)`` is log G;
    - ``log_lik_table(state, data, params=None, markers=None, paired=False)`` is the log
      likelihood of each datum under each node-parameter set, datum latents integrated out;
    - ``sample_latents(state, data, markers, rng)`` redraws the datum latents of ``markers``;
    - ``blocks()`` declares the parameter blocks, ``parameter_moves()`` the moves that update
      them for a fixed tree, ``default_kernel()`` the full schedule;
    - ``sample_prior``, ``sample_data``, ``log_joint`` and ``statistics`` make Geweke tests
      and simulation studies possible; ``init_state`` starts chains; ``log_lik_data``,
      ``trace_summaries``, ``trace_dims`` and ``describe_nodes`` fill traces and summaries.
    """

    node_fields: tuple[str, ...]
    datum_fields: tuple[str, ...]
    scalar_fields: tuple[str, ...]
    state_class: type

    def sample_base(self, state, parents, rng) -> NodeArrays: ...

    def log_base(self, state, nodes=None) -> np.ndarray: ...

    def log_lik_table(self, state, data, params: NodeArrays | None = None, markers=None,
                      paired: bool = False) -> np.ndarray: ...

    def sample_latents(self, state, data, markers, rng) -> Any: ...

    def blocks(self) -> dict[str, Block]: ...

    def parameter_moves(self) -> list: ...

    def default_kernel(self) -> Any: ...

    def init_state(self, data, rng, how: str = "single") -> Any: ...

    def sample_prior(self, n_data: int, n_frames: int, rng, *, tree=None) -> tuple: ...

    def sample_data(self, state, rng, data=None, latents: bool = True) -> tuple: ...

    def log_joint(self, state, data) -> float: ...

    def log_lik_data(self, state, data) -> np.ndarray: ...

    def statistics(self, state, data) -> dict[str, np.ndarray]: ...

    def trace_summaries(self, state, data) -> dict[str, np.ndarray]: ...

    def trace_dims(self, data) -> dict[str, list[str]]: ...

    def describe_nodes(self, state, data) -> list[str]: ...


@runtime_checkable
class BlockTables(Protocol):
    """A model that scores the indicator sweep's blocks against their auxiliaries in one
    call: ``log_lik_blocks(state, data, params, order, ends)`` is the blocks'
    ``log_lik_table`` calls stacked, block ``b`` being the data ``order[ends[b]:ends[b+1]]``
    against the ``b``-th of the equal slices of ``params``."""

    def log_lik_blocks(self, state, data, params: NodeArrays, order, ends) -> np.ndarray: ...


@runtime_checkable
class Skeletal(Protocol):
    """A model whose states are stick figures with joints: ``skeleton(state, data, units)``
    gives a :class:`~bnptree.core.skeleton.Skeleton` (for BVH export), in the data's own
    units (``"data"``) or the model's (``"model"``)."""

    def skeleton(self, state, data, units: str = "data") -> Any: ...


@runtime_checkable
class SplitMergeable(Protocol):
    """What the split-merge moves and the sub-tree move's refit need (docs/model.md
    section 6): the joint with datum latents integrated out, a deterministic data-driven fit
    of given nodes, and a scan over given nodes' parameters that returns its log density
    (or, with ``target``, the density of moving to the target's values)."""

    def log_joint_marginal(self, state, data) -> float: ...

    def fit_nodes(self, state, data, nodes) -> Any: ...

    def param_scan(self, state, data, nodes, markers, rng, *, target=None) -> tuple: ...


@runtime_checkable
class FusedRestrictedScan(Protocol):
    """A model whose restricted scan (the free data among a group's nodes, then
    ``param_scan`` of the nodes in ``order``) runs in one compiled call, with the draws of
    :func:`~bnptree.engine.restricted.generic_restricted_scan`, returning ``(state, log q)``
    (with ``target``, its density); and a launch's ``n_scans`` scans, each after the first
    preceded by the model's ``refine_launch``, as
    :func:`~bnptree.engine.restricted.generic_launch_scans` runs them. Used on the compiled
    backend while ``fuses_restricted_scans`` (False, say, for a subclass that replaces a step
    the fused kernels stand for: see :func:`keeps_methods`)."""

    @property
    def fuses_restricted_scans(self) -> bool: ...

    def fused_restricted_scan(self, state, data, nodes, free, order, rng, *,
                              target=None) -> tuple: ...

    def fused_launch_scans(self, state, data, nodes, free, order, rng, n_scans: int) -> Any: ...


@runtime_checkable
class FusedProposal(Protocol):
    """A model whose whole restricted proposal runs in one compiled call: from the launch
    starts ``starts`` (one state per launch variant, before their scans), each launch's
    ``n_scans`` scans, then (without ``target``) a launch chosen uniformly and the final
    scan from it, then the density of the proposal (or ``target``) under the final scan from
    every other launch; the draws of :func:`~bnptree.engine.restricted.propose`'s generic
    steps. Returns ``(state, log q)``, log q (n_launches,) each launch's term of the
    mixture. Used on the compiled backend while ``fuses_proposals``."""

    @property
    def fuses_proposals(self) -> bool: ...

    def fused_proposal(self, starts, data, nodes, free, order, rng, n_scans: int, *,
                       target=None) -> tuple: ...


@runtime_checkable
class LaunchVariants(Protocol):
    """Several deterministic launch states for split-merge (the stick model: both stick
    orientations); the proposal mixes the scans from each."""

    def launch_variants(self, state, data, nodes) -> list: ...


@runtime_checkable
class LaunchRefinable(Protocol):
    """A deterministic refinement run before every launch scan but the first."""

    def refine_launch(self, state, data, nodes) -> Any: ...


@runtime_checkable
class Reattachable(Protocol):
    """What the sub-tree move needs: re-attach node r under a new parent, redrawing what
    ties it to its parent; returns ``(proposal, log q forward, log q reverse)``."""

    def propose_attachment(self, state, data, r: int, new_parent: int, rng, *,
                           flip: bool = False) -> tuple: ...


@runtime_checkable
class Flippable(Protocol):
    """An involution with unit Jacobian that turns a node end for end (the stick model's
    sticks); chain reversal and flipped re-attachments use it."""

    def flip_node(self, state, r: int) -> Any: ...


@runtime_checkable
class HalfTurnable(Protocol):
    """An involution with unit Jacobian that turns a node half a turn about its own joint,
    its data's local positions with it, so that the data term is unchanged (the stick
    model's sticks); the half-turn move proposes it."""

    def half_turn(self, state, k: int) -> Any: ...


@runtime_checkable
class MovableAnchor(Protocol):
    """A model whose root position (the anchor) may be a state variable: ``learns_anchor``
    says whether it is, and ``carry_anchor(before, after, old_child, new_child)`` returns
    ``after`` with the anchor moved by the mean joint of ``new_child`` in ``after`` minus
    that of ``old_child`` in ``before`` (a shear of the anchor by the rest of the state:
    unit Jacobian), so that a move which re-hangs the root's child can take the anchor
    along (chain reversal)."""

    @property
    def learns_anchor(self) -> bool: ...

    def carry_anchor(self, before, after, old_child: int, new_child: int) -> Any: ...


@runtime_checkable
class DefaultStart(Protocol):
    """A model whose chains start, unless told otherwise, from ``init_state(data, rng,
    default_start())`` rather than from one stick (``"single"``): the 3-D stick model
    starts from rigid groups (docs/sampling.md)."""

    def default_start(self) -> str: ...


@runtime_checkable
class StagedWarmUp(Protocol):
    """A model whose default run starts with another kernel: ``warmup_kernel()`` is a move
    (or None) that :func:`bnptree.sample` runs for the first half of the warm-up sweeps
    before the default kernel (the stick model: the scales held at their start while a
    first tree forms). Warm-up draws are discarded, so this changes where the kept chain
    starts, not what it samples."""

    def warmup_kernel(self) -> Any: ...


@runtime_checkable
class Temperable(Protocol):
    """A model with tempered copies (replica exchange, :mod:`bnptree.engine.exchange`):
    ``tempered(beta)`` is the same model with its likelihood raised to the power beta, and
    ``retemper(state, factor)`` maps a state of the model at power beta to the coordinates
    of the model at power ``factor * beta``, with the log Jacobian of that map (the stick
    models hold the noise precisions as beta times the untempered ones)."""

    def tempered(self, beta: float) -> Any: ...

    def retemper(self, state, factor: float) -> tuple: ...


@runtime_checkable
class VectorParameters(Protocol):
    """The continuous parameters of a fixed tree as one vector (the emcee cross-check)."""

    def continuous_fields(self, state) -> list: ...

    def to_vector(self, state) -> np.ndarray: ...

    def from_vector(self, state, vector) -> tuple: ...


@runtime_checkable
class Compiled(Protocol):
    """A model with compiled kernels: ``warm_up()`` calls each once on a toy problem, so
    they are compiled (or loaded from numba's on-disk cache) before worker processes fork.
    A ``warm_up(part=0, parts=1)`` that compiles share ``part`` of ``parts`` of them lets
    the sampler compile two shares in two processes at once (docs/performance.md)."""

    def warm_up(self) -> None: ...
