"""The 3-D stick-figure model (docs/model.md section 10): the paper's model with D = 3,
rotation matrices under a matrix Fisher chain in place of angles under a von Mises chain.

Node k is a stick with precisions ``s_x, s_yh, s_yv, s_T``, length ``l_k = 6 / sqrt(s_yh)``
along its local x axis, per-frame joints ``T_kf`` and rotations ``R_kf``; the root has
R = I and sits at the anchor T_0. Marker i has a local position ``y_i`` and is observed at
``x_if = R_kf y_i + T_kf + noise``. The scales and the root's position are the paper's
(fixed) or learned (docs/model.md section 8), as in 2-D.
"""

from __future__ import annotations

import dataclasses
from functools import partial

import numpy as np

from ...core import backend
from ...core.markers import MarkerData
from ...core.prior import TreePrior
from ...engine.blocks import Block, DeclaredBlocks
from ...engine.kernel import Sequence
from ...engine.moves import Growth, indicator_loop
from ...engine.nodes import NodeArrays
from ...engine.restricted import Restriction
from ...engine.restricted import restricted_scan as engine_scan
from ..stick2d.fused import FusedScans
from ..stick2d.hyper import StickHyperparameters
from ..stick2d.learned import LearnedScaleAnchor
from ..stick2d.model import stick_structure_moves
from ..stick2d.moves import (
    JointPrecisions,
    LengthPrecisions,
    LocalPositions,
    NoisePrecisions,
    Translations,
    VerticalPrecisions,
)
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
)
from . import updates as U
from .conditionals import s_yh_log_conditional
from .moves import Rotations3D
from .state import Stick3DState

__all__ = ["StickFigure3DModel"]


class StickFigure3DModel(DeclaredBlocks, LearnedScaleAnchor, FusedScans):
    """The stick-figure model in three dimensions (docs/model.md section 10).

    Parameters
    ----------
    hyper : StickHyperparameters, optional
        The 2-D model's defaults (kappa_rho and kappa_nd are the matrix Fisher
        concentrations) with learned scales omega, nu and anchor T_0 (docs/model.md section
        8); keyword arguments override single fields; :meth:`paper` is the paper's
        hyperparameters with the scales and the anchor fixed.
    missing : {"marginalize"}
        Unobserved entries are integrated out exactly (imputation is 2-D only).

    Examples
    --------
    >>> import numpy as np
    >>> model = StickFigure3DModel()
    >>> state, data = model.sample_prior(6, 3, np.random.default_rng(0))
    >>> data.n_dims, bool(np.isfinite(model.log_joint(state, data)))
    (3, True)
    """

    node_fields = ("s_x", "s_yh", "s_yv", "s_T", "T", "R")
    fused_layout = restricted_scan.LAYOUT  # FusedScans: the fused kernel, what it stands for
    fused_steps = ("param_scan", "log_lik_table")
    datum_fields = ("y",)
    state_class = Stick3DState
    n_dims = 3
    missing = "marginalize"

    def __init__(self, hyper: StickHyperparameters | None = None, missing: str = "marginalize",
                 **overrides):
        if missing != "marginalize":
            raise ValueError("the 3-D model integrates unobserved markers out "
                             f"(missing='marginalize'), got missing={missing!r}")
        if hyper is None:
            hyper = StickHyperparameters(**overrides)
        elif overrides:
            hyper = dataclasses.replace(hyper, **overrides)
        if not isinstance(hyper, StickHyperparameters):
            raise ValueError(f"hyper must be StickHyperparameters, got {type(hyper)!r}")
        self.hyper = hyper

    @classmethod
    def paper(cls, **overrides) -> StickFigure3DModel:
        """The paper's hyperparameters with the scales fixed at 1 and the root at the origin
        (:meth:`StickHyperparameters.paper`), for data in the paper's units."""
        return cls(StickHyperparameters.paper(**overrides))

    @classmethod
    def unit_free(cls, **overrides) -> StickFigure3DModel:
        """The default 3-D model, named: learned scales and anchor under vague priors
        (docs/model.md section 8), free of the data's units and placement."""
        return cls(**overrides)

    def __repr__(self) -> str:
        return f"StickFigure3DModel({self.hyper!r})"


    def tree_prior(self, state=None) -> TreePrior:
        """The tree prior at the state's lambda (default: the hyperparameter's)."""
        return TreePrior(self.hyper.growth if state is None else state.growth)

    # -- likelihood -------------------------------------------------------------------------
    def observations(self, state, data: MarkerData):
        """``(X, M, F_i)``: positions with zeros where unobserved, the mask, counts."""
        return likelihood.observations(self, state, data)

    def log_lik_table(self, state, data, params: NodeArrays | None = None, markers=None,
                      paired: bool = False) -> np.ndarray:
        """log p(x_i | phi) with y_i integrated out, for markers x node-parameter sets."""
        return likelihood.log_lik_table(self, state, data, params, markers, paired)

    def log_lik_own(self, state, data) -> np.ndarray:
        """log p(x_i | phi_{c_i}) with y integrated out, for every marker."""
        return likelihood.log_lik_own(self, state, data)

    def log_lik_data(self, state, data: MarkerData) -> np.ndarray:
        """Per-marker log p(y_i | phi) + log p(x_i | y_i, phi)."""
        return likelihood.log_lik_data(self, state, data)

    def sample_latents(self, state, data, markers, rng):
        """Draw y_i from its Gaussian conditional for ``markers``."""
        return likelihood.sample_latents(self, state, data, markers, rng)

    # -- base distribution and prior --------------------------------------------------------
    joint_means = staticmethod(base.joint_means)

    def sample_base(self, state, parents, rng) -> NodeArrays:
        """Draw one child's parameters under each node in ``parents``."""
        return base.sample_base(self, state, parents, rng)

    def log_base(self, state, nodes=None) -> np.ndarray:
        """log G(phi_k | phi_parent) for ``nodes`` (default: all non-root nodes)."""
        return base.log_base(self, state, nodes)

    def log_prior(self, state) -> float:
        """log p(tree, lambda, phi)."""
        return base.log_prior(self, state)

    def log_joint(self, state, data: MarkerData) -> float:
        """log p(tree, lambda, phi, y, x)."""
        return self.log_prior(state) + float(self.log_lik_data(state, data).sum())

    def log_joint_marginal(self, state, data: MarkerData) -> float:
        """log p(tree, lambda, phi, x) with every y_i integrated out."""
        return self.log_prior(state) + float(self.log_lik_own(state, data).sum())

    # -- parameter blocks and schedules -----------------------------------------------------
    def _declare_blocks(self) -> dict[str, Block]:
        """The parameter blocks, each bound to this model."""

        def bind(fn):
            return partial(fn, self)

        return {
            "y": Block("y", "conjugate", update=bind(U.update_y)),
            "T": Block("T", "conjugate", update=bind(U.update_T)),
            "R": Block("R", "mh", update=bind(U.update_R)),
            "s_x": Block("s_x", "conjugate", update=bind(U.update_s_x)),
            "s_yv": Block("s_yv", "conjugate", update=bind(U.update_s_yv)),
            "s_T": Block("s_T", "conjugate", update=bind(U.update_s_T)),
            "s_yh": Block("s_yh", "slice", elements=lambda s: range(1, s.parents.size),
                          log_conditional=bind(s_yh_log_conditional), get=U.s_yh_get,
                          set=U.s_yh_set, width=0.5),
            **self.scale_anchor_blocks(),
            "growth": Block("growth", "kernel", update=bind(U.update_growth)),
        }

    def parameter_moves(self) -> list:
        """Every parameter move for a fixed tree: local positions, translations, rotations,
        the precisions, lengths, the scales and the anchor (when learned) and lambda."""
        scales = self.scale_anchor_moves()
        return [LocalPositions(), Translations(), Rotations3D(), NoisePrecisions(),
                VerticalPrecisions(), JointPrecisions(), LengthPrecisions(), *scales, Growth()]


    def default_kernel(self) -> Sequence:
        """The structure moves of the 2-D model
        (:func:`~bnptree.models.stick2d.model.stick_structure_moves`: Gibbs indicators with
        reused auxiliaries, split-merge, its neighbour form, sub-tree moves, chain reversal),
        then every parameter move."""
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


    def param_scan(self, state, data, nodes, markers, rng, *, target=None):
        """A scan over ``nodes``' parameters (y integrated out) with its log density."""
        return scan.param_scan(self, state, data, nodes, markers, rng, target=target)

    def fit_nodes(self, state, data, nodes):
        """Data-driven parameters for ``nodes`` (rigid fits)."""
        return fits.fit_nodes(self, state, data, nodes)

    def warm_up(self, part: int = 0, parts: int = 1) -> None:
        """Compile (or load from the on-disk cache) every kernel before a run, each called
        once on a toy problem with a real run's argument types (scratch Generator), or share
        ``part`` of ``parts`` of them (:func:`~bnptree.core.backend.run_share`; the costs
        are the seconds each step took to compile on a 2-core machine)."""
        rng = np.random.default_rng(0)
        tree = (np.array([-1, 0, 1, 1]), np.array([1, 1, 2, 2, 3, 3]))
        # (the matrix Fisher kernels that every step calls compile here, in every share)
        state, data = self.sample_prior(6, 4, rng, tree=tree, scales=(1.0, 1.0),
                                        anchor=np.zeros(3))
        rx = Restriction(nodes=(2, 3), free=np.array([3, 5]), anchors=np.array([2, 4]))

        def scans():  # one kernel: the allocation and the parameter scan (launches too)
            engine_scan(self, state, data, rx, rng)

        backend.run_share([
            (2.5, lambda: self.sample_base(state, np.array([0, 1]), rng)),  # rotation chains
            (1.9, lambda: self.log_joint(state, data)),  # data and base terms (pairs' log c)
            (21.4, scans),
            (2.9, lambda: U.update_R(self, state, data, rng)),
            (1.6, indicator_loop.warm_up),  # the indicator sweep's datum loop
            (0.6, lambda: self.log_lik_table(state, data)),  # Woodbury, all pairs
            (0.6, lambda: self.log_lik_own(state, data)),  # Woodbury, paired
        ], part, parts)

    # -- simulation and starting states -----------------------------------------------------
    def sample_prior(self, n_markers: int, n_frames: int, rng: np.random.Generator, *,
                     tree=None, mask=None, scales=None,
                     anchor=None) -> tuple[Stick3DState, MarkerData]:
        """Draw (state, data) from the joint (``tree`` fixes the tree, ``mask`` the gaps,
        ``scales`` the scales, ``anchor`` the root's position)."""
        return simulate.sample_prior(self, n_markers, n_frames, rng, tree=tree, mask=mask,
                                     scales=scales, anchor=anchor)

    def sample_data(self, state, rng, data: MarkerData | None = None,
                    latents: bool = True) -> tuple[Stick3DState, MarkerData]:
        """Redraw x given the rest, and y when ``latents``."""
        return simulate.sample_data(self, state, rng, data, latents)

    def init_state(self, data: MarkerData, rng, how: str = "single") -> Stick3DState:
        """A starting state: ``"single"`` (one fitted stick), ``"rigid"`` (sticks on
        groups of markers that keep their distances) or ``"prior"``."""
        return simulate.init_state(self, data, rng, how)

    def default_start(self) -> str:
        """Chains start from rigid groups (``"rigid"``): in 3-D the markers of one
        segment keep their distances up to the noise, which no projection disturbs
        (docs/sampling.md)."""
        return "rigid"

    # -- summaries --------------------------------------------------------------------------
    def statistics(self, state, data: MarkerData) -> dict[str, np.ndarray]:
        """Label-invariant statistics of (state, data) for Geweke tests and traces."""
        return summaries.statistics(self, state, data)

    def trace_summaries(self, state, data: MarkerData) -> dict[str, np.ndarray]:
        """Per-marker quantities comparable across draws."""
        return summaries.trace_summaries(self, state, data)

    def trace_dims(self, data) -> dict:
        """Dimension names of the trace's posterior arrays."""
        return summaries.trace_dims(self, data)

    def describe_nodes(self, state, data) -> list[str]:
        """Each stick's length in the data's units, for summaries."""
        return summaries.describe_nodes(self, state, data)

    def continuous_fields(self, state) -> list[tuple[str, tuple, str]]:
        """The continuous parameters of a fixed tree: ``(field, index, transform)``."""
        return summaries.continuous_fields(self, state)

    def to_vector(self, state) -> np.ndarray:
        """Pack :meth:`continuous_fields` into one vector (rotations as rotation vectors)."""
        return summaries.to_vector(self, state)

    def from_vector(self, state, vector):
        """Unpack a vector into a state; returns it and the log Jacobian."""
        return summaries.from_vector(self, state, vector)

    def skeleton(self, state, data: MarkerData, units: str = "data"):
        """The state as a skeleton of joints for export (docs/data.md)."""
        return skeleton.skeleton(state, data, units)
