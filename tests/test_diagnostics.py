"""The user-facing checks: emcee cross-check of the parameter moves, and helpers."""

import numpy as np
import pytest

from bnptree import StickFigure3DModel, StickFigureModel, moves, parameter_kernel
from bnptree.diagnostics import batch_means_se, emcee_crosscheck
from bnptree.models.stick2d import conditionals as C

# root + one stick, precise observations: a unimodal posterior that emcee samples well
MODEL = StickFigureModel.paper(a_sx=1000.0, b_sx=1.0)
TREE = (np.array([-1, 0]), np.array([1, 1, 1, 1]))


class DoubledShapeNoise(moves.NoisePrecisions):
    """Mutant: counts each 2-D observation twice in the shape of s_x's Gamma."""

    def step(self, state, model, data, rng):
        shape, rate = C.s_x_conditional(model, state, data)
        s = np.array(state.s_x)
        s[1:] = rng.gamma(2 * shape[1:] - model.hyper.a_sx, 1 / rate[1:])
        return state.replace(s_x=s), moves.MoveInfo.single("s_x", 1, 1)


def problem(model=MODEL):
    return model.sample_prior(4, 3, np.random.default_rng(3), tree=TREE)


@pytest.mark.slow
def test_parameter_moves_agree_with_emcee():
    state, data = problem()
    res = emcee_crosscheck(MODEL, parameter_kernel(MODEL), state, data, n_draws=6000,
                           n_emcee_steps=3000, seed=1)
    assert res.max_abs_z < 4.5, res.summary()
    assert 0.1 < res.emcee_acceptance < 0.6
    # the kernel's posterior sds match emcee's within 15%
    np.testing.assert_allclose(res.kernel_sd, res.emcee_sd, rtol=0.15)


@pytest.mark.slow
def test_parameter_moves_with_learned_scales_agree_with_emcee():
    # the scales omega and nu and the anchor (docs/model.md section 8) are among the
    # compared parameters
    # (a narrow anchor prior: the figure's common translation mixes slowly in both samplers)
    model = StickFigureModel.paper(a_sx=1000.0, b_sx=1.0, scale_prior=(20.0, 20.0), anchor_sd=0.5)
    state, data = problem(model)
    res = emcee_crosscheck(model, parameter_kernel(model), state, data, n_draws=6000,
                           n_emcee_steps=3000, seed=1)
    assert any(n.startswith("log omega") for n in res.names), res.names
    assert any(n.startswith("log nu") for n in res.names), res.names
    assert any(n.startswith("anchor") for n in res.names), res.names
    assert res.max_abs_z < 4.5, res.summary()


@pytest.mark.slow
def test_emcee_crosscheck_catches_a_wrong_conditional():
    state, data = problem()
    kernel = parameter_kernel(MODEL)
    kernel = type(kernel)(*[DoubledShapeNoise() if m.name == "s_x" else m
                            for m in kernel.moves])
    res = emcee_crosscheck(MODEL, kernel, state, data, n_draws=6000, n_emcee_steps=3000,
                           seed=1)
    assert res.max_abs_z > 4.5, res.summary()
    worst = res.names[int(np.argmax(np.abs(res.z_mean)))]
    assert worst.startswith("log s_x")


# the 3-D model (docs/model.md section 10): one stick, two frames, markers spread across the
# stick (a_syv = 4) so that each rotation is well determined, rotations as rotation vectors
MODEL_3D = StickFigure3DModel.paper(a_sx=1000.0, b_sx=1.0, a_syv=4.0)
# and with the learned scales and anchor (docs/model.md section 8): every continuous
# parameter of the 3-D model is compared. The anchor prior is narrow (sd 0.15): with the
# markers spread across the stick, the figure's common translation (anchor, T and y moving
# together) is otherwise held only by y's wide prior, and both samplers then mix slowly
# along it (at sd 0.5, 20000 draws, translation means differ by ~3 batch-means SEs)
MODEL_3D_FREE = StickFigure3DModel.paper(a_sx=1000.0, b_sx=1.0, a_syv=4.0, scale_prior=(20.0, 20.0),
                                   anchor_sd=0.15)


@pytest.mark.slow
def test_3d_parameter_moves_agree_with_emcee():
    model = MODEL_3D_FREE
    state, data = model.sample_prior(4, 2, np.random.default_rng(3), tree=TREE)
    res = emcee_crosscheck(model, parameter_kernel(model), state, data, n_draws=6000,
                           n_emcee_steps=3000, seed=1)
    assert sum(n.startswith("R[") for n in res.names) == 18  # two rotations' entries
    for name in ("log omega", "log nu", "anchor"):
        assert any(n.startswith(name) for n in res.names), res.names
    assert res.max_abs_z < 4.5, res.summary()
    # the posterior sds agree (median over parameters within 10%; emcee mixes slowly in the
    # rotation vectors, so single sds scatter more than in 2-D)
    assert abs(np.median(res.kernel_sd / res.emcee_sd) - 1) < 0.1, res.summary()


def test_3d_vector_round_trip():
    state, data = MODEL_3D.sample_prior(4, 2, np.random.default_rng(3), tree=TREE)
    v = MODEL_3D.to_vector(state)
    st2, logjac = MODEL_3D.from_vector(state, v)
    for f in ("s_x", "s_yh", "s_T", "T", "R", "y"):
        np.testing.assert_allclose(getattr(st2, f), getattr(state, f), atol=1e-12)
    from bnptree.core.rotations import haar_log_density, matrix_to_rotvec

    want = (np.log(state.s_x[1]) + np.log(state.s_yh[1]) + np.log(state.s_yv[1])
            + np.sum(np.log(state.s_T)) + np.sum(haar_log_density(matrix_to_rotvec(
                state.R[1]))))
    assert logjac == pytest.approx(want)
    long = v.copy()
    n_prec = 5 + state.T[1].size  # the precisions and T come first
    long[n_prec: n_prec + 3] *= 4 * np.pi / np.linalg.norm(long[n_prec: n_prec + 3])
    assert MODEL_3D.from_vector(state, long)[1] == -np.inf


def test_crosscheck_vector_round_trip():
    state, data = problem()
    v = MODEL.to_vector(state)
    st2, logjac = MODEL.from_vector(state, v)
    for f in ("s_x", "s_yh", "s_T", "T", "theta", "y"):
        np.testing.assert_allclose(getattr(st2, f), getattr(state, f))
    assert logjac == pytest.approx(np.log(state.s_x[1]) + np.log(state.s_yh[1])
                                   + np.log(state.s_yv[1]) + np.sum(np.log(state.s_T)))
    with pytest.raises(ValueError, match="entries"):
        MODEL.from_vector(state, v[:-1])


def test_batch_means_se_of_iid_draws():
    x = np.random.default_rng(0).normal(size=(20000, 2)) * [1.0, 3.0]
    se = batch_means_se(x)
    np.testing.assert_allclose(se, [1 / np.sqrt(20000), 3 / np.sqrt(20000)], rtol=0.3)
    with pytest.raises(ValueError):
        batch_means_se(np.zeros(10))


def test_3d_vector_round_trip_with_scales_and_anchor():
    state, data = MODEL_3D_FREE.sample_prior(4, 2, np.random.default_rng(3), tree=TREE)
    v = MODEL_3D_FREE.to_vector(state)
    assert v.size == MODEL_3D.to_vector(state).size + 2 + 3  # log omega, log nu, the anchor
    np.testing.assert_allclose(v[-3:], state.T[0, 0])
    moved = v.copy()
    moved[-5:] += [0.1, -0.2, 1.0, 2.0, 3.0]
    st2, logjac = MODEL_3D_FREE.from_vector(state, moved)
    assert st2.omega == pytest.approx(state.omega * np.exp(0.1))
    assert st2.nu == pytest.approx(state.nu * np.exp(-0.2))
    np.testing.assert_allclose(st2.T[0], np.broadcast_to(state.T[0, 0] + [1.0, 2.0, 3.0],
                                                          (2, 3)))
    assert logjac == pytest.approx(MODEL_3D_FREE.from_vector(state, v)[1] + 0.1 - 0.2)
