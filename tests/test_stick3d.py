"""The 3-D stick model (docs/model.md section 10): its likelihood against the dense
Gaussian, every conditional against the log joint, simulation, starts and export."""

import numpy as np
import pytest
from scipy import stats

import bnptree
from bnptree.core.matrix_fisher import matrix_fisher_sample
from bnptree.models.stick3d import StickFigure3DModel
from bnptree.models.stick3d import conditionals as C

MODEL = StickFigure3DModel(kappa_rho=3.0, kappa_nd=2.0)
TREE = (np.array([-1, 0, 1, 1]), np.array([1, 1, 2, 3, 3, 2]))


def draw(seed, mask=None, tree=TREE, model=MODEL):
    return model.sample_prior(6, 4, np.random.default_rng(seed), tree=tree, mask=mask)


def test_marginal_likelihood_is_the_dense_gaussian():
    mask = np.ones((6, 4), dtype=bool)
    mask[0, 1] = mask[3, 0] = mask[5, 2] = False
    state, data = draw(1, mask)
    own = MODEL.log_lik_own(state, data)
    table = MODEL.log_lik_table(state, data)
    for i in range(6):
        k = state.indicators[i]
        obs = data.mask[i]
        A = np.concatenate(state.R[k][obs], axis=0)
        m = np.array([3 / np.sqrt(state.s_yh[k]), 0, 0])
        cov = (A @ np.diag([1 / state.s_yh[k], 1 / state.s_yv[k], 1 / state.s_yv[k]]) @ A.T
               + np.eye(A.shape[0]) / state.s_x[k])
        dense = stats.multivariate_normal(A @ m + state.T[k][obs].ravel(), cov).logpdf(
            data.positions[i][obs].ravel())
        assert own[i] == pytest.approx(dense, rel=1e-10)
        assert table[i, k - 1] == pytest.approx(dense, rel=1e-10)


def test_marginal_likelihood_integrates_y():
    """The y-marginal minus the y-conditional's log density is log p(x, y) - log p(y | x)
    for every y (the identity behind the Woodbury form)."""
    state, data = draw(2)
    from bnptree.models.stick3d.likelihood import y_conditional

    X, M, Fi = MODEL.observations(state, data)
    k = state.indicators
    mean, sd = y_conditional(X, M, Fi, state.s_x[k], state.s_yh[k], state.s_yv[k], state.T[k],
                             state.R[k])
    for y in (state.y, mean + 0.3):
        s = state.replace(y=y)
        cond = np.sum(stats.norm.logpdf(y, mean, sd), axis=1)
        assert np.allclose(MODEL.log_lik_data(s, data) - cond, MODEL.log_lik_own(s, data))


def test_rotation_conditional_matches_the_log_joint():
    """Changing R_kf alone changes the log joint by tr(A^T R) + g(R) (docs/model.md
    section 10), for every site, with frames at both ends and nodes with children."""
    state, data = draw(3)
    A = C.rotation_prior_terms(MODEL, state.R, state.parents) + C.rotation_data_terms(
        MODEL, state, data)
    rng = np.random.default_rng(4)
    base = MODEL.log_joint(state, data)
    for k in range(1, state.parents.size):
        for f in range(state.T.shape[1]):
            R = np.array(state.R)
            R[k, f] = matrix_fisher_sample(np.zeros((3, 3)), rng)
            new = state.replace(R=R)

            def cond(rot, s, k=k, f=f):
                g = C.rotation_correction(MODEL, s.R, s.parents, [k], [f])[0, 0]
                return np.sum(A[k, f] * rot) + g

            want = cond(R[k, f], new) - cond(state.R[k, f], state)
            assert MODEL.log_joint(new, data) - base == pytest.approx(want, abs=1e-9)


def test_translation_conditional_matches_the_log_joint():
    state, data = draw(5)
    nodes = np.array([1])
    mean, prec = C.T_conditional(MODEL, state, data, nodes)
    rng = np.random.default_rng(6)
    T = np.array(state.T)
    T[1] += rng.normal(size=T[1].shape)
    new = state.replace(T=T)

    def gauss(t):
        return -0.5 * np.sum(prec[0][:, None] * (t - mean[0]) ** 2)

    assert MODEL.log_joint(new, data) - MODEL.log_joint(state, data) == pytest.approx(
        gauss(T[1]) - gauss(state.T[1]), abs=1e-9)


@pytest.mark.parametrize("field, conditional", [("s_x", C.s_x_conditional),
                                                ("s_yv", C.s_yv_conditional),
                                                ("s_T", C.s_T_conditional)])
def test_gamma_conditionals_match_the_log_joint(field, conditional):
    state, data = draw(7)
    shape, rate = conditional(MODEL, state, data)
    for k in range(0 if field == "s_T" else 1, state.parents.size):
        v = np.array(getattr(state, field))
        v[k] *= 1.7
        new = state.replace(**{field: v})
        want = stats.gamma.logpdf(v[k], shape[k], scale=1 / rate[k]) - stats.gamma.logpdf(
            getattr(state, field)[k], shape[k], scale=1 / rate[k])
        assert MODEL.log_joint(new, data) - MODEL.log_joint(state, data) == pytest.approx(
            want, abs=1e-9)


def test_length_conditional_matches_the_log_joint():
    state, data = draw(8)
    for k in range(1, state.parents.size):
        logf = C.s_yh_log_conditional(MODEL, state, data, k)
        u0 = np.log(state.s_yh[k])
        s = np.array(state.s_yh)
        s[k] = np.exp(u0 + 0.4)
        new = state.replace(s_yh=s)
        # the slice coordinate is u = log s_yh: its density has the Jacobian e^u
        want = logf(u0 + 0.4) - logf(u0) - 0.4
        assert MODEL.log_joint(new, data) - MODEL.log_joint(state, data) == pytest.approx(
            want, abs=1e-9)


def test_base_distribution_draws_rotations_and_joints():
    state, data = draw(9, tree=None)
    assert data.n_dims == 3 and state.R.shape == (state.parents.size, 4, 3, 3)
    assert np.allclose(np.einsum("kfab,kfac->kfbc", state.R, state.R), np.eye(3))
    assert np.allclose(state.R[0], np.eye(3)) and np.allclose(state.T[0], 0)
    assert np.isfinite(MODEL.log_joint(state, data))
    with pytest.raises(ValueError, match="3-D marker data"):
        MODEL.log_lik_own(state, bnptree.MarkerData(np.zeros((6, 4, 2))))
    with pytest.raises(ValueError, match="2-D only"):
        StickFigure3DModel(scale_prior=(1.0, 1.0))


def test_single_stick_start_fits_a_rigid_body():
    """Markers on one rigid body turning in 3-D: the start's rotations recover the motion
    and its residuals are at the noise level."""
    rng = np.random.default_rng(10)
    body = rng.normal(size=(8, 3)) * [1.0, 0.2, 0.1]
    Rs = matrix_fisher_sample(np.eye(3) * 4, rng, size=5)
    x = np.einsum("fab,ib->ifa", Rs, body) + rng.normal(size=(1, 5, 3)) + 1e-4 * rng.normal(
        size=(8, 5, 3))
    data = bnptree.MarkerData(x)
    s = MODEL.init_state(data, rng)
    fitted = np.einsum("fab,ib->ifa", s.R[1], s.y) + s.T[1]
    assert np.abs(fitted - x).max() < 1e-3
    assert s.indicators.tolist() == [1] * 8 and np.isfinite(MODEL.log_joint(s, data))
    assert np.all(s.y[:, 0] >= 0)


def test_sampling_and_export_in_3d(tmp_path):
    state, data = draw(11, tree=None)
    trace = bnptree.sample(MODEL, data, draws=3, tune=2, chains=1, seed=1, progress=False)
    assert trace.n_draws == 3 and "rotations-3d" in trace.move_counts()
    path = bnptree.export_bvh(trace, tmp_path / "fit3d.bvh")
    bvh = bnptree.data.read_bvh(path)
    best = trace.map_state()
    sk = MODEL.skeleton(best, trace.data)
    pos, rot = bvh.transforms()
    names = list(bvh.names)
    idx = [names.index(n) for n in sk.names]
    assert np.allclose(pos[:, idx], sk.positions, atol=1e-6)
    assert np.allclose(rot[:, idx], sk.rotations, atol=1e-6)
