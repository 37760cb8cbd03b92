"""Planted mutants: each overrides one method of a correct move (or model) with a known
error, so the statistical tests can show that they catch it (docs/diagnostics.md)."""

import numpy as np

from bnptree import StickFigureModel
from bnptree.engine.move import Move, MoveInfo
from bnptree.engine.moves import (
    ChainReversal,
    GibbsIndicators,
    HalfTurn,
    NeighbourSplitMerge,
    ReRoot,
    SplitMerge,
)
from bnptree.engine.moves.reversal import reverse_chain
from bnptree.engine.restricted import LOG_SPLIT_TYPE
from bnptree.models.stick2d.conditionals import anchor_conditional
from bnptree.models.stick2d.moves import Anchor, Rotations, Scales


class PaperWeights(GibbsIndicators):
    """The paper's Gibbs weights: n_k for an existing node and lambda / (K + 1) per parent,
    without the path factors of the exact tree prior."""

    def log_prior_weights(self, parents, counts, alive, growth):
        K = int(alive.sum()) - 1
        existing = np.full(parents.size, -np.inf)
        new = np.full(parents.size, -np.inf)
        live = np.flatnonzero(alive)
        existing[live[1:]] = np.log(counts[live[1:]])
        new[live] = np.log(growth) - np.log(K + 1.0)
        return existing, new


class UncorrectedRotations(Rotations):
    """The paper's rotation update: eq. (19) accepted without the I0 correction g."""

    def log_correction(self, model, theta, parents):
        return np.zeros(theta.shape)


class _NoChildAssignment:
    def log_split_choice(self, n_children):
        return LOG_SPLIT_TYPE  # the 2^-n of the children's assignment left out


class SplitMergeNoChildAssignment(_NoChildAssignment, SplitMerge):
    """Split-merge without the child-assignment probability in its acceptance ratio."""


class NeighbourNoChildAssignment(_NoChildAssignment, NeighbourSplitMerge):
    """The neighbour split-merge without the child-assignment probability."""


class ScalesCountingOneStick(Scales):
    """omega drawn with a shape that counts the sticks' precisions once, not once per
    stick (a_syh + a_syv + a_sT instead of K times that)."""

    def step(self, state, model, data, rng):
        h = model.hyper
        a0, b0 = h.scale_prior
        shape = a0 + (h.a_syh + h.a_syv + h.a_sT) + h.a_0T
        rate = (b0 + h.b_syh * state.s_yh[1:].sum() + h.b_syv * state.s_yv[1:].sum()
                + h.b_sT * state.s_T[1:].sum() + h.b_0T * state.s_T[0])
        omega = float(rng.gamma(shape, 1.0 / rate))
        return state.replace(omega=omega), MoveInfo.single(self.name, 1, 1)


class AnchorWithoutFrames(Anchor):
    """The anchor drawn with a precision that counts each root child once, not once per
    frame (s_0T |H_0| instead of s_0T |H_0| F): its mean is right, its spread too wide."""

    def step(self, state, model, data, rng):
        mean, prec = anchor_conditional(model, state)
        T = np.array(state.T)
        T[0] = mean + rng.standard_normal(mean.shape) / np.sqrt(prec / state.T.shape[1])
        return state.replace(T=T), MoveInfo.single(self.name, 1, 1)


class ReversalAnchorAtNewChild(ChainReversal):
    """A chain reversal that puts the anchor at the new root child's mean joint instead of
    shifting it by the change of the root child's joint: not an involution, so the joint
    ratio alone is the wrong acceptance ratio."""

    def reverse(self, model, state, path, carry):
        out = reverse_chain(model, state, path, False)
        if carry:
            T = np.array(out.T)
            T[0] = out.T[int(path[-1])].mean(axis=0)
            out = out.replace(T=T)
        return out


class HalfTurnAlwaysAccepted(HalfTurn):
    """A half-turn accepted whenever it is proposed, as if the data term being unchanged
    made it free: the priors of the local positions and of the joints below are left out."""

    def step(self, state, model, data, rng):
        k = 1 + int(rng.integers(state.parents.size - 1)) if state.parents.size > 1 else 0
        return (model.half_turn(state, k) if k else state), MoveInfo.single(self.name, 1, 1)


class RerootKeepingRootChildren(ReRoot):
    """A re-rooting whose map leaves the root's other children at the root (only the path
    end's children move): not an involution, so the joint ratio and the choice ratio are
    the wrong acceptance ratio."""

    def reverse(self, model, state, path, carry):
        below = [int(u) for u in np.flatnonzero(state.parents == path[-1]) if u not in path]
        out = reverse_chain(model, state, path, carry)
        parents = np.array(out.parents)
        parents[np.asarray(below, dtype=np.int64)] = 0
        return out.replace(parents=parents)


class _PairsFromTheState:
    """A pair chooser that looks at the state: j from i's own node half the time."""

    def __init__(self, indicators):
        self.c = np.asarray(indicators)

    def draw(self, data, n_data, rng):
        i = int(rng.integers(n_data))
        same = np.flatnonzero(self.c == self.c[i])
        same = same[same != i]
        if same.size and rng.random() < 0.5:
            return i, int(same[rng.integers(same.size)])
        others = np.delete(np.arange(n_data), i)
        return i, int(others[rng.integers(others.size)])


class SplitMergePairsFromTheState(SplitMerge):
    """Split-merge whose pair choice depends on the state (more splits than the ratio
    allows for): the pair's probability no longer cancels."""

    def propose(self, state, model, data, rng):
        self.pairs = _PairsFromTheState(state.indicators)
        return super().propose(state, model, data, rng)


class UntemperedNoise(Move):
    """Mutant: s_x of a tempered model (docs/model.md section 8) drawn with the untempered
    shape a + D/2 sum_i F_i instead of a + beta D/2 sum_i F_i (2-D or 3-D)."""

    def step(self, state, model, data, rng):
        if data.n_dims == 3:
            from bnptree.models.stick3d.conditionals import s_x_conditional
        else:
            from bnptree.models.stick2d.conditionals import s_x_conditional

        shape, rate = s_x_conditional(model, state, data)
        h = model.hyper
        shape = shape + (1.0 - h.likelihood_power) * (shape - h.a_sx) / h.likelihood_power
        s = np.array(state.s_x)
        s[1:] = rng.gamma(shape[1:], 1.0 / rate[1:])
        return state.replace(s_x=s), MoveInfo.single("s_x", 1, 1)


class _UntemperedTable:
    """A tempered model whose likelihood table leaves out (s_x)^(-(1 - beta) D / 2)."""

    def __init__(self, model):
        self._model = model

    def __getattr__(self, name):
        return getattr(self._model, name)

    def log_lik_table(self, state, data, params=None, markers=None, paired=False):
        table = self._model.log_lik_table(state, data, params, markers, paired)
        if params is None:
            params = {"s_x": state.s_x[1:]}
        from bnptree.models.stick2d.tempering import log_factor

        Fi = self._model.observations(state, data)[2]
        Fi = Fi if markers is None else Fi[markers]
        s_x = np.asarray(params["s_x"], dtype=float)
        return table - log_factor(self._model.hyper, Fi[:, None],
                                  s_x if paired else s_x[None, :], data.n_dims)


class UntemperedGibbs(GibbsIndicators):
    """Mutant: the Gibbs indicator weights of a tempered model without its tempering term."""

    def step(self, state, model, data, rng):
        return super().step(state, _UntemperedTable(model), data, rng)



class KeepingLatents(StickFigureModel):
    """Mutant model: ``sample_latents`` returns the state as it is, so that after an accepted
    split-merge the moved markers keep the latents the proposal's scans left (local
    positions at their conditional means, imputed entries unchanged)."""

    def sample_latents(self, state, data, markers, rng):
        return state
