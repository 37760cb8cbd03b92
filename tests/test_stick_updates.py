"""Each full conditional agrees with the log joint: log p(v1|.) - log p(v2|.) equals
log_joint(v1) - log_joint(v2) for every block (docs/model.md section 4), exactly."""

import numpy as np
import pytest
from scipy import stats

from bnptree import StickFigureModel
from bnptree.core.distributions import gamma_logpdf
from bnptree.models.stick2d import conditionals as C
from bnptree.models.stick2d import scan as S
from bnptree.models.stick2d.likelihood import y_conditional


@pytest.fixture(params=[0, 1, 2])
def setup(request):
    rng = np.random.default_rng(request.param)
    model = StickFigureModel.paper(kappa_rho=1.5, kappa_nd=0.7)
    tree = (np.array([-1, 0, 1, 1, 0, 3]), np.array([1, 1, 2, 3, 3, 4, 5, 5]))
    state, data = model.sample_prior(8, 4, rng, tree=tree)
    if request.param == 2:
        mask = rng.random((8, 4)) > 0.3
        mask[:, 0] = True
        data = data.with_mask(mask)
    return model, state, data, rng


def check(model, state, data, field, index, values, cond_logpdf):
    lj, lc = [], []
    for v in values:
        arr = np.array(getattr(state, field), dtype=float)
        arr[index] = v
        st = state.replace(**{field: arr})
        lj.append(model.log_joint(st, data))
        lc.append(cond_logpdf(v))
    d = np.array(lj) - np.array(lc)
    assert np.ptp(d) < 1e-8, d


def test_gamma_conditionals(setup):
    model, state, data, rng = setup
    for field, cond, nodes in [("s_x", C.s_x_conditional, range(1, 6)),
                               ("s_yv", C.s_yv_conditional, range(1, 6)),
                               ("s_T", C.s_T_conditional, range(0, 6))]:
        shape, rate = cond(model, state, data)
        for k in nodes:
            check(model, state, data, field, k, [50.0, 120.0, 400.0],
                  lambda v: gamma_logpdf(v, shape[k], rate[k]))  # noqa: B023


def test_translation_conditional(setup):
    model, state, data, rng = setup
    for nodes in ([1, 4], [2, 3, 5]):
        mean, prec = C.T_conditional(model, state, data, nodes)
        for j, k in enumerate(nodes):
            for f in range(4):
                vals = [state.T[k, f] + rng.normal(size=2) * 0.3 for _ in range(3)]
                check(model, state, data, "T", (k, f), vals,
                      lambda v: np.sum(stats.norm.logpdf(  # noqa: B023
                          v, mean[j, f], 1 / np.sqrt(prec[j, f]))))  # noqa: B023


def test_local_position_conditional(setup):
    model, state, data, rng = setup
    X, M, Fi = model.observations(state, data)
    k = state.indicators
    mean, sd = y_conditional(X, M, Fi, state.s_x[k], state.s_yh[k], state.s_yv[k],
                             state.T[k], state.theta[k])
    for i in range(8):
        vals = [state.y[i] + rng.normal(size=2) * 0.1 for _ in range(3)]
        check(model, state, data, "y", i, vals,
              lambda v: np.sum(stats.norm.logpdf(v, mean[i], sd[i])))  # noqa: B023


def test_rotation_conditional_is_eq19_times_the_correction(setup):
    model, state, data, rng = setup
    a0, b0 = C.theta_proposal_terms(model, state, data)
    a1, b1 = C.theta_prior_terms(model, state.theta, state.parents)
    a, b = a0 + a1, b0 + b1
    for k in range(1, 6):
        for f in range(4):
            def cond(v, k=k, f=f):
                th = np.array(state.theta)
                th[k, f] = v
                return a[k, f] * np.cos(v) + b[k, f] * np.sin(v) + C.theta_correction(
                    model, th, state.parents)[k, f]
            check(model, state, data, "theta", (k, f), rng.uniform(-np.pi, np.pi, 3), cond)


def test_rotation_conditional_without_correction_disagrees(setup):
    # the paper's eq. (19) alone is not the full conditional (its I0 terms are missing)
    model, state, data, rng = setup
    a0, b0 = C.theta_proposal_terms(model, state, data)
    a1, b1 = C.theta_prior_terms(model, state.theta, state.parents)
    k, f = 1, 1  # node 1 has children and a next frame
    vals = np.array([-2.0, 0.5, 2.5])
    lj = []
    for v in vals:
        th = np.array(state.theta)
        th[k, f] = v
        lj.append(model.log_joint(state.replace(theta=th), data))
    d = np.array(lj) - ((a0 + a1)[k, f] * np.cos(vals) + (b0 + b1)[k, f] * np.sin(vals))
    assert np.ptp(d) > 1e-3


def test_length_precision_conditional(setup):
    model, state, data, rng = setup
    for k in range(1, 6):
        logf = C.s_yh_log_conditional(model, state, data, k)
        us = np.log([60.0, 100.0, 150.0])
        lj = []
        for u in us:
            s = np.array(state.s_yh)
            s[k] = np.exp(u)
            lj.append(model.log_joint(state.replace(s_yh=s), data) + u)  # Jacobian ds = s du
        d = np.array(lj) - np.array([logf(u) for u in us])
        assert np.ptp(d) < 1e-8, d


def test_updates_do_not_modify_their_input(setup):
    model, state, data, rng = setup
    before = state.copy()
    for block in model.blocks().values():
        if block.kind == "slice":
            continue
        block.update(state, data, rng)
    for f, v in before.arrays().items():
        np.testing.assert_array_equal(getattr(state, f), v, err_msg=f)


def test_y_marginal_translation_conditional(setup):
    # log_joint_marginal(T_k = v) + 1/2 (v - mean)' Lam (v - mean) is constant in v
    model, state, data, rng = setup
    for k in range(1, 6):
        mean, Lam = S.T_marginal_conditional(model, state, data, k)
        vals = []
        for _ in range(3):
            v = state.T[k] + rng.normal(size=state.T[k].shape) * 0.1
            T = np.array(state.T)
            T[k] = v
            dv = (v - mean).ravel()
            vals.append(model.log_joint_marginal(state.replace(T=T), data) + 0.5 * dv @ Lam @ dv)
        assert np.ptp(vals) < 1e-8, vals


def test_T_draw_and_density_from_the_canonical_form(setup):
    # the split-merge scan draws T_k from (h, Lam) with one Cholesky factorisation; its
    # density is the multivariate normal with mean Lam^-1 h and covariance Lam^-1
    model, state, data, rng = setup
    for k in range(1, 6):
        h, Lam = S.T_marginal_canonical(model, state, data, k)
        mean, Lam2 = S.T_marginal_conditional(model, state, data, k)
        np.testing.assert_allclose(Lam @ mean.ravel(), h, rtol=1e-9, atol=1e-9)
        v, lq = S.mvn_draw_logpdf(h, Lam, rng)
        ref = stats.multivariate_normal(mean.ravel(), np.linalg.inv(Lam)).logpdf(v.ravel())
        assert lq == pytest.approx(ref, abs=1e-7)
        _, lq2 = S.mvn_draw_logpdf(h, Lam, rng, value=v)
        assert lq2 == pytest.approx(lq, abs=1e-9)
    draws = np.array([S.mvn_draw_logpdf(h, Lam, rng)[0].ravel() for _ in range(4000)])
    z = (draws.mean(axis=0) - mean.ravel()) / np.sqrt(np.diag(np.linalg.inv(Lam)) / 4000)
    assert np.abs(z).max() < 4.5


def test_low_rank_T_draw_matches_the_dense_form(setup):
    # with fewer groups of markers (sharing a mask row) than frames the scan draws T_k
    # through the Woodbury identity: the same density as the dense form, and draws with its
    # mean and covariance
    model, state, data, rng = setup
    for k in range(1, 6):
        h, D, W = S.T_marginal_factors(model, state, data, k)
        assert W.shape[1] < W.shape[0]
        if not data.has_missing:  # one group of markers: W has a column per coordinate
            assert W.shape[1] == 2
        Lam = np.diag(D) - W @ W.T
        v, lq = S.mvn_draw_logpdf_lowrank(h, D, W, rng)
        assert lq == pytest.approx(S.mvn_draw_logpdf(h, Lam, rng, value=v)[1], abs=1e-8)
        assert S.mvn_draw_logpdf_lowrank(h, D, W, rng, value=v)[1] == pytest.approx(lq)
    # loose local positions couple the frames strongly: the low-rank part matters
    loose = state.replace(s_yh=np.full(state.s_yh.size, 0.05),
                          s_yv=np.full(state.s_yv.size, 0.05))
    h, D, W = S.T_marginal_factors(model, loose, data, 5)
    Lam = np.diag(D) - W @ W.T
    mean, cov = np.linalg.solve(Lam, h), np.linalg.inv(Lam)
    var = np.einsum("ij,jk,ki->i", W.T, cov, W)  # along the data's directions (W's columns)
    n = 6000

    def z_scores(draws):
        z = (draws.mean(axis=0) - mean) / np.sqrt(np.diag(cov) / n)
        proj = (draws - mean) @ W
        zv = (np.mean(proj**2, axis=0) - var) / (var * np.sqrt(2.0 / n))
        return np.abs(z).max(), np.abs(zv).max()

    draws = np.array([S.mvn_draw_logpdf_lowrank(h, D, W, rng)[0].ravel() for _ in range(n)])
    assert max(z_scores(draws)) < 4.5
    # a planted mutant that leaves the low-rank term out of the draw fails
    mutant = mean + rng.standard_normal((n, D.size)) / np.sqrt(D)
    assert z_scores(mutant)[1] > 6


def test_param_scan_density_matches_its_draws(setup):
    # the density the scan reports for its own draw equals the density evaluated in target
    # mode at that draw (the split-merge reverse evaluation); the input state is unchanged
    model, state, data, rng = setup
    launch = model.fit_nodes(state, data, [2])
    before = launch.copy()
    drawn, lq = model.param_scan(launch, data, [2], np.array([], dtype=int), rng)
    for f, v in before.arrays().items():
        np.testing.assert_array_equal(getattr(launch, f), v, err_msg=f)
    _, lq_target = model.param_scan(launch, data, [2], np.array([], dtype=int), rng,
                                    target=drawn)
    assert lq == pytest.approx(lq_target, abs=1e-9)
    assert np.isfinite(lq)


def test_theta_with_T_integrated_out_is_von_mises():
    # docs/model.md section 6 proposal: given y, integrating T_kf out of every factor that holds
    # it leaves a cos(theta) + b sin(theta) + const; checked against 2-D quadrature over T
    from scipy.special import logsumexp

    from bnptree.data import articulated_arm
    from bnptree.models.stick2d import rotate, stick_lengths
    from bnptree.models.stick2d.scan import theta_T_marginal_terms

    data, truth = articulated_arm(seed=0)
    model = StickFigureModel.paper()
    state = truth.replace(s_x=np.full(5, 150.0), s_T=np.full(5, 60.0))
    k, f = 2, 12  # a middle stick: a parent above and a child below
    a, b = theta_T_marginal_terms(model, state, data, k)
    L = stick_lengths(state.s_yh)
    members = np.flatnonzero(state.indicators == k)
    end_parent = rotate(state.theta[1, f], np.array([L[1], 0.0])) + state.T[1, f]
    child_T = state.T[3, f]

    def log_integral(theta):
        centre = state.T[k, f]
        g = np.linspace(-0.25, 0.25, 241)
        TX, TY = np.meshgrid(centre[0] + g, centre[1] + g)
        T = np.stack([TX, TY], -1)
        lp = -0.5 * state.s_T[1] * np.sum((T - end_parent) ** 2, -1)
        for i in members:
            pred = rotate(theta, state.y[i]) + T
            lp = lp - 0.5 * state.s_x[k] * np.sum((data.positions[i, f] - pred) ** 2, -1)
        tip = rotate(theta, np.array([L[k], 0.0])) + T
        lp = lp - 0.5 * state.s_T[k] * np.sum((child_T - tip) ** 2, -1)
        return logsumexp(lp) + 2 * np.log(g[1] - g[0])

    thetas = state.theta[k, f] + np.array([-0.15, -0.05, 0.0, 0.05, 0.15])
    got = np.array([log_integral(t) for t in thetas])
    want = a[f] * np.cos(thetas) + b[f] * np.sin(thetas)
    np.testing.assert_allclose(got - got[2], want - want[2], atol=1e-6)


def test_node_local_theta_prior_terms_equal_the_full_table(setup):
    # the parameter scan's node-local twin of theta_prior_terms must give the same row
    model, state, data, rng = setup
    a, b = C.theta_prior_terms(model, state.theta, state.parents)
    for k in range(1, state.parents.size):
        kids = np.flatnonzero(state.parents == k)
        ak, bk = S.theta_prior_terms_node(model, state.theta, state.parents, k, kids)
        np.testing.assert_allclose(ak, a[k], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(bk, b[k], rtol=1e-12, atol=1e-12)


def test_s_yh_laplace_sits_at_the_mode_of_the_length_conditional(setup):
    # the split-merge scan's length proposal: its centre is where d/du of
    # s_yh_log_conditional vanishes and its sd is 1/sqrt(-d2/du2), from any start
    model, state, data, rng = setup
    for k in range(1, 6):
        logf = C.s_yh_log_conditional(model, state, data, k)
        y1 = state.y[state.indicators == k, 0]
        terms = C.s_yh_terms(state, k, y1.sum(), np.dot(y1, y1))
        mode, sd = C.s_yh_laplace(model, state, terms, np.log(state.s_yh[k]))
        e = 1e-4
        grad = (logf(mode + e) - logf(mode - e)) / (2 * e)
        curv = (logf(mode + e) - 2 * logf(mode) + logf(mode - e)) / e**2
        assert abs(grad) < 1e-3 * abs(curv) ** 0.5, (k, grad, curv)
        assert sd == pytest.approx(1 / np.sqrt(-curv), rel=1e-3)
        for u0 in (mode - 2.0, mode + 2.0):
            assert C.s_yh_laplace(model, state, terms, u0)[0] == pytest.approx(mode, abs=1e-6)


def test_align_rotations_undoes_a_common_turn():
    # turning a stick's angles by +d and its markers' local positions by -d leaves the data
    # term unchanged; the launch refinement finds most of the turn back from the priors
    # (the angles it sets are per-frame von Mises means with T integrated out, which
    # scatter about the truth by ~0.07 here)
    from bnptree.data import articulated_arm
    from bnptree.models.stick2d import rotate
    from bnptree.models.stick2d.fits import align_rotations

    model = StickFigureModel.paper()
    data, truth = articulated_arm(seed=0)
    k = 2
    members = truth.indicators == k
    others = np.arange(truth.parents.size) != k
    for d in (0.25, -0.25):
        theta, y = np.array(truth.theta), np.array(truth.y)
        theta[k] += d
        c, s = np.cos(d), np.sin(d)
        y[members] = y[members] @ np.array([[c, -s], [s, c]])  # rows turned by -d
        turned = truth.replace(theta=theta, y=y)
        np.testing.assert_allclose(rotate(turned.theta[k], turned.y[members][:, None, :]),
                                   rotate(truth.theta[k], truth.y[members][:, None, :]),
                                   atol=1e-12)
        before = turned.copy()
        out = align_rotations(model, turned, data, [k])
        for f, v in before.arrays().items():
            np.testing.assert_array_equal(getattr(turned, f), v, err_msg=f)
        back = np.angle(np.exp(1j * (out.theta[k] - truth.theta[k])))
        assert abs(back.mean()) < 0.08, (d, back.mean())
        np.testing.assert_array_equal(out.theta[others], truth.theta[others])
        again = align_rotations(model, turned, data, [k])
        np.testing.assert_array_equal(again.theta, out.theta)
