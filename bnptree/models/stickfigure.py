"""The stick-figure model of the paper (sections 2.1 and 3.2; MODEL.md sections 2-4 and 8).

Each non-root node k is a stick with precisions ``s_x, s_yh, s_yv, s_T``, length
``l_k = 6 / sqrt(s_yh)``, per-frame joint translations ``T_kf`` and angles ``theta_kf``; the
root (node 0) is fixed at the origin with angle 0 and has only the precision ``s_T[0]`` of its
children's joints. Marker i has a local position ``y_i`` on its stick and is observed at
``x_if = R(theta_kf) y_i + T_kf + noise``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import tree as _tree
from ..distributions import LOG_2PI, gamma_logpdf, log_i0, vonmises_sample
from ..markers import MarkerData
from ..prior import TreePrior
from .base import Block, NodeArrays, draw_nodes_in_tree_order

__all__ = ["StickFigureModel", "StickHyperparameters", "StickState", "rotate", "stick_lengths"]

MISSING_MODES = ("marginalize", "impute")


@dataclasses.dataclass(frozen=True)
class StickHyperparameters:
    """Hyperparameters Theta and lambda with the paper's defaults (MODEL.md section 8).

    Gamma priors are given by shape ``a_*`` and rate ``b_*``. ``a_0T, b_0T`` are the root's
    joint precision prior (default: ``a_sT, b_sT``). ``growth_prior`` is None (lambda fixed at
    ``growth``) or a pair (shape, rate) of a Gamma prior on lambda.
    """

    a_sx: float = 10.0
    b_sx: float = 1.0
    a_syh: float = 100.0
    b_syh: float = 1.0
    a_syv: float = 400.0
    b_syv: float = 1.0
    a_sT: float = 100.0
    b_sT: float = 1.0
    a_0T: float | None = None
    b_0T: float | None = None
    kappa_rho: float = 1.0
    kappa_nd: float = 1.0
    growth: float = 1.0
    growth_prior: tuple[float, float] | None = None

    def __post_init__(self):
        if self.a_0T is None:
            object.__setattr__(self, "a_0T", self.a_sT)
        if self.b_0T is None:
            object.__setattr__(self, "b_0T", self.b_sT)
        for name in ("a_sx", "b_sx", "a_syh", "b_syh", "a_syv", "b_syv", "a_sT", "b_sT",
                     "a_0T", "b_0T", "growth"):
            v = getattr(self, name)
            if not (isinstance(v, int | float | np.floating | np.integer) and np.isfinite(v)
                    and v > 0):
                raise ValueError(f"hyperparameter {name} must be a positive finite number, "
                                 f"got {v!r}")
            object.__setattr__(self, name, float(v))
        for name in ("kappa_rho", "kappa_nd"):
            v = getattr(self, name)
            if not (isinstance(v, int | float | np.floating | np.integer) and np.isfinite(v)
                    and v >= 0):
                raise ValueError(f"hyperparameter {name} must be a finite number >= 0, got {v!r}")
            object.__setattr__(self, name, float(v))
        if self.growth_prior is not None:
            gp = tuple(self.growth_prior)
            if len(gp) != 2 or not all(np.isfinite(v) and v > 0 for v in gp):
                raise ValueError("growth_prior must be None or a (shape, rate) pair of positive "
                                 f"numbers, got {self.growth_prior!r}")
            object.__setattr__(self, "growth_prior", (float(gp[0]), float(gp[1])))


@dataclasses.dataclass(frozen=True, eq=False)
class StickState:
    """The sampler state as arrays (ARCHITECTURE.md contract; node 0 is the root).

    Attributes
    ----------
    parents : (K+1,) int, ``parents[0] == -1``
    indicators : (I,) int in 1..K
    s_x, s_yh, s_yv, s_T : (K+1,) float
        Node precisions; the root uses only ``s_T[0]`` (its other entries are NaN).
    T : (K+1, F, 2) float
        Joint translations (root: zeros).
    theta : (K+1, F) float
        Stick angles (root: zeros).
    y : (I, 2) float
        Local marker positions.
    growth : float
        lambda.
    x_missing : (I, F, 2) float or None
        Imputed positions at unobserved entries (``missing="impute"``), zeros elsewhere.
    """

    parents: np.ndarray
    indicators: np.ndarray
    s_x: np.ndarray
    s_yh: np.ndarray
    s_yv: np.ndarray
    s_T: np.ndarray
    T: np.ndarray
    theta: np.ndarray
    y: np.ndarray
    growth: float
    x_missing: np.ndarray | None = None

    @property
    def n_nodes(self) -> int:
        """K, the number of sticks (non-root nodes)."""
        return self.parents.size - 1

    @property
    def lengths(self) -> np.ndarray:
        """Stick lengths ``6 / sqrt(s_yh)`` (root: 0)."""
        return stick_lengths(self.s_yh)

    def copy(self) -> StickState:
        """A deep copy (every array copied)."""
        return dataclasses.replace(
            self, **{f.name: (np.array(getattr(self, f.name))
                              if isinstance(getattr(self, f.name), np.ndarray)
                              else getattr(self, f.name))
                     for f in dataclasses.fields(self)})

    def replace(self, **changes) -> StickState:
        """A new state with some fields replaced (the others shared)."""
        return dataclasses.replace(self, **changes)

    def arrays(self) -> dict:
        """All fields as a dict (arrays and the float growth); None fields omitted."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if getattr(self, f.name) is not None}


def stick_lengths(s_yh) -> np.ndarray:
    """``l = 6 / sqrt(s_yh)`` with the root's length 0 (paper fig. 3)."""
    s = np.asarray(s_yh, dtype=float)
    out = np.zeros_like(s)
    out[1:] = 6.0 / np.sqrt(s[1:])
    return out


def rotate(theta, v):
    """``R(theta) v`` for broadcastable ``theta`` (...) and ``v`` (..., 2)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def rotate_t(theta, v):
    """``R(theta)^T v``."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1]], axis=-1)


class StickFigureModel:
    """The stick-figure model on the tree prior (paper section 2; MODEL.md sections 2-4).

    Parameters
    ----------
    hyper : StickHyperparameters, optional
        Hyperparameters (default: the paper's). Keyword arguments override single fields.
    missing : {"marginalize", "impute"}
        How unobserved entries are handled (MODEL.md section 3): integrated out exactly, or
        kept as state variables redrawn every sweep (the paper).

    Examples
    --------
    >>> import numpy as np
    >>> model = StickFigureModel(kappa_nd=2.0)
    >>> state, data = model.sample_prior(6, 4, np.random.default_rng(0))
    >>> np.isfinite(model.log_joint(state, data))
    True
    """

    node_fields = ("s_x", "s_yh", "s_yv", "s_T", "T", "theta")
    datum_fields = ("y",)
    state_class = StickState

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

    def __repr__(self) -> str:
        return f"StickFigureModel({self.hyper!r}, missing={self.missing!r})"

    def tree_prior(self, state=None) -> TreePrior:
        return TreePrior(self.hyper.growth if state is None else state.growth)

    # -- observations ---------------------------------------------------------------------
    def observations(self, state, data: MarkerData):
        """``(X, M, F_i)``: positions with zeros where unobserved, the mask (float), counts.

        In ``impute`` mode the imputed values fill the gaps and every entry counts.
        """
        _check_data(state, data)
        if self.missing == "impute" and data.has_missing:
            if state.x_missing is None:
                raise ValueError("missing='impute' needs state.x_missing (see initial_imputation)")
            X = np.where(data.mask[..., None], data.filled, state.x_missing)
            M = np.ones(data.mask.shape)
            return X, M, M.sum(axis=1)
        return data.filled, data.mask_float, data.n_observed_float

    def initial_imputation(self, data: MarkerData) -> np.ndarray | None:
        """Unobserved entries filled from the same marker's nearest observed frame (paper)."""
        if self.missing != "impute" or not data.has_missing:
            return None
        F = data.n_frames
        out = np.zeros(data.positions.shape)
        frames = np.arange(F)
        for i in range(data.n_markers):
            obs = np.flatnonzero(data.mask[i])
            nearest = obs[np.abs(frames[:, None] - obs[None, :]).argmin(axis=1)]
            miss = ~data.mask[i]
            out[i, miss] = data.positions[i, nearest[miss]]
        return out

    # -- node geometry --------------------------------------------------------------------
    @staticmethod
    def joint_means(state) -> np.ndarray:
        """``R(theta_kf) L_k + T_kf`` for every node (K+1, F, 2): where children attach."""
        L = stick_lengths(state.s_yh)
        ends = state.T + L[:, None, None] * np.stack(
            [np.cos(state.theta), np.sin(state.theta)], axis=-1)
        ends[0] = 0.0
        return ends

    # -- base distribution G(phi_k | phi_parent) (MODEL.md section 2) -----------------------
    def sample_base(self, state, parents, rng) -> NodeArrays:
        """Draw one child's parameters under each node in ``parents`` (eqs. 3-5)."""
        h = self.hyper
        parents = np.atleast_1d(np.asarray(parents, dtype=np.int64))
        B = parents.size
        F = state.theta.shape[1]
        out = {
            "s_x": rng.gamma(h.a_sx, 1.0 / h.b_sx, B),
            "s_yh": rng.gamma(h.a_syh, 1.0 / h.b_syh, B),
            "s_yv": rng.gamma(h.a_syv, 1.0 / h.b_syv, B),
            "s_T": rng.gamma(h.a_sT, 1.0 / h.b_sT, B),
        }
        ends = self.joint_means(state)[parents]
        sd = 1.0 / np.sqrt(state.s_T[parents])
        out["T"] = ends + sd[:, None, None] * rng.standard_normal((B, F, 2))
        out["theta"] = self._sample_theta_chain(state.theta[parents], rng)
        return out

    def _sample_theta_chain(self, theta_parent, rng) -> np.ndarray:
        """theta_k1 ~ vM(theta_rho1, kappa_rho), then frame by frame the normalised product
        of eq. (5) (MODEL.md section 2), vectorised over the B nodes. The draws are those of
        ``vonmises_sample`` (numpy's sampler around 0, shifted and wrapped), inlined because
        this loop is the hot path of the Gibbs auxiliaries."""
        h = self.hyper
        B, F = theta_parent.shape
        th = np.empty((B, F))
        zeros = np.zeros(B)
        two_pi = 2.0 * np.pi
        th[:, 0] = vonmises_sample(theta_parent[:, 0], h.kappa_rho, rng)
        cos_p, sin_p = h.kappa_rho * np.cos(theta_parent), h.kappa_rho * np.sin(theta_parent)
        for f in range(1, F):
            c = h.kappa_nd * np.cos(th[:, f - 1]) + cos_p[:, f]
            s = h.kappa_nd * np.sin(th[:, f - 1]) + sin_p[:, f]
            draw = rng.vonmises(zeros, np.hypot(c, s))
            th[:, f] = np.mod(draw + np.arctan2(s, c) + np.pi, two_pi) - np.pi
        return th

    def theta_log_prior(self, theta, theta_parent) -> np.ndarray:
        """log G(theta_k | theta_parent) per node (eqs. 4-5, normalised; MODEL.md section 2)."""
        h = self.hyper
        lp = h.kappa_rho * np.cos(theta[:, 0] - theta_parent[:, 0]) - LOG_2PI - log_i0(
            h.kappa_rho)
        prev, par, cur = theta[:, :-1], theta_parent[:, 1:], theta[:, 1:]
        c = h.kappa_nd * np.cos(prev) + h.kappa_rho * np.cos(par)
        s = h.kappa_nd * np.sin(prev) + h.kappa_rho * np.sin(par)
        lp = lp + np.sum(h.kappa_nd * np.cos(cur - prev) + h.kappa_rho * np.cos(cur - par)
                         - LOG_2PI - log_i0(np.hypot(c, s)), axis=1)
        return lp

    def log_base(self, state, nodes=None) -> np.ndarray:
        """log G(phi_k | phi_parent) for ``nodes`` (default: all non-root nodes)."""
        h = self.hyper
        nodes = np.arange(1, state.parents.size) if nodes is None else np.atleast_1d(nodes)
        par = state.parents[nodes]
        lp = (gamma_logpdf(state.s_x[nodes], h.a_sx, h.b_sx)
              + gamma_logpdf(state.s_yh[nodes], h.a_syh, h.b_syh)
              + gamma_logpdf(state.s_yv[nodes], h.a_syv, h.b_syv)
              + gamma_logpdf(state.s_T[nodes], h.a_sT, h.b_sT))
        ends = self.joint_means(state)[par]
        sT = state.s_T[par]
        F = state.T.shape[1]
        sq = np.sum((state.T[nodes] - ends) ** 2, axis=(1, 2))
        lp = lp + F * (np.log(sT) - LOG_2PI) - 0.5 * sT * sq
        return lp + self.theta_log_prior(state.theta[nodes], state.theta[par])

    # -- likelihood (MODEL.md section 3, paper eq. 13) --------------------------------------
    def log_lik_table(self, state, data, params: NodeArrays | None = None,
                      markers=None, paired: bool = False) -> np.ndarray:
        """log p(x_i | phi) with y_i integrated out (Woodbury form, O(F)), for all pairs.

        Returns an (n_markers, n_nodes) array for the given node parameter sets (default: the
        state's nodes 1..K, columns 0..K-1) and markers (default: all). With ``paired``,
        params have leading shape (n_markers, B) and marker n is scored against its own B.
        """
        X, M, Fi = self.observations(state, data)
        if markers is not None:
            X, M, Fi = X[markers], M[markers], Fi[markers]
        if params is None:
            params = {f: getattr(state, f)[1:] for f in self.node_fields}
        if paired:
            return woodbury_log_lik_paired(X, M, Fi, params)
        return woodbury_log_lik(X, M, Fi, params)

    def log_lik_own(self, state, data) -> np.ndarray:
        """log p(x_i | phi_{c_i}) with y integrated out, for every marker (I,)."""
        c = state.indicators
        params = {f: getattr(state, f)[c][:, None] for f in self.node_fields}
        return self.log_lik_table(state, data, params, paired=True)[:, 0]

    # -- latents --------------------------------------------------------------------------
    def sample_latents(self, state, data, markers, rng):
        """Draw y_i from its Gaussian conditional for ``markers`` (MODEL.md section 4)."""
        X, M, Fi = self.observations(state, data)
        markers = np.atleast_1d(np.asarray(markers, dtype=np.int64))
        k = state.indicators[markers]
        mean, sd = y_conditional(X[markers], M[markers], Fi[markers], state.s_x[k],
                                 state.s_yh[k], state.s_yv[k], state.T[k], state.theta[k])
        y = np.array(state.y)
        y[markers] = mean + sd * rng.standard_normal(mean.shape)
        return state.replace(y=y)

    def propose_attachment(self, state, data, r: int, new_parent: int, rng,
                           flip: bool = False):
        """Re-attach node r under ``new_parent`` with T_r redrawn from its Gaussian full
        conditional there (MODEL.md section 7); with ``flip``, the stick is also turned end
        for end first (:meth:`flip_node`).

        Returns ``(proposal, log q(T_new | new parent), log q(T_old | old parent))``.
        """
        from .stick_updates import T_conditional

        mean_old, prec_old = T_conditional(self, state, data, [r])
        moved = state.replace(parents=_tree.reattach(state.parents, r, new_parent))
        if flip:
            moved = self.flip_node(moved, r)
        mean_new, prec_new = T_conditional(self, moved, data, [r])
        sd = 1.0 / np.sqrt(prec_new[0])[:, None]
        T_r = mean_new[0] + sd * rng.standard_normal(mean_new[0].shape)
        T = np.array(moved.T)
        T[r] = T_r
        return (moved.replace(T=T), _gauss2(T_r, mean_new[0], prec_new[0]),
                _gauss2(state.T[r], mean_old[0], prec_old[0]))

    def flip_node(self, state, r: int):
        """Turn stick r end for end: theta + pi, y -> (l - y_1, -y_2) for its markers, the
        joint moved to the old distal end. The data's fitted positions are unchanged; it is
        an involution with unit Jacobian (up to the 2 pi wrap of theta), so a move may
        propose it with a fixed probability. Subtree moves use it (MODEL.md section 7)."""
        L = stick_lengths(state.s_yh)
        theta, T, y = np.array(state.theta), np.array(state.T), np.array(state.y)
        T[r] += rotate(theta[r], np.array([L[r], 0.0]))
        theta[r] = np.angle(np.exp(1j * (theta[r] + np.pi)))
        members = state.indicators == r
        y[members, 0] = L[r] - y[members, 0]
        y[members, 1] = -y[members, 1]
        return state.replace(theta=theta, T=T, y=y)

    def param_scan(self, state, data, nodes, markers, rng, target=None):
        """A scan over ``nodes``' parameters (y integrated out) with its log density
        (see :func:`bnptree.models.stick_updates.param_scan`)."""
        from .stick_updates import param_scan

        return param_scan(self, state, data, nodes, markers, rng, target)

    def fit_nodes(self, state, data, nodes):
        """Data-driven parameters for ``nodes`` (rigid fits; see ``stick_init.fit_nodes``)."""
        from .stick_init import fit_nodes

        return fit_nodes(self, state, data, nodes)

    def refine_launch(self, state, data, nodes):
        """Each launch scan starts from the sticks turned to their best common rotation
        (``stick_init.align_rotations``): deterministic, so it may shape a launch."""
        from .stick_init import align_rotations

        return align_rotations(self, state, data, nodes)

    def launch_variants(self, state, data, nodes) -> list:
        """Alternative launch states for split-merge: the rigid fit as given, and, when one
        of ``nodes`` hangs from the root, the same sticks turned end for end (theta + pi,
        the joint moved to the old distal end).

        A stick whose parent holds its joint only loosely (a root child when the root's
        s_T is small) has a posterior mode for each orientation; a proposal that mixes
        both launches reaches either (MODEL.md section 6). Deeper sticks have their joint
        pinned at the parent's end, where the flipped launch adds nothing but cost. The
        choice depends only on the launch's tree, which the move builds from the parts of
        the state it leaves unchanged, so forward and reverse densities use the same rule.
        """
        if not np.any(state.parents[np.asarray(nodes, dtype=np.int64)] == 0):
            return [state]
        flipped = state
        for k in nodes:
            flipped = self.flip_node(flipped, int(k))
        return [state, flipped]

    # -- blocks ---------------------------------------------------------------------------
    def blocks(self) -> dict[str, Block]:
        """The parameter blocks (MODEL.md section 4), each bound to this model."""
        from functools import partial

        from . import stick_updates as U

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
                          log_conditional=bind(U.s_yh_log_conditional), get=U.s_yh_get,
                          set=U.s_yh_set, width=0.5),
            "growth": Block("growth", "kernel", update=bind(U.update_growth)),
            "x_missing": Block("x_missing", "conjugate", update=bind(U.update_missing)),
        }

    # -- simulation -----------------------------------------------------------------------
    def sample_prior(self, n_markers: int, n_frames: int, rng: np.random.Generator,
                     tree=None, mask=None) -> tuple[StickState, MarkerData]:
        """Draw (state, data) from the joint: tree, node parameters in tree order, y, x.

        ``tree=(parents, indicators)`` holds the tree fixed (the prior is then conditional on
        it); ``mask`` (I, F) marks which entries are observed (default: all).
        """
        h = self.hyper
        I, F = int(n_markers), int(n_frames)
        if I < 1 or F < 2:
            raise ValueError(f"need n_markers >= 1 and n_frames >= 2, got {I}, {F}")
        if h.growth_prior is not None and tree is None:
            growth = float(rng.gamma(h.growth_prior[0], 1.0 / h.growth_prior[1]))
        else:
            growth = h.growth
        if tree is None:
            parents, indicators = TreePrior(growth).sample(I, rng)
        else:
            parents, indicators = _tree.validate(*tree)
            if indicators.size != I:
                raise ValueError(f"tree has {indicators.size} data, expected {I}")
        K = parents.size - 1
        nan = np.full(K + 1, np.nan)
        s_T = nan.copy()
        s_T[0] = rng.gamma(h.a_0T, 1.0 / h.b_0T)
        state = StickState(parents=parents, indicators=indicators, s_x=nan.copy(),
                           s_yh=nan.copy(), s_yv=nan.copy(), s_T=s_T,
                           T=np.zeros((K + 1, F, 2)), theta=np.zeros((K + 1, F)),
                           y=np.zeros((I, 2)), growth=growth)
        state = draw_nodes_in_tree_order(self, state, rng)
        if mask is None:
            data = MarkerData(np.zeros((I, F, 2)), _checked=True)
        else:
            m = np.asarray(mask, dtype=bool)
            if m.shape != (I, F):
                raise ValueError(f"mask must have shape ({I}, {F}), got {m.shape}")
            x = np.zeros((I, F, 2))
            x[~m] = np.nan
            data = MarkerData(x)
        return self.sample_data(state, rng, data=data, latents=True)

    def sample_data(self, state, rng, data: MarkerData | None = None,
                    latents: bool = True) -> tuple[StickState, MarkerData]:
        """Redraw x given the rest, and the latents (y, imputed entries) when ``latents``.

        Keeps ``data``'s mask, names and units (default: every entry observed).
        """
        k = state.indicators
        I, F = k.size, state.T.shape[1]
        if latents:
            sd = np.column_stack([1.0 / np.sqrt(state.s_yh[k]), 1.0 / np.sqrt(state.s_yv[k])])
            mean = np.column_stack([0.5 * stick_lengths(state.s_yh)[k], np.zeros(I)])
            state = state.replace(y=mean + sd * rng.standard_normal((I, 2)))
        x = (rotate(state.theta[k], state.y[:, None, :]) + state.T[k]
             + rng.standard_normal((I, F, 2)) / np.sqrt(state.s_x[k])[:, None, None])
        if data is None:
            data = MarkerData(x, _checked=True)
        else:
            data = data.with_positions(x)
        if self.missing == "impute" and data.has_missing:
            # the imputed entries are latents: redrawn with y, kept otherwise
            if latents or state.x_missing is None:
                state = state.replace(x_missing=np.where(data.mask[..., None], 0.0, x))
        elif state.x_missing is not None:
            state = state.replace(x_missing=None)
        return state, data

    def init_state(self, data: MarkerData, rng, how: str = "single") -> StickState:
        """A starting state: ``"single"`` (one stick holding every marker, fitted to them)
        or ``"prior"`` (tree and parameters from the prior, y from its conditional)."""
        from .stick_init import fit_sticks

        x_missing = self.initial_imputation(data)
        if how == "single":
            I = data.n_markers
            return fit_sticks(self, data, np.array([-1, 0]), np.ones(I, dtype=np.int64),
                              x_missing=x_missing)
        if how == "prior":
            state, _ = self.sample_prior(data.n_markers, data.n_frames, rng)
            state = state.replace(x_missing=x_missing)
            return self.sample_latents(state, data, np.arange(data.n_markers), rng)
        raise ValueError(f"unknown init {how!r}; use 'single' or 'prior'")

    # -- density --------------------------------------------------------------------------
    def log_prior(self, state) -> float:
        """log p(tree, lambda, phi): the tree prior, lambda's prior, the root's s_T and the
        base density of every node (MODEL.md sections 1-2)."""
        h = self.hyper
        lp = TreePrior(state.growth).log_prob(state.parents, state.indicators)
        if h.growth_prior is not None:
            lp += float(gamma_logpdf(state.growth, *h.growth_prior))
        lp += float(gamma_logpdf(state.s_T[0], h.a_0T, h.b_0T))
        return lp + float(np.sum(self.log_base(state)))

    def log_joint(self, state, data: MarkerData) -> float:
        """log p(tree, lambda, phi, y, x): every term of MODEL.md sections 1-3."""
        return self.log_prior(state) + float(np.sum(self.log_lik_data(state, data)))

    def log_joint_marginal(self, state, data: MarkerData) -> float:
        """log p(tree, lambda, phi, x) with every y_i integrated out (the Woodbury form)."""
        return self.log_prior(state) + float(np.sum(self.log_lik_own(state, data)))

    def log_lik_data(self, state, data: MarkerData) -> np.ndarray:
        """Per-marker log p(y_i | phi) + log p(x_i | y_i, phi) (observed or imputed entries)."""
        X, M, Fi = self.observations(state, data)
        k = state.indicators
        L = stick_lengths(state.s_yh)
        ly = (0.5 * (np.log(state.s_yh[k]) + np.log(state.s_yv[k])) - LOG_2PI
              - 0.5 * state.s_yh[k] * (state.y[:, 0] - 0.5 * L[k]) ** 2
              - 0.5 * state.s_yv[k] * state.y[:, 1] ** 2)
        res = X - rotate(state.theta[k], state.y[:, None, :]) - state.T[k]
        sq = np.sum(M * np.sum(res**2, axis=-1), axis=1)
        lx = Fi * (np.log(state.s_x[k]) - LOG_2PI) - 0.5 * state.s_x[k] * sq
        return ly + lx

    # -- continuous parameters as a vector (for emcee and optimisers) -----------------------
    def continuous_fields(self, state) -> list[tuple[str, tuple, str]]:
        """The continuous parameters for a fixed tree: ``(field, index, transform)`` triples.

        Precisions are exposed as logs, angles as ``"angle"``, the rest unchanged.
        """
        nodes = slice(1, None)
        return [("s_x", (nodes,), "log"), ("s_yh", (nodes,), "log"),
                ("s_yv", (nodes,), "log"), ("s_T", (slice(None),), "log"),
                ("T", (nodes,), "identity"), ("theta", (nodes,), "angle"),
                ("y", (slice(None),), "identity")]

    def to_vector(self, state) -> np.ndarray:
        """Pack :meth:`continuous_fields` into one vector (logs of precisions)."""
        parts = []
        for field, idx, tr in self.continuous_fields(state):
            v = np.asarray(getattr(state, field)[idx], dtype=float).ravel()
            parts.append(np.log(v) if tr == "log" else v)
        return np.concatenate(parts)

    def from_vector(self, state, vector) -> tuple[StickState, float]:
        """Unpack a vector into a state; returns it and the log Jacobian of the transform."""
        vector = np.asarray(vector, dtype=float)
        fields = self.continuous_fields(state)
        need = sum(np.asarray(getattr(state, f)[idx]).size for f, idx, _ in fields)
        if vector.shape != (need,):
            raise ValueError(f"vector has {vector.size} entries, the state needs {need}")
        changes, pos, logjac = {}, 0, 0.0
        for field, idx, tr in fields:
            arr = np.array(changes.get(field, getattr(state, field)), dtype=float)
            n = arr[idx].size
            v = vector[pos: pos + n].reshape(arr[idx].shape)
            pos += n
            if tr == "log":
                logjac += float(np.sum(v))
                v = np.exp(v)
            arr[idx] = v
            changes[field] = arr
        return state.replace(**changes), logjac

    def trace_summaries(self, state, data: MarkerData) -> dict[str, np.ndarray]:
        """Per-marker quantities comparable across draws (labels change between draws): the
        length and depth of each marker's stick, its stick's joint per frame, and the
        predictive mean ``R y + T`` at unobserved entries (NaN where observed)."""
        c = state.indicators
        out = {"marker_length": stick_lengths(state.s_yh)[c],
               "marker_depth": _tree.depths(state.parents)[c].astype(float),
               "marker_joint": state.T[c]}
        if data.has_missing:
            pred = rotate(state.theta[c], state.y[:, None, :]) + state.T[c]
            out["missing_predictive"] = np.where(data.mask[..., None], np.nan, pred)
        return out

    def trace_dims(self) -> dict:
        """Dimension names of the trace's posterior arrays (after chain and draw)."""
        return {"node_T": ["node", "frame", "xy"], "node_theta": ["node", "frame"],
                "marker_length": ["marker"], "marker_depth": ["marker"],
                "marker_joint": ["marker", "frame", "xy"],
                "missing_predictive": ["marker", "frame", "xy"]}

    # -- summaries ------------------------------------------------------------------------
    def statistics(self, state, data: MarkerData) -> dict[str, np.ndarray]:
        """Label-invariant statistics of (state, data) for Geweke tests and traces.

        Global: K, depth, number of root children, largest node size, lambda, s_T of the
        root. Per marker i (with k = c_i): the precisions and length of its stick, its
        stick's joint per frame, cos/sin of its stick's angle, of the angle relative to the
        parent stick and of the frame-to-frame change, its local position y_i and x_i.
        """
        p, c = state.parents, state.indicators
        K = p.size - 1
        counts = _tree.node_counts(c, K + 1)
        th = state.theta
        rel = th - th[p.clip(0)]
        rel[0] = 0
        step = np.diff(th, axis=1)
        out = {
            "K": np.array(float(K)),
            "depth": np.array(float(_tree.tree_depth(p))),
            "root_children": np.array(float(np.sum(p[1:] == 0))),
            "largest_node": np.array(float(counts.max())),
            "growth": np.array(float(state.growth)),
            "s_T_root": np.array(float(state.s_T[0])),
            "s_x": state.s_x[c],
            "log_s_yh": np.log(state.s_yh[c]),
            "s_yv": state.s_yv[c],
            "s_T": state.s_T[c],
            "length": stick_lengths(state.s_yh)[c],
            "T": state.T[c],
            "cos_theta": np.cos(th[c]),
            "sin_theta": np.sin(th[c]),
            "cos_rel": np.cos(rel[c]),
            "sin_rel": np.sin(rel[c]),
            "cos_step": np.cos(step[c]),
            "mean_cos_rel": np.array(np.mean(np.cos(rel[1:]))) if K else np.array(1.0),
            "mean_cos_step": np.array(np.mean(np.cos(step[1:]))) if K else np.array(1.0),
            "y": state.y,
            "x_mean": np.nanmean(data.positions, axis=1),
        }
        if state.x_missing is not None:
            out["x_missing"] = state.x_missing
        return out


def y_conditional(X, M, Fi, s_x, s_yh, s_yv, T, theta):
    """Mean and sd of y_i | x_i, phi (MODEL.md section 4), vectorised over markers.

    All node arguments are already gathered per marker (first axis = markers).
    """
    prec_d = np.column_stack([s_yh, s_yv])
    P = prec_d + (s_x * Fi)[:, None]
    w = np.sum(M[..., None] * rotate_t(theta, X - T), axis=1)
    prior_mean = np.column_stack([3.0 / np.sqrt(s_yh), np.zeros_like(s_yh)])
    mean = (prec_d * prior_mean + s_x[:, None] * w) / P
    return mean, 1.0 / np.sqrt(P)


def _unpack(params: NodeArrays):
    return tuple(np.asarray(params[f], dtype=float) for f in ("s_x", "s_yh", "s_yv", "T", "theta"))


def _woodbury_combine(Fi, s_x, s_yh, s_yv, sumsq, u1, u2):
    """The closed form of MODEL.md section 3 from the frame sums (all broadcast to (n, B))."""
    sxF = s_x * Fi
    return (Fi * (np.log(s_x) - LOG_2PI)
            - 0.5 * (np.log1p(sxF / s_yh) + np.log1p(sxF / s_yv))
            - 0.5 * s_x * sumsq
            + 0.5 * s_x**2 * (u1**2 / (s_yh + sxF) + u2**2 / (s_yv + sxF)))


def woodbury_log_lik(X, M, Fi, params: NodeArrays) -> np.ndarray:
    """MODEL.md section 3's marginal log likelihood for all (marker, node) pairs.

    X (I, F, 2) with zeros where unobserved, M (I, F) mask, Fi (I,) observed counts; params
    hold B node-parameter sets. Every sum over frames is a matrix product, so the cost is
    O(I B F).
    """
    s_x, s_yh, s_yv, T, th = _unpack(params)
    half = 3.0 / np.sqrt(s_yh)  # l / 2
    cos, sin = np.cos(th), np.sin(th)
    c1 = half[:, None] * cos + T[..., 0]  # centre R L/2 + T, (B, F)
    c2 = half[:, None] * sin + T[..., 1]
    X1, X2 = X[..., 0], X[..., 1]
    sumsq = (np.sum(M * (X1**2 + X2**2), axis=1)[:, None]
             - 2.0 * (X1 @ c1.T + X2 @ c2.T) + M @ (c1**2 + c2**2).T)
    rtT1 = cos * T[..., 0] + sin * T[..., 1]
    rtT2 = -sin * T[..., 0] + cos * T[..., 1]
    u1 = X1 @ cos.T + X2 @ sin.T - Fi[:, None] * half[None, :] - M @ rtT1.T
    u2 = -X1 @ sin.T + X2 @ cos.T - M @ rtT2.T
    return _woodbury_combine(Fi[:, None], s_x[None, :], s_yh[None, :], s_yv[None, :],
                             sumsq, u1, u2)


def woodbury_log_lik_paired(X, M, Fi, params: NodeArrays) -> np.ndarray:
    """As :func:`woodbury_log_lik`, but marker n is scored only against ``params[n]``:
    params have leading shape (n, B) and the result is (n, B)."""
    s_x, s_yh, s_yv, T, th = _unpack(params)
    half = 3.0 / np.sqrt(s_yh)
    cos, sin = np.cos(th), np.sin(th)
    c1 = half[..., None] * cos + T[..., 0]  # (n, B, F)
    c2 = half[..., None] * sin + T[..., 1]
    X1, X2 = X[..., 0], X[..., 1]

    def fsum(a, b):  # sum over frames of a (n, F) times b (n, B, F)
        return np.einsum("nf,nbf->nb", a, b)

    sumsq = (np.sum(M * (X1**2 + X2**2), axis=1)[:, None]
             - 2.0 * (fsum(X1, c1) + fsum(X2, c2)) + fsum(M, c1**2 + c2**2))
    rtT1 = cos * T[..., 0] + sin * T[..., 1]
    rtT2 = -sin * T[..., 0] + cos * T[..., 1]
    u1 = fsum(X1, cos) + fsum(X2, sin) - Fi[:, None] * half - fsum(M, rtT1)
    u2 = -fsum(X1, sin) + fsum(X2, cos) - fsum(M, rtT2)
    return _woodbury_combine(Fi[:, None], s_x, s_yh, s_yv, sumsq, u1, u2)


def _gauss2(v, mean, prec) -> float:
    """log density of independent isotropic 2-D Gaussians, v and mean (F, 2), prec (F,)."""
    return float(np.sum(np.log(prec) - LOG_2PI - 0.5 * prec * np.sum((v - mean) ** 2, -1)))


def _check_data(state, data) -> None:
    if not isinstance(data, MarkerData):
        raise ValueError(f"data must be MarkerData, got {type(data)!r}")
    if data.n_markers != state.indicators.size or data.n_frames != state.T.shape[1]:
        raise ValueError(f"data are {data.n_markers} markers x {data.n_frames} frames but the "
                         f"state has {state.indicators.size} x {state.T.shape[1]}")

