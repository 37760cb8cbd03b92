"""Tempered stick models, 2-D and 3-D (docs/model.md section 8, "Tempered models"): the target
p(tree, phi) p(x | tree, phi)^beta in the coordinates s_x = beta x the noise precision. Its
log joint against the definition, Geweke tests of the moves at beta < 1 (forward draws
from the tempered prior), and the mutants that leave the tempering out of one move."""

import numpy as np
import pytest
from forward_cache import shared_geweke_test
from mutants import UntemperedGibbs, UntemperedNoise

from bnptree import StickFigure3DModel, StickFigureModel, default_kernel, moves, parameter_kernel
from bnptree.models.stick2d import rotate
from bnptree.models.stick2d.tempering import tempered_tree_weight

BETA = 0.6
TEMPERED = StickFigureModel.paper(growth_prior=(2.0, 2.0), likelihood_power=BETA)
# learned scales and anchor as in tests/test_structure_moves.py (a_0T = b_0T = 4: the root
# children's joints about the anchor keep finite fourth moments, which the test's squared
# statistics need)
TEMPERED_SCALED = StickFigureModel.paper(growth_prior=(2.0, 2.0), scale_prior=(20.0, 20.0),
                                         anchor_sd=1.5, a_0T=4.0, b_0T=4.0,
                                         likelihood_power=BETA)
TEMPERED_3D = StickFigure3DModel.paper(growth_prior=(2.0, 2.0), likelihood_power=BETA)
TEMPERED_3D_FREE = StickFigure3DModel.paper(growth_prior=(2.0, 2.0), scale_prior=(20.0, 20.0),
                                            anchor_sd=1.5, a_0T=4.0, b_0T=4.0,
                                            likelihood_power=BETA)
RUN = dict(n_forward=4000, n_chains=400, n_steps=10, seed=3, n_markers=5, n_frames=2)


def _fitted_2d(state):
    k = state.indicators
    return rotate(state.theta[k], state.y[:, None, :]) + state.T[k]


def _fitted_3d(state):
    k = state.indicators
    return np.einsum("ifab,ib->ifa", state.R[k], state.y) + state.T[k]


def _log_p_x_given_y(state, data, fitted):
    """log p(x | y, tree, phi) (docs/model.md sections 3 and 10): x_if ~ N(fitted_if,
    I / s_x,k) over the observed entries, fitted = R_kf y_i + T_kf."""
    k = state.indicators
    sq = np.where(data.mask, np.sum((data.filled - fitted) ** 2, -1), 0.0).sum(axis=1)
    n = 0.5 * data.n_dims * data.mask.sum(axis=1)
    return float(np.sum(n * np.log(state.s_x[k] / (2 * np.pi)) - 0.5 * state.s_x[k] * sq))


def _untempered_log_joint(base, state, data, fitted):
    """log p(tree, phi) + beta log p(x | tree, phi) under the untempered ``base`` at the
    noise precisions s_x / beta, plus the log Jacobian -K log beta of s_x -> beta s_x: the
    definition of the target, with log p(y | phi) + beta log p(x | y, phi) for the data's
    part."""
    s = state.replace(s_x=state.s_x / BETA)
    K = state.parents.size - 1
    x_part = _log_p_x_given_y(s, data, fitted(s))
    y_part = float(np.sum(base.log_lik_data(s, data))) - x_part
    return base.log_prior(s) - K * np.log(BETA) + y_part + BETA * x_part


def _log_y_conditional(state, data):
    """log p(y | x, tree, phi) of the state's y: the Gaussian of docs/model.md section 4 at
    the state's noise precisions."""
    from scipy.stats import norm

    from bnptree.models.stick2d.likelihood import y_conditional

    k = state.indicators
    mean, sd = y_conditional(data.filled, data.mask_float, data.n_observed_float, state.s_x[k],
                             state.s_yh[k], state.s_yv[k], state.T[k], state.theta[k])
    return float(np.sum(norm.logpdf(state.y, mean, sd)))


def test_the_log_joint_is_the_tempered_target_up_to_a_constant():
    # with y: against the definition, the same constant for states of different trees and
    # sizes on the same data (one entry unobserved); with y integrated out: the joint less
    # the log density of y's conditional
    rng = np.random.default_rng(0)
    _, data = TEMPERED.sample_prior(5, 3, rng, mask=np.arange(15).reshape(5, 3) != 4)
    diffs, sizes = [], set()
    for _ in range(12):
        state, _ = TEMPERED.sample_prior(5, 3, rng)
        sizes.add(state.parents.size)
        joint = TEMPERED.log_joint(state, data)
        diffs.append(joint - _untempered_log_joint(StickFigureModel.paper(
            growth_prior=(2.0, 2.0)), state, data, _fitted_2d))
        np.testing.assert_allclose(joint - TEMPERED.log_joint_marginal(state, data),
                                   _log_y_conditional(state, data), atol=1e-8)
    assert len(sizes) > 1
    np.testing.assert_allclose(diffs, diffs[0], atol=1e-8)


def test_the_3d_log_joint_is_the_tempered_target_up_to_a_constant():
    # as above, x_if ~ N(R_kf y_i + T_kf, I / s_x,k) in 3-D
    rng = np.random.default_rng(0)
    _, data = TEMPERED_3D.sample_prior(5, 3, rng, mask=np.arange(15).reshape(5, 3) != 4)
    base = StickFigure3DModel.paper(growth_prior=(2.0, 2.0))
    diffs, sizes = [], set()
    for _ in range(12):  # (states of any tree: drawn from the untempered prior)
        state, _ = base.sample_prior(5, 3, rng)
        sizes.add(state.parents.size)
        diffs.append(TEMPERED_3D.log_joint(state, data)
                     - _untempered_log_joint(base, state, data, _fitted_3d))
    assert len(sizes) > 1
    np.testing.assert_allclose(diffs, diffs[0], atol=1e-8)


def test_the_tempered_prior_tree_weight_is_a_probability_and_one_on_a_single_node():
    h = TEMPERED.hyper
    counts = np.full(5, 2.0)
    assert tempered_tree_weight(h, np.ones(5, int), counts, 2) == pytest.approx(1.0)
    w = [tempered_tree_weight(h, np.array(c), counts, 2)
         for c in ([1, 1, 2, 2, 3], [1, 2, 3, 4, 5], [1, 1, 1, 1, 2])]
    assert all(0 < v < 1 for v in w)
    with pytest.raises(ValueError, match="proper only"):
        tempered_tree_weight(h, np.ones(40, int), np.full(40, 2.0), 2)


def test_tempering_is_checked():
    with pytest.raises(ValueError, match="likelihood_power"):
        StickFigureModel(likelihood_power=0.0)
    with pytest.raises(ValueError, match="likelihood_power"):
        StickFigureModel(likelihood_power=1.5)
    with pytest.raises(ValueError, match="likelihood_power"):
        StickFigure3DModel(likelihood_power=-0.5)


CASES = {
    "indicators": (TEMPERED, moves.GibbsIndicators()),
    "split-merge": (TEMPERED, moves.SplitMerge()),
    "subtree": (TEMPERED, moves.SubtreeMove()),
    "reversal": (TEMPERED, moves.ChainReversal()),
    "parameter-kernel": (TEMPERED, parameter_kernel(TEMPERED)),
    "default-kernel-scales": (TEMPERED_SCALED, default_kernel(TEMPERED_SCALED)),
    "3d-indicators": (TEMPERED_3D, moves.GibbsIndicators()),
    "3d-parameter-kernel": (TEMPERED_3D, parameter_kernel(TEMPERED_3D)),
    "3d-default-kernel-scales": (TEMPERED_3D_FREE, default_kernel(TEMPERED_3D_FREE)),
}
# (the 3-D default kernel costs several ms a step at this size: 6 steps, as in
# tests/test_geweke_3d.py)
STEPS = {"3d-default-kernel-scales": 6}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CASES))
def test_tempered_move_leaves_the_tempered_joint_invariant(name):
    model, move = CASES[name]
    res = shared_geweke_test(model, move, **dict(RUN, n_steps=STEPS.get(name, 10)))
    assert res.passed(4.0), res.summary()


@pytest.mark.slow
@pytest.mark.parametrize("model", [TEMPERED, TEMPERED_3D], ids=["2d", "3d"])
def test_noise_drawn_with_the_untempered_shape_fails(model):
    res = shared_geweke_test(model, UntemperedNoise(), **RUN)
    assert not res.passed(4.0), res.summary()


@pytest.mark.slow
def test_gibbs_without_the_tempering_term_fails():
    res = shared_geweke_test(TEMPERED, UntemperedGibbs(), **RUN)
    assert not res.passed(4.0), res.summary()
