"""The stick-figure model of the paper (sections 2.1 and 3.2; docs/model.md sections 2-4 and 8).

Each non-root node k is a stick with precisions ``s_x, s_yh, s_yv, s_T``, length
``l_k = 6 / sqrt(s_yh)``, per-frame joint translations ``T_kf`` and angles ``theta_kf``; the
root (node 0) is fixed at the origin with angle 0 and has only the precision ``s_T[0]`` of its
children's joints. Marker i has a local position ``y_i`` on its stick and is observed at
``x_if = R(theta_kf) y_i + T_kf + noise``.

The class binds the package's modules to one set of hyperparameters: the base distribution
(:mod:`.base`), the likelihood (:mod:`.likelihood`), the conditionals and updates
(:mod:`.conditionals`, :mod:`.updates`), the split-merge scans and fits (:mod:`.scan`,
:mod:`.fits`), re-attachment and flips (:mod:`.attachment`), simulation (:mod:`.simulate`)
and summaries (:mod:`.summaries`).
"""

from __future__ import annotations

import dataclasses
from functools import cache, partial

import numpy as np

from ...core.markers import MarkerData
from ...core.prior import TreePrior
from ...engine.blocks import Block, DeclaredBlocks
from ...engine.kernel import Sequence
from ...engine.moves import GibbsIndicators, Growth
from ...engine.nodes import NodeArrays
from ...engine.protocols import keeps_methods
from ...engine.schedule import structure_moves
from . import (
    attachment,
    base,
    fits,
    likelihood,
    restricted_scan,
    scan,
    simulate,
    skeleton,
    summaries,
    warmup,
)
from . import updates as U
from .conditionals import s_yh_log_conditional
from .fused import FusedScans
from .hyper import StickHyperparameters
from .learned import LearnedScaleAnchor
from .moves import (
    Impute,
    JointPrecisions,
    LengthPrecisions,
    LocalPositions,
    NoisePrecisions,
    Rotations,
    Translations,
    VerticalPrecisions,
)
from .state import StickState

__all__ = ["GIBBS_REFRESH", "MISSING_MODES", "StickFigureModel", "stick_structure_moves"]

MISSING_MODES = ("marginalize", "impute")


GIBBS_REFRESH = 4


def stick_structure_moves(model, refresh: int = GIBBS_REFRESH) -> list:
    """The structure moves of :func:`~bnptree.engine.schedule.structure_moves`, with the
    indicators' auxiliary sticks drawn afresh ``refresh`` times a sweep (default
    :data:`GIBBS_REFRESH`): an
    auxiliary stick costs F rotation draws, and a stick model's Gibbs sweep almost never
    moves a datum to one (new sticks come from split-merge), so reusing them in between
    (exact) saves three quarters of the Gibbs sweep's time without slowing the tree's
    mixing (docs/moves.md, ``benchmarks/refresh.py``)."""
    return [GibbsIndicators(refresh=refresh) if isinstance(m, GibbsIndicators) else m
            for m in structure_moves(model)]


class StickFigureModel(DeclaredBlocks, LearnedScaleAnchor, FusedScans):
    """The stick-figure model on the tree prior (paper section 2; docs/model.md sections 2-4).

    Parameters
    ----------
    hyper : StickHyperparameters, optional
        Hyperparameters (default: the paper's but for a wider length prior, with the scales
        and the anchor learned under vague priors, docs/model.md section 8; :meth:`paper` is
        the paper's model).
        Keyword arguments override single fields.
    missing : {"marginalize", "impute"}
        How unobserved entries are handled (docs/model.md section 3): integrated out
        exactly, or kept as state variables redrawn every sweep (the paper).

    Examples
    --------
    >>> import numpy as np
    >>> model = StickFigureModel(kappa_nd=2.0)
    >>> state, data = model.sample_prior(6, 4, np.random.default_rng(0))
    >>> bool(np.isfinite(model.log_joint(state, data)))
    True
    """

    node_fields = ("s_x", "s_yh", "s_yv", "s_T", "T", "theta")
    fused_layout = restricted_scan.LAYOUT  # FusedScans: the fused kernel, what it stands for
    fused_steps = ("param_scan", "log_lik_table", "refine_launch")
    datum_fields = ("y", "x_missing")
    state_class = StickState
    n_dims = 2

    def __init__(self, hyper: StickHyperparameters | None = None, missing: str = "marginalize",
                 **overrides):
        if hyper is None:
            hyper = StickHyperparameters(**overrides)
        elif overrides:
            hyper = dataclasses.replace(hyper, **overrides)
        if not isinstance(hyper, StickHyperparameters):
            raise ValueError(f"hyper must be StickHyperparameters, got {type(hyper)!r}")
        if missing not in MISSING_MODES:
            raise ValueError(f"missing must be one of {MISSING_MODES}, got {missing!r}")
        self.hyper = hyper
        self.missing = missing

    @classmethod
    def paper(cls, missing: str = "marginalize", **overrides) -> StickFigureModel:
        """The paper's model, named (:meth:`StickHyperparameters.paper`: scales fixed at 1,
        the root at the origin), with any fields overridden."""
        return cls(StickHyperparameters.paper(**overrides), missing=missing)

    @classmethod
    def unit_free(cls, missing: str = "marginalize", **overrides) -> StickFigureModel:
        """The default model, named: learned scales and anchor under vague priors
        (docs/model.md section 8), free of the data's units and placement."""
        return cls(missing=missing, **overrides)

    def __repr__(self) -> str:
        return f"StickFigureModel({self.hyper!r}, missing={self.missing!r})"


    def tree_prior(self, state=None) -> TreePrior:
        """The tree prior at the state's lambda (default: the hyperparameter's)."""
        return TreePrior(self.hyper.growth if state is None else state.growth)

    # -- observations and likelihood (docs/model.md section 3) ------------------------------
    def observations(self, state, data: MarkerData):
        """``(X, M, F_i)``: positions with zeros where unobserved, the mask (float), counts."""
        return likelihood.observations(self, state, data)

    def initial_imputation(self, data: MarkerData):
        """Unobserved entries filled from the same marker's nearest observed frame (paper)."""
        return likelihood.initial_imputation(self, data)

    def log_lik_table(self, state, data, params: NodeArrays | None = None, markers=None,
                      paired: bool = False) -> np.ndarray:
        """log p(x_i | phi) with y_i integrated out, for markers x node-parameter sets."""
        return likelihood.log_lik_table(self, state, data, params, markers, paired)

    def log_lik_blocks(self, state, data, params: NodeArrays, order, ends) -> np.ndarray:
        """The Gibbs sweep's block tables in one call (:func:`.likelihood.log_lik_blocks`):
        block by block through ``log_lik_table`` when a subclass replaces it."""
        return likelihood.log_lik_blocks(self, state, data, params, order, ends,
                                         fused=_keeps_table(type(self)))

    def log_lik_own(self, state, data) -> np.ndarray:
        """log p(x_i | phi_{c_i}) with y integrated out, for every marker (I,)."""
        return likelihood.log_lik_own(self, state, data)

    def log_lik_data(self, state, data: MarkerData) -> np.ndarray:
        """Per-marker log p(y_i | phi) + log p(x_i | y_i, phi)."""
        return likelihood.log_lik_data(self, state, data)

    def sample_latents(self, state, data, markers, rng):
        """Draw y_i from its Gaussian conditional for ``markers``."""
        return likelihood.sample_latents(self, state, data, markers, rng)

    # -- base distribution and prior (docs/model.md sections 1-2) ---------------------------
    joint_means = staticmethod(base.joint_means)

    def sample_base(self, state, parents, rng) -> NodeArrays:
        """Draw one child's parameters under each node in ``parents`` (eqs. 3-5)."""
        return base.sample_base(self, state, parents, rng)

    def theta_log_prior(self, theta, theta_parent) -> np.ndarray:
        """log G(theta_k | theta_parent) per node."""
        return base.theta_log_prior(self, theta, theta_parent)

    def log_base(self, state, nodes=None) -> np.ndarray:
        """log G(phi_k | phi_parent) for ``nodes`` (default: all non-root nodes)."""
        return base.log_base(self, state, nodes)

    def log_prior(self, state) -> float:
        """log p(tree, lambda, phi)."""
        return base.log_prior(self, state)

    def log_joint(self, state, data: MarkerData) -> float:
        """log p(tree, lambda, phi, y, x): every term of docs/model.md sections 1-3."""
        return self.log_prior(state) + float(self.log_lik_data(state, data).sum())

    def log_joint_marginal(self, state, data: MarkerData) -> float:
        """log p(tree, lambda, phi, x) with every y_i integrated out (the Woodbury form)."""
        return self.log_prior(state) + float(self.log_lik_own(state, data).sum())

    # -- parameter blocks and schedules (docs/model.md section 4) ---------------------------
    def _declare_blocks(self) -> dict[str, Block]:
        """The parameter blocks, each bound to this model."""

        def bind(fn):
            return partial(fn, self)

        return {
            "y": Block("y", "conjugate", update=bind(U.update_y)),
            "T": Block("T", "conjugate", update=bind(U.update_T)),
            "theta": Block("theta", "mh", update=bind(U.update_theta)),
            "s_x": Block("s_x", "conjugate", update=bind(U.update_s_x)),
            "s_yv": Block("s_yv", "conjugate", update=bind(U.update_s_yv)),
            "s_T": Block("s_T", "conjugate", update=bind(U.update_s_T)),
            "s_yh": Block("s_yh", "slice", elements=U.s_yh_elements,
                          log_conditional=bind(s_yh_log_conditional), get=U.s_yh_get,
                          set=U.s_yh_set, width=0.5),
            **self.scale_anchor_blocks(),
            "growth": Block("growth", "kernel", update=bind(U.update_growth)),
            "x_missing": Block("x_missing", "conjugate", update=bind(U.update_missing)),
        }

    def parameter_moves(self) -> list:
        """Every parameter move for a fixed tree, in the paper's order (section 3.2.4):
        local positions, translations, rotations, precisions, lengths, the scales and the
        anchor (when learned), lambda (imputed observations first in ``missing="impute"`` mode)."""
        scales = self.scale_anchor_moves()
        out = [LocalPositions(), Translations(), Rotations(), NoisePrecisions(),
               VerticalPrecisions(), JointPrecisions(), LengthPrecisions(), *scales,
               Growth()]
        return [Impute(), *out] if self.missing == "impute" else out


    def default_kernel(self) -> Sequence:
        """The structure moves (:func:`stick_structure_moves`), chain reversal included, then
        every parameter move."""
        return Sequence(*stick_structure_moves(self), *self.parameter_moves())

    # -- structure-move support (docs/model.md sections 6-7) --------------------------------
    def propose_attachment(self, state, data, r: int, new_parent: int, rng, *,
                           flip: bool = False):
        """Re-attach stick r under ``new_parent`` with T_r redrawn from its conditional."""
        return attachment.propose_attachment(self, state, data, r, new_parent, rng, flip=flip)

    def half_turn(self, state, k: int):
        """Stick k turned half a turn about its joint (an involution, unit Jacobian)."""
        return attachment.half_turn(self, state, k)

    def flip_node(self, state, r: int):
        """Turn stick r end for end (an involution with unit Jacobian)."""
        return attachment.flip_node(self, state, r)


    def launch_variants(self, state, data, nodes) -> list:
        """The rigid-fit launch and, for root children, the same sticks turned end for end."""
        return attachment.launch_variants(self, state, data, nodes)

    def warm_up(self, part: int = 0, parts: int = 1) -> None:
        """Compile (or load from the on-disk cache) every kernel before a run, or share
        ``part`` of ``parts`` of them."""
        warmup.warm_up(self, part, parts)

    def param_scan(self, state, data, nodes, markers, rng, *, target=None):
        """A scan over ``nodes``' parameters (y integrated out) with its log density."""
        return scan.param_scan(self, state, data, nodes, markers, rng, target=target)

    def fit_nodes(self, state, data, nodes):
        """Data-driven parameters for ``nodes`` (rigid fits)."""
        return fits.fit_nodes(self, state, data, nodes)

    def refine_launch(self, state, data, nodes):
        """The sticks turned to their best common rotation (deterministic)."""
        return fits.align_rotations(self, state, data, nodes)

    # -- simulation and starting states -----------------------------------------------------
    def sample_prior(self, n_markers: int, n_frames: int, rng: np.random.Generator, *,
                     tree=None, mask=None, scales=None,
                     anchor=None) -> tuple[StickState, MarkerData]:
        """Draw (state, data) from the joint (``tree`` fixes the tree, ``scales`` the
        scales, ``anchor`` the root's position, ``mask`` the gaps)."""
        return simulate.sample_prior(self, n_markers, n_frames, rng, tree=tree, mask=mask,
                                     scales=scales, anchor=anchor)

    def sample_data(self, state, rng, data: MarkerData | None = None,
                    latents: bool = True) -> tuple[StickState, MarkerData]:
        """Redraw x given the rest, and the latents (y, imputed entries) when ``latents``."""
        return simulate.sample_data(self, state, rng, data, latents)

    def init_state(self, data: MarkerData, rng, how: str = "single") -> StickState:
        """A starting state: ``"single"`` (one fitted stick) or ``"prior"``."""
        return simulate.init_state(self, data, rng, how)

    # -- summaries ------------------------------------------------------------------------
    def statistics(self, state, data: MarkerData) -> dict[str, np.ndarray]:
        """Label-invariant statistics of (state, data) for Geweke tests and traces."""
        return summaries.statistics(self, state, data)

    def trace_summaries(self, state, data: MarkerData) -> dict[str, np.ndarray]:
        """Per-marker quantities comparable across draws."""
        return summaries.trace_summaries(self, state, data)

    def trace_dims(self, data) -> dict:
        """Dimension names of the trace's posterior arrays (after chain and draw)."""
        return summaries.trace_dims(self, data)

    def describe_nodes(self, state, data) -> list[str]:
        """Each stick's length in the data's units, for summaries."""
        return summaries.describe_nodes(self, state, data)

    def continuous_fields(self, state) -> list[tuple[str, tuple, str]]:
        """The continuous parameters of a fixed tree: ``(field, index, transform)``."""
        return summaries.continuous_fields(self, state)

    def to_vector(self, state) -> np.ndarray:
        """Pack :meth:`continuous_fields` into one vector (logs of precisions)."""
        return summaries.to_vector(self, state)

    def from_vector(self, state, vector) -> tuple[StickState, float]:
        """Unpack a vector into a state; returns it and the log Jacobian."""
        return summaries.from_vector(self, state, vector)

    def skeleton(self, state, data: MarkerData, units: str = "data"):
        """The state as a skeleton of joints for export (z = 0; docs/data.md)."""
        return skeleton.skeleton(state, data, units)


@cache
def _keeps_table(cls) -> bool:
    """Whether ``cls`` scores with :class:`StickFigureModel`'s own ``log_lik_table``."""
    return keeps_methods(cls, StickFigureModel, ("log_lik_table",))
