"""Geweke joint-distribution tests of every parameter move (docs/model.md section 9).

Each move alternates with redrawing the data; the states must match forward draws from the
joint. The planted mutants (the paper's uncorrected rotation update, an imputation with the
wrong variance) must fail the same test, which shows the test has power.
"""

import numpy as np
import pytest
from forward_cache import shared_geweke_test
from mutants import AnchorWithoutFrames, ScalesCountingOneStick, UncorrectedRotations

from bnptree import Repeat, StickFigureModel, moves, parameter_kernel
from bnptree.diagnostics import geweke_forward, geweke_test
from bnptree.models.stick2d import rotate

TREE = (np.array([-1, 0, 1, 1]), np.array([1, 1, 2, 3, 3]))  # a chain and a fork
MASK = np.ones((5, 3), dtype=bool)
MASK[0, 1] = MASK[3, 2] = MASK[4, 0] = False
COUPLED = StickFigureModel.paper(kappa_rho=3.0, kappa_nd=3.0)  # angles strongly tied
# the learned scales (docs/model.md section 8), with a prior narrow enough for forward draws
SCALED = StickFigureModel.paper(kappa_rho=3.0, kappa_nd=3.0, scale_prior=(20.0, 20.0))
# and the learned anchor, with a prior narrow enough that the data stay near the origin
ANCHORED = StickFigureModel.paper(kappa_rho=3.0, kappa_nd=3.0, scale_prior=(20.0, 20.0),
                            anchor_sd=1.5)
RUN = dict(n_forward=4000, n_chains=400, n_steps=20)


class WrongVarianceImpute(moves.Impute):
    """Mutant: imputes with twice the observation variance."""

    def step(self, state, model, data, rng):
        c = state.indicators
        x = (rotate(state.theta[c], state.y[:, None, :]) + state.T[c]
             + rng.standard_normal(data.positions.shape)
             * np.sqrt(2 / state.s_x[c])[:, None, None])
        return (state.replace(x_missing=np.where(data.mask[..., None], 0.0, x)),
                moves.MoveInfo.single("impute", 1, 1))


CASES = {
    "y": (moves.LocalPositions(), COUPLED, dict(redraw_latents=False)),
    "translations": (moves.Translations(), COUPLED, {}),
    "rotations": (moves.Rotations(), COUPLED, {}),
    "rotations-paper-defaults": (moves.Rotations(), StickFigureModel.paper(), {}),
    "s_x": (moves.NoisePrecisions(), COUPLED, {}),
    "s_yv": (moves.VerticalPrecisions(), COUPLED, {}),
    "s_T": (moves.JointPrecisions(), COUPLED, {}),
    "s_yh": (moves.LengthPrecisions(), COUPLED, {}),
    "growth": (moves.Growth(), StickFigureModel.paper(growth_prior=(2.0, 1.0)), dict(tree=None)),
    "scales": (Repeat(moves.Scales(), 3), SCALED, {}),
    "anchor": (Repeat(moves.Anchor(), 3), ANCHORED, {}),
    "parameter-kernel-scales-anchor": (parameter_kernel(ANCHORED), ANCHORED, {}),
    "impute": (moves.Impute(), StickFigureModel.paper(missing="impute"),
               dict(mask=MASK, redraw_latents=False)),
    "y-with-missing": (moves.LocalPositions(), StickFigureModel.paper(),
                       dict(mask=MASK, redraw_latents=False)),
    "translations-with-missing": (moves.Translations(), StickFigureModel.paper(), dict(mask=MASK)),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CASES))
def test_parameter_move_leaves_the_joint_invariant(name):
    move, model, kw = CASES[name]
    kw = {"tree": TREE, **kw}
    res = shared_geweke_test(model, move, seed=2, **RUN, **kw)
    assert res.passed(4.0), res.summary()


@pytest.mark.slow
def test_rotation_without_the_I0_correction_fails():
    res = shared_geweke_test(COUPLED, UncorrectedRotations(), seed=2, tree=TREE, **RUN)
    assert not res.passed(4.0), res.summary()
    assert res.worst(1)[0][0].startswith(("mean_cos", "cos_"))


@pytest.mark.slow
def test_scales_counting_one_stick_fail():
    res = shared_geweke_test(SCALED, Repeat(ScalesCountingOneStick(), 3), seed=2, tree=TREE, **RUN)
    assert not res.passed(4.0), res.summary()
    assert res.worst(1)[0][0].startswith(("log_omega", "s_T", "s_yv", "s_yh", "length"))


@pytest.mark.slow
def test_anchor_without_the_frame_count_fails():
    res = shared_geweke_test(ANCHORED, Repeat(AnchorWithoutFrames(), 3), seed=2, tree=TREE, **RUN)
    assert not res.passed(4.0), res.summary()
    assert res.worst(1)[0][0].startswith("T_from_anchor")


@pytest.mark.slow
def test_imputation_with_the_wrong_variance_fails():
    res = shared_geweke_test(StickFigureModel.paper(missing="impute"), WrongVarianceImpute(),
                             seed=2, tree=TREE, mask=MASK, redraw_latents=False, **RUN)
    assert not res.passed(4.0), res.summary()
    assert res.worst(1)[0][0].startswith("x_missing")


def test_geweke_harness_reports_statistics():
    res = geweke_test(StickFigureModel.paper(), moves.NoisePrecisions(), n_forward=50, n_chains=10,
                      n_steps=2, tree=TREE)
    assert len(res.names) == res.z.size and res.z.size > 50
    assert "K" in res.names and "s_x[0]" in res.names and "s_x^2[0]" in res.names
    # with the tree fixed, K is the same everywhere: z = 0, not NaN
    assert res.z[res.names.index("K")] == 0
    assert "max |z|" in res.summary()
    with pytest.raises(ValueError):
        geweke_test(StickFigureModel.paper(), moves.NoisePrecisions(), n_chains=1)


def test_shared_forward_draws_give_the_same_result():
    model, run = StickFigureModel.paper(), dict(n_forward=40, n_chains=6, n_steps=2, tree=TREE)
    fwd = geweke_forward(model, n_forward=40, tree=TREE, seed=4)
    a = geweke_test(model, moves.NoisePrecisions(), seed=4, **run)
    b = geweke_test(model, moves.NoisePrecisions(), seed=4, forward=fwd, **run)
    assert a.names == b.names and np.array_equal(a.z, b.z) and fwd.n_forward == 40
    with pytest.raises(ValueError, match="another model"):  # drawn for another seed
        geweke_test(model, moves.NoisePrecisions(), seed=5, forward=fwd, **run)
    with pytest.raises(ValueError, match="another model"):  # or another model
        geweke_test(COUPLED, moves.NoisePrecisions(), seed=4, forward=fwd, **run)
