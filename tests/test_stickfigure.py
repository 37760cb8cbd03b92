"""The stick-figure model: likelihood, prior simulation, log joint, inputs."""

import dataclasses
import re

import numpy as np
import pytest
from scipy import integrate, stats

from bnptree import (
    MarkerData,
    StickFigure3DModel,
    StickFigureModel,
    StickHyperparameters,
    StickState,
)
from bnptree.engine.nodes import add_nodes, node_params, remove_node
from bnptree.engine.protocols import TreeModel as Model
from bnptree.models.stick2d import rotate, stick_lengths
from bnptree.models.stick2d.hyper import PAPER_HYPERPARAMETERS, VAGUE_ANCHOR_SD, VAGUE_SCALE_PRIOR


def dense_log_lik(x, mask, s_x, s_yh, s_yv, T, theta):
    """log N(x_obs | R L/2 + T, R D R^T + I/s_x) as a dense 2F_i x 2F_i Gaussian (eq. 13)."""
    obs = np.flatnonzero(mask)
    l = 6 / np.sqrt(s_yh)
    R = np.stack([np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]]) for t in theta[obs]])
    Rs = R.reshape(-1, 2)  # stacked (2F_i, 2)
    mean = Rs @ np.array([l / 2, 0]) + T[obs].ravel()
    cov = Rs @ np.diag([1 / s_yh, 1 / s_yv]) @ Rs.T + np.eye(2 * obs.size) / s_x
    return stats.multivariate_normal(mean, cov).logpdf(x[obs].ravel())


@pytest.mark.parametrize("missing", [False, True])
def test_woodbury_likelihood_equals_dense_gaussian(missing):
    rng = np.random.default_rng(4)
    model = StickFigureModel.paper()
    state, data = model.sample_prior(7, 6, rng)
    if missing:
        mask = rng.random((7, 6)) > 0.4
        mask[:, 0] = True
        data = data.with_mask(mask)
    # extra parameter sets: auxiliaries drawn under each node, with small s_x (wide)
    aux = model.sample_base(state, np.arange(state.parents.size), rng)
    params = {f: np.concatenate([getattr(state, f)[1:], aux[f]]) for f in model.node_fields}
    table = model.log_lik_table(state, data, params)
    assert table.shape == (7, params["s_x"].size)
    for i in range(7):
        for b in range(params["s_x"].size):
            dense = dense_log_lik(data.filled[i], data.mask[i], params["s_x"][b],
                                  params["s_yh"][b], params["s_yv"][b], params["T"][b],
                                  params["theta"][b])
            assert table[i, b] == pytest.approx(dense, abs=1e-9, rel=0)


def test_woodbury_is_the_y_integral_of_the_joint():
    # log p(x | phi) = log p(y, x | phi) - log p(y | x, phi) for any y
    from bnptree.models.stick2d.likelihood import y_conditional

    rng = np.random.default_rng(8)
    model = StickFigureModel.paper()
    state, data = model.sample_prior(5, 4, rng)
    X, M, Fi = model.observations(state, data)
    k = state.indicators
    lik = model.log_lik_data(state, data)
    mean, sd = y_conditional(X, M, Fi, state.s_x[k], state.s_yh[k], state.s_yv[k],
                             state.T[k], state.theta[k])
    lcond = np.sum(stats.norm.logpdf(state.y, mean, sd), axis=1)
    table = model.log_lik_table(state, data)
    np.testing.assert_allclose(lik - lcond, table[np.arange(5), k - 1], atol=1e-9)


def test_state_contract_and_prior_simulation():
    rng = np.random.default_rng(1)
    model = StickFigureModel.paper()
    assert isinstance(model, Model)
    state, data = model.sample_prior(20, 5, rng)
    K = state.n_nodes
    assert state.parents[0] == -1 and state.parents.shape == (K + 1,)
    assert state.indicators.shape == (20,) and state.indicators.min() >= 1
    for f in ("s_x", "s_yh", "s_yv", "s_T"):
        assert getattr(state, f).shape == (K + 1,)
    assert state.T.shape == (K + 1, 5, 2) and state.theta.shape == (K + 1, 5)
    assert state.y.shape == (20, 2)
    assert np.all(state.T[0] == 0) and np.all(state.theta[0] == 0)
    assert np.isfinite(state.s_T[0])
    assert isinstance(data, MarkerData) and data.positions.shape == (20, 5, 2)
    np.testing.assert_allclose(state.lengths[1:], 6 / np.sqrt(state.s_yh[1:]))
    assert np.isfinite(model.log_joint(state, data))
    new = state.replace(growth=3.0)  # one field replaced, the others shared
    assert new.growth == 3.0 and state.growth != 3.0 and new.T is state.T
    with pytest.raises(TypeError, match="no field"):
        state.replace(grwoth=3.0)


def test_prior_moments_of_the_base_distribution():
    # the first-frame joint of a root child has mean 0 and variance 1/s_0T (eq. 3); sticks are
    # about 0.6 long with the paper's hyperparameters (docs/model.md section 8)
    rng = np.random.default_rng(2)
    model = StickFigureModel.paper()
    tree = (np.array([-1, 0, 1]), np.array([1, 1, 2, 2]))
    T1, ratio, lengths, cos_rel = [], [], [], []
    for _ in range(3000):
        st, _ = model.sample_prior(4, 3, rng, tree=tree)
        T1.append(st.T[1, 0, 0])
        ratio.append(st.T[1, 0, 0] * np.sqrt(st.s_T[0]))
        lengths.append(st.lengths[1])
        end = st.T[1] + stick_lengths(st.s_yh)[1] * np.stack(
            [np.cos(st.theta[1]), np.sin(st.theta[1])], -1)
        cos_rel.append(((st.T[2] - end) * np.sqrt(st.s_T[1]))[0, 0])
    assert abs(np.mean(T1)) < 4 * np.std(T1) / np.sqrt(3000)
    assert np.var(ratio) == pytest.approx(1.0, rel=0.1)
    assert np.var(cos_rel) == pytest.approx(1.0, rel=0.1)
    assert np.mean(lengths) == pytest.approx(0.6, rel=0.02)


def test_log_joint_changes_with_every_part_of_the_state():
    rng = np.random.default_rng(3)
    model = StickFigureModel.paper()
    state, data = model.sample_prior(6, 3, rng)
    base = model.log_joint(state, data)
    for field in ("s_x", "s_yh", "s_yv", "s_T", "T", "theta", "y"):
        arr = np.array(getattr(state, field), dtype=float)
        idx = (1,) if field != "y" else (0,)
        arr[idx] = arr[idx] * 1.1 + 0.05
        assert model.log_joint(state.replace(**{field: arr}), data) != pytest.approx(base)
    assert model.log_joint(state.replace(growth=2.0), data) != pytest.approx(base)


def test_log_joint_term_by_term():
    # a one-stick tree: check log_joint against scipy densities written out independently
    rng = np.random.default_rng(5)
    h = StickHyperparameters.paper(kappa_rho=2.0, kappa_nd=0.5)
    model = StickFigureModel(h)
    tree = (np.array([-1, 0]), np.array([1, 1]))
    st, data = model.sample_prior(2, 3, rng, tree=tree)
    gam = lambda v, a, b: stats.gamma.logpdf(v, a, scale=1 / b)  # noqa: E731
    # tree prior of one node holding two data, lambda = 1: Gamma(1)/Gamma(3) * 2!/2 = 1/2
    lp = np.log(0.5)
    lp += gam(st.s_T[0], h.a_0T, h.b_0T)
    lp += gam(st.s_x[1], h.a_sx, h.b_sx) + gam(st.s_yh[1], h.a_syh, h.b_syh)
    lp += gam(st.s_yv[1], h.a_syv, h.b_syv) + gam(st.s_T[1], h.a_sT, h.b_sT)
    lp += np.sum(stats.norm.logpdf(st.T[1], 0, 1 / np.sqrt(st.s_T[0])))
    th = st.theta[1]
    lp += stats.vonmises.logpdf(th[0], h.kappa_rho, loc=0)
    for f in (1, 2):
        # normalised product of vM(theta_{f-1}, kappa_nd) and vM(0, kappa_rho)
        grid = np.linspace(-np.pi, np.pi, 20001)
        un = lambda t: h.kappa_nd * np.cos(t - th[f - 1]) + h.kappa_rho * np.cos(t)  # noqa: B023,E731
        Z = integrate.trapezoid(np.exp(un(grid)), grid)
        lp += un(th[f]) - np.log(Z)
    l = 6 / np.sqrt(st.s_yh[1])
    lp += np.sum(stats.norm.logpdf(st.y[:, 0], l / 2, 1 / np.sqrt(st.s_yh[1])))
    lp += np.sum(stats.norm.logpdf(st.y[:, 1], 0, 1 / np.sqrt(st.s_yv[1])))
    mean = rotate(th[None, :], st.y[:, None, :]) + st.T[1][None]
    lp += np.sum(stats.norm.logpdf(data.positions, mean, 1 / np.sqrt(st.s_x[1])))
    assert model.log_joint(st, data) == pytest.approx(lp, abs=1e-6)


def test_node_helpers_add_and_remove():
    rng = np.random.default_rng(6)
    model = StickFigureModel.paper()
    state, data = model.sample_prior(8, 3, rng)
    K = state.n_nodes
    new = model.sample_base(state, [0, K], rng)
    s2 = add_nodes(model, state, [0, K], new)
    assert s2.n_nodes == K + 2 and s2.parents[-1] == K
    np.testing.assert_array_equal(node_params(model, s2, [K + 1])["T"][0], new["T"][0])
    s3 = remove_node(model, s2, K + 1)
    assert s3.n_nodes == K + 1
    np.testing.assert_array_equal(s3.T[K + 1], new["T"][1])
    assert np.isfinite(model.log_base(s3)).all()


@pytest.mark.parametrize("field, value, message", [
    ("a_sx", 0.0, "a_sx"), ("b_sT", -1.0, "b_sT"), ("kappa_rho", -0.1, "kappa_rho"),
    ("kappa_nd", float("nan"), "kappa_nd"), ("growth", 0.0, "growth"),
    ("growth_prior", (1.0, -2.0), "growth_prior"), ("a_0T", float("inf"), "a_0T"),
    ("anchor_sd", 0.0, "anchor_sd"), ("scale_prior", (1.0, 0.0), "scale_prior"),
])
def test_bad_hyperparameters_raise(field, value, message):
    with pytest.raises(ValueError, match=message):
        StickHyperparameters(**{field: value})


def test_hyperparameter_defaults_are_the_papers_but_the_length_with_learned_scales():
    h = StickHyperparameters()
    assert (h.a_sx, h.b_sx, h.a_syh, h.b_syh, h.a_syv, h.b_syv, h.a_sT, h.b_sT) == (
        10, 1, 20, 0.2, 400, 1, 100, 1)
    assert h.a_syh / h.b_syh == PAPER_HYPERPARAMETERS["a_syh"] / PAPER_HYPERPARAMETERS["b_syh"]
    assert (h.a_0T, h.b_0T, h.kappa_rho, h.kappa_nd, h.growth) == (100, 1, 1, 1, 1)
    assert h.growth_prior is None
    assert h.learns_scale and h.learns_anchor
    assert (h.scale_prior, h.anchor_sd) == (VAGUE_SCALE_PRIOR, VAGUE_ANCHOR_SD)
    assert StickFigureModel().hyper == h == StickFigureModel.unit_free().hyper
    paper = StickHyperparameters.paper()
    assert not paper.learns_scale and not paper.learns_anchor
    assert dataclasses.replace(h, scale_prior=None, anchor_sd=None, a_syh=100.0,
                               b_syh=1.0) == paper
    assert all(getattr(paper, k) == v for k, v in PAPER_HYPERPARAMETERS.items())
    assert StickFigureModel.paper().hyper == paper
    assert StickFigureModel.paper(a_sx=3.0).hyper.a_sx == 3.0
    with pytest.raises(ValueError, match="missing"):
        StickFigureModel.paper(missing="drop")


def test_state_type_is_exported():
    assert StickState.__dataclass_fields__.keys() >= {
        "parents", "indicators", "s_x", "s_yh", "s_yv", "s_T", "T", "theta", "y", "growth"}


def test_paired_likelihood_matches_the_table():
    rng = np.random.default_rng(9)
    model = StickFigureModel.paper()
    state, data = model.sample_prior(6, 4, rng)
    data = data.with_mask(np.arange(4)[None, :] != (np.arange(6)[:, None] % 4))
    aux = model.sample_base(state, np.repeat(np.arange(state.parents.size), 2), rng)
    table = model.log_lik_table(state, data, aux)
    paired = {f: np.broadcast_to(v, (6,) + v.shape) for f, v in aux.items()}
    np.testing.assert_allclose(model.log_lik_table(state, data, paired, paired=True), table,
                               rtol=1e-12, atol=1e-9)
    own = model.log_lik_own(state, data)
    full = model.log_lik_table(state, data)
    np.testing.assert_allclose(own, full[np.arange(6), state.indicators - 1], atol=1e-9)


@pytest.mark.parametrize("backend_name", ["numba", "numpy"])
@pytest.mark.parametrize("model", [StickFigureModel.paper(), StickFigure3DModel.paper()],
                         ids=["2d", "3d"])
def test_noise_precisions_beyond_double_precision_say_so(model, backend_name):
    # s_x 1e20 times s_T: the translations' conditional cannot be factorised in doubles;
    # the scan says why instead of passing LAPACK's bare message on
    from bnptree.core import backend

    state, data = model.sample_prior(5, 2, np.random.default_rng(0))
    nodes = np.arange(1, state.parents.size)
    with backend.use(backend_name):
        model.param_scan(state, data, nodes, None, np.random.default_rng(1))  # fine as drawn
        big = 1e20 * state.s_T.max()
        huge = state.replace(s_x=np.where(np.isnan(state.s_x), np.nan, big))
        message = re.escape(f"s_x (up to {big:.3g} here) exceed")
        with pytest.raises(FloatingPointError, match=message):
            model.param_scan(huge, data, nodes, None, np.random.default_rng(1))
        if backend_name == "numba":  # the split-merge and sub-tree moves' fused scans too
            free = np.arange(data.n_markers)
            with pytest.raises(FloatingPointError, match="proper scale_prior"):
                model.fused_restricted_scan(huge, data, nodes, free, nodes,
                                            np.random.default_rng(1))
