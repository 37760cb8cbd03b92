"""The 3-D stick model (docs/model.md section 10): its likelihood against the dense
Gaussian, every conditional against the log joint, simulation, starts and export."""

import numpy as np
import pytest
from scipy import stats

import bnptree
from bnptree.core.matrix_fisher import matrix_fisher_sample
from bnptree.models.stick3d import StickFigure3DModel
from bnptree.models.stick3d import conditionals as C

MODEL = StickFigure3DModel.paper(kappa_rho=3.0, kappa_nd=2.0)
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


def test_rotation_with_the_joint_integrated_out():
    """With T_kf integrated out (its Gaussian conditional's mean and normaliser), changing
    R_kf changes the log joint by tr((A_T + A_prior)^T R) + g(R), A_T from
    rotation_T_marginal_terms: the split-merge scan's rotation proposal."""
    state, data = draw(12)
    rng = np.random.default_rng(13)
    for k in range(1, state.parents.size):
        A_T = C.rotation_T_marginal_terms(MODEL, state, data, k)
        for f in (0, 2, 3):
            def integrated(R_kf, k=k, f=f, A_T=A_T):
                R = np.array(state.R)
                R[k, f] = R_kf
                s = state.replace(R=R)
                mean, prec = C.T_conditional(MODEL, s, data, [k])
                T = np.array(s.T)
                T[k, f] = mean[0, f]
                s = s.replace(T=T)
                A = C.rotation_prior_terms(MODEL, s.R, s.parents)[k, f]
                g = C.rotation_correction(MODEL, s.R, s.parents, [k], [f])[0, 0]
                return (MODEL.log_joint(s, data) + 1.5 * np.log(2 * np.pi / prec[0, f]),
                        np.sum((A_T[f] + A) * R_kf) + g)
            R0, R1 = matrix_fisher_sample(np.zeros((3, 3)), rng, size=2)
            (j0, c0), (j1, c1) = integrated(R0), integrated(R1)
            assert j1 - j0 == pytest.approx(c1 - c0, abs=1e-8)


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


FREE = StickFigure3DModel.paper(kappa_rho=3.0, kappa_nd=2.0, scale_prior=(3.0, 2.0), anchor_sd=2.0)


def test_scale_and_anchor_conditionals_match_the_log_joint():
    """The Gamma conditionals of omega and nu and the Gaussian conditional of the anchor
    (docs/model.md section 8) in 3-D: moving each alone changes the log joint by the
    difference of its conditional log density."""
    from bnptree.models.stick2d.conditionals import anchor_conditional, scales_conditional

    state, data = draw(12, model=FREE)
    assert state.T[0].shape == (4, 3) and np.allclose(state.T[0], state.T[0, 0])
    a_w, b_w, a_n, b_n = scales_conditional(FREE, state)
    for field, (a, b) in (("omega", (a_w, b_w)), ("nu", (a_n, b_n))):
        v0 = getattr(state, field)
        new = state.replace(**{field: 1.7 * v0})
        want = (stats.gamma.logpdf(1.7 * v0, a, scale=1 / b)
                - stats.gamma.logpdf(v0, a, scale=1 / b))
        assert FREE.log_joint(new, data) - FREE.log_joint(state, data) == pytest.approx(
            want, abs=1e-8)
    mean, prec = anchor_conditional(FREE, state)
    T = np.array(state.T)
    T[0] = state.T[0, 0] + np.array([0.3, -0.2, 0.5])
    want = np.sum(stats.norm.logpdf(T[0, 0], mean, prec ** -0.5)
                  - stats.norm.logpdf(state.T[0, 0], mean, prec ** -0.5))
    assert FREE.log_joint(state.replace(T=T), data) - FREE.log_joint(state, data) == (
        pytest.approx(want, abs=1e-8))


def test_a_common_roll_changes_only_the_rotation_prior():
    """Rolling a stick about its own axis (R -> R Rx(psi) in every frame, y -> Rx(-psi) y)
    leaves the data term, y's prior and the children's joints' prior unchanged: only the
    matrix Fisher terms move (docs/model.md section 10), and the scan's roll angle of the
    rolled rotations relative to the old ones is psi."""
    from bnptree.models.stick3d.base import rotation_log_prior
    from bnptree.models.stick3d.fits import roll_about_x
    from bnptree.models.stick3d.scan import psi_of

    state, data = draw(14)
    k, psi = 1, 0.7
    Q = roll_about_x(psi)
    R, y = np.array(state.R), np.array(state.y)
    R[k] = R[k] @ Q
    y[state.indicators == k] = y[state.indicators == k] @ Q
    rolled = state.replace(R=R, y=y)
    assert psi_of(state.R[k], rolled.R[k]) == pytest.approx(psi)
    np.testing.assert_allclose(MODEL.log_lik_data(rolled, data), MODEL.log_lik_data(state, data))
    p = state.parents
    nodes = np.arange(1, p.size)
    change = (rotation_log_prior(MODEL, rolled.R[nodes], rolled.R[p[nodes]])
              - rotation_log_prior(MODEL, state.R[nodes], state.R[p[nodes]])).sum()
    assert abs(change) > 1e-3
    assert MODEL.log_joint(rolled, data) - MODEL.log_joint(state, data) == pytest.approx(
        change, abs=1e-9)


def test_batched_kabsch_is_the_per_frame_kabsch():
    """The rigid fits' batched Kabsch rotations equal the one-frame Kabsch of the markers
    seen in that frame (frames with fewer than three are left out)."""
    from bnptree.models.stick3d.fits import kabsch, kabsch_frames

    rng = np.random.default_rng(4)
    P, Q = rng.normal(size=(9, 3)), rng.normal(size=(9, 12, 3))
    both = rng.random((9, 12)) > 0.3
    both[:, 3] = False
    both[2:, 5] = False
    good, rot = kabsch_frames(P, Q, both)
    want = [kabsch(P[b] - P[b].mean(0), Q[b, f] - Q[b, f].mean(0))
            for f, b in enumerate(both.T) if b.sum() >= 3]
    assert good.tolist() == [b.sum() >= 3 for b in both.T] and not good[3] and not good[5]
    np.testing.assert_allclose(rot, want, atol=1e-12)
    assert np.allclose(np.linalg.det(rot), 1.0)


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
    assert np.mean(s.y[:, 0]) == pytest.approx(0.5 * s.lengths[1], rel=0.05)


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


def test_sampling_with_learned_scales_and_anchor_in_3d():
    """The unit-free 3-D model through ``sample``: the scales are held for the first half
    of the warm-up, then move; the trace keeps them and its states rebuild exactly."""
    model = StickFigure3DModel.unit_free()
    state, data = draw(13, tree=None)
    raw = bnptree.MarkerData(250.0 * data.positions + np.array([10.0, -40.0, 5.0]))
    trace = bnptree.sample(model, raw, draws=3, tune=4, chains=1, seed=2, progress=False)
    counts = trace.move_counts()
    assert {"scales", "anchor", "rotations-3d"} <= set(counts)
    omega = np.asarray(trace.posterior["omega"]).ravel()
    assert omega.size == 3 and np.all(np.isfinite(omega)) and np.all(omega > 0)
    last = list(trace.states(0))[-1]
    assert last.omega == pytest.approx(omega[-1])
    assert np.isfinite(model.log_joint(last, trace.data))
    # the anchor starts where the data are, not at the origin
    assert np.linalg.norm(last.T[0, 0] - raw.positions.mean(axis=(0, 1))) < np.ptp(raw.positions)


def test_the_3d_arm_bends_out_of_every_plane():
    data, truth = bnptree.data.articulated_arm_3d(seed=0)
    assert data.positions.shape == (32, 33, 3) and data.labels.tolist() == truth.indicators.tolist()
    c = truth.indicators
    fitted = np.einsum("ifab,ib->ifa", truth.R[c], truth.y) + truth.T[c]
    assert np.sqrt(np.mean((data.positions - fitted) ** 2)) == pytest.approx(0.03, rel=0.1)
    # the sticks are a chain: each joint at its parent's end
    ends = truth.T + truth.lengths[:, None, None] * truth.R[..., :, 0]
    assert np.allclose(truth.T[2:], ends[1:-1])
    # no plane holds the joints' motion: the smallest singular value of the centred joint
    # positions over all frames is far from zero
    pts = np.concatenate([truth.T[2:], ends[-1:]]).reshape(-1, 3)
    assert np.linalg.svd(pts - pts.mean(axis=0), compute_uv=False)[-1] > 0.5
    assert np.isfinite(StickFigure3DModel.paper().log_joint(truth, data))


def test_fit_with_the_3d_model_from_the_command_line(tmp_path):
    from in_process import bnptree as run

    data, _ = bnptree.data.articulated_arm_3d(seed=0, n_frames=5, markers_per_stick=3)
    path = tmp_path / "arm3d.npz"
    np.savez(path, positions=data.positions)
    out = tmp_path / "fit"
    r = run("fit", path, "--model", "stick3d", "--draws", "3", "--tune", "2", "--chains", "1",
            "--out", out, "--no-progress")
    assert r.returncode == 0, r.stderr
    assert "D=3" in r.stdout and "rotations-3d" in r.stdout
    trace = bnptree.load_trace(str(out / "trace"))
    assert trace.map_state().R.shape[-2:] == (3, 3)
    for f in ("map_stick_figure.png", "predictive_density.png", "posterior_samples.png",
              "diagnostics.png", "map.gif"):
        assert (out / "figures" / f).stat().st_size > 1000, f


def test_3d_figures_show_3d_axes_and_both_projections():
    import matplotlib

    matplotlib.use("Agg")
    from bnptree import plot

    data, truth = bnptree.data.articulated_arm_3d(seed=0, n_frames=6, markers_per_stick=3)
    fig = plot.plot_stick_figure(truth, data, [0, 3])
    kinds = [ax.name for ax in fig.axes]
    assert kinds.count("3d") == 2 and kinds.count("rectilinear") == 4
    titles = [ax.get_title() for ax in fig.axes]
    assert any("side view" in t for t in titles) and any("front view" in t for t in titles)
    # each stick drawn once per panel, from its joint to its end
    side = next(ax for ax in fig.axes if ax.get_title() == "side view, frame 0")
    assert len(side.lines) == 4


@pytest.mark.slow
def test_the_3d_arm_from_one_stick_finds_the_true_chain():
    """The 3-D arm (articulated_arm_3d) under learned scales and anchor, 4 chains x
    (150 + 150) sweeps from one stick: the highest-density draw is the true four-stick
    chain and its segmentation has adjusted Rand index >= 0.95."""
    from bnptree.core import tree as T
    from bnptree.diagnostics import adjusted_rand_index

    data, truth = bnptree.data.articulated_arm_3d(seed=0)
    trace = bnptree.sample(StickFigure3DModel.unit_free(), data, draws=150, tune=150,
                           chains=4, seed=3, init="single", progress=False)
    best = trace.map_state()
    assert T.canonical_form(best.parents, best.indicators) == T.canonical_form(
        truth.parents, truth.indicators)
    assert adjusted_rand_index(data.labels, best.indicators) >= 0.95
