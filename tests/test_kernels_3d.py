"""The 3-D model's compiled kernels against the numpy code they replace: the same draws
from the same seed (docs/performance.md)."""

import numpy as np
import pytest

from bnptree.core import backend
from bnptree.models.stick3d import StickFigure3DModel, base, updates

MODEL = StickFigure3DModel.paper(kappa_rho=2.0, kappa_nd=3.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rotation_update_kernel_matches_numpy(seed):
    state, data = MODEL.sample_prior(7, 5, np.random.default_rng(seed))
    out = {}
    for name in ("numba", "numpy"):
        with backend.use(name):
            out[name] = updates.update_R(MODEL, state, data, np.random.default_rng(9))
    (a, pa, aa), (b, pb, ab) = out["numba"], out["numpy"]
    assert (pa, aa) == (pb, ab) and pa == (state.parents.size - 1) * 5
    np.testing.assert_allclose(a.R, b.R, atol=1e-12)


def test_rotation_chain_kernel_matches_numpy():
    state, _ = MODEL.sample_prior(7, 6, np.random.default_rng(4))
    parents = np.array([0, 1, 1, 0])
    parents = parents[parents < state.parents.size]
    out = {}
    for name in ("numba", "numpy"):
        with backend.use(name):
            out[name] = base.sample_rotation_chain(MODEL, state.R[parents],
                                                   np.random.default_rng(5))
    np.testing.assert_allclose(out["numba"], out["numpy"], atol=1e-12)


def _scan_cases():
    """(state, data, nodes): a prior draw, the same with gaps, a short recording where
    sticks hold more markers than frames (the dense T draw), and a reversed node order."""
    rng = np.random.default_rng(6)
    state, data = MODEL.sample_prior(7, 5, rng)
    mask = rng.random((7, 5)) > 0.3
    mask[:, 0] = True
    gappy, gappy_data = MODEL.sample_prior(7, 5, rng, tree=(state.parents, state.indicators),
                                           mask=mask)
    tree = (np.array([-1, 0, 1, 0]), np.repeat([1, 2, 3], 3))
    short, short_data = MODEL.sample_prior(9, 2, rng, tree=tree)
    nodes = np.arange(1, state.parents.size)
    return [(state, data, nodes), (gappy, gappy_data, nodes),
            (short, short_data, np.array([3, 1, 2])), (state, data, nodes[::-1])]


@pytest.mark.parametrize("case", range(4))
def test_scan_kernel_matches_numpy(case):
    from bnptree.models.stick3d import scan

    state, data, nodes = _scan_cases()[case]
    out = {}
    for name in ("numba", "numpy"):
        with backend.use(name):
            drawn, lq = scan.param_scan(MODEL, state, data, nodes, None, np.random.default_rng(7))
            # the target mode draws only the auxiliary rolls (docs/model.md section 10)
            moved, lq_target = scan.param_scan(MODEL, state, data, nodes, None,
                                               np.random.default_rng(8), target=drawn)
            out[name] = (drawn, lq, lq_target)
            for f in ("R", "T", "s_x", "s_yh", "s_yv", "s_T"):
                np.testing.assert_allclose(getattr(moved, f), getattr(drawn, f), atol=1e-12)
    (a, la, ta), (b, lb, tb) = out["numba"], out["numpy"]
    for f in ("R", "T", "s_x", "s_yh", "s_yv", "s_T", "y"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=1e-9, atol=1e-10)
    assert la == pytest.approx(lb, abs=1e-8) and ta == pytest.approx(tb, abs=1e-8)
    assert np.isfinite(la) and np.isfinite(ta)
    assert not np.allclose(a.T[nodes], state.T[nodes])  # the scan moved what it scans


def test_warm_up_compiles_what_a_run_uses():
    """After the 3-D model's warm-up a short run compiles no new kernel variant."""
    import bnptree
    from bnptree.engine.protocols import Compiled
    from bnptree.models.stick3d import kernels, restricted_scan

    assert isinstance(MODEL, Compiled)
    MODEL.warm_up()

    def signatures():
        out = {name: len(getattr(kernels, name).signatures) for name in kernels.__all__}
        out["scan"] = len(restricted_scan.launch_scans_kernel.signatures)
        return out

    before = signatures()
    # the log joint's kernels (its pairs of rotations among them) and the restricted scans
    assert before["log_base_nodes"] >= 1 and before["log_lik_markers"] >= 1
    assert before["scan"] >= 1
    state, data = MODEL.sample_prior(8, 4, np.random.default_rng(8))
    bnptree.sample(MODEL, data, draws=2, tune=2, chains=1, seed=3, progress=False)
    assert signatures() == before


@pytest.mark.parametrize("case", range(3))
def test_log_joint_kernels_match_numpy(case):
    """The 3-D log joint's data and base terms: the paper's concentrations (the pair
    normaliser's Chebyshev series), concentrations only the quadrature reaches, and learned
    scales and anchor with gaps."""
    model = (MODEL, StickFigure3DModel.paper(kappa_rho=400.0, kappa_nd=900.0),
             StickFigure3DModel.unit_free())[case]
    rng = np.random.default_rng(20 + case)
    mask = rng.random((8, 4)) > (0.3 if case == 2 else 0.0)
    mask[:, 0] = True
    # unit scales: a prior draw of the scales spans so many decades that the terms of a
    # stick with s_yh near 1e38 cancel to rounding in either implementation
    state, data = model.sample_prior(8, 4, rng, mask=mask, scales=(1.0, 1.0))
    out = {}
    for name in ("numba", "numpy"):
        with backend.use(name):
            out[name] = (model.log_lik_data(state, data), base.log_base(model, state),
                         base.log_base(model, state, [state.parents.size - 1]),
                         model.log_joint(state, data))
    for a, b in zip(out["numba"], out["numpy"], strict=True):
        # residuals are small differences of positions, summed in another order: rounding
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-8)
    assert np.isfinite(out["numba"][3])


@pytest.mark.parametrize("case", range(4))
def test_woodbury_kernels_match_numpy(case):
    """The y-integrated likelihood table, every marker against every node and paired with
    prior draws of node parameters, with and without gaps."""
    from bnptree.models.stick3d import likelihood

    state, data, _ = _scan_cases()[case]
    X, M, Fi = likelihood.observations(MODEL, state, data)
    params = {f: getattr(state, f)[1:] for f in MODEL.node_fields}
    drawn = MODEL.sample_base(state, np.random.default_rng(case).integers(
        0, state.parents.size, 4 * data.n_markers), np.random.default_rng(case))
    paired = {f: v.reshape((data.n_markers, 4) + v.shape[1:]) for f, v in drawn.items()}
    out = {}
    for name in ("numba", "numpy"):
        with backend.use(name):
            out[name] = (likelihood.woodbury_log_lik(X, M, Fi, params),
                         likelihood.woodbury_log_lik(X, M, Fi, paired, paired=True))
    for a, b in zip(out["numba"], out["numpy"], strict=True):
        assert np.all(np.isfinite(a))
        np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-9)


@pytest.mark.parametrize("case", range(4))
def test_fused_restricted_scans_match_the_generic_steps(case):
    """A restricted scan and a launch's scans in one compiled call against the engine's
    generic steps (the same draws; the likelihood table's sums to rounding)."""
    from bnptree.engine.restricted import (
        Restriction,
        generic_launch_scans,
        generic_restricted_scan,
        parent_first,
        restricted_scan,
    )

    state, data, nodes = _scan_cases()[case]
    pair = tuple(int(k) for k in nodes[:2])
    c = state.indicators
    anchors = np.array([np.flatnonzero(c == k)[0] for k in pair])
    free = np.setdiff1d(np.flatnonzero(np.isin(c, pair)), anchors)
    rx = Restriction(nodes=pair, free=free, anchors=anchors)
    state = state.replace(indicators=np.where(np.isin(np.arange(c.size), free), pair[0], c))
    order = parent_first(state.parents, rx.nodes)
    a, la = restricted_scan(MODEL, state, data, rx, np.random.default_rng(case))
    b, lb = generic_restricted_scan(MODEL, state, data, rx, np.random.default_rng(case))
    assert la == pytest.approx(lb, rel=1e-12)
    for f in ("indicators", "R", "T", "s_x", "s_yh", "s_yv", "s_T", "y"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=1e-10, err_msg=f)
    # (the target mode draws the auxiliary rolls: docs/model.md section 10)
    target = restricted_scan(MODEL, state, data, rx, np.random.default_rng(9), target=a)[1]
    assert np.isfinite(target) and target == pytest.approx(generic_restricted_scan(
        MODEL, state, data, rx, np.random.default_rng(9), target=a)[1], rel=1e-12)
    a = MODEL.fused_launch_scans(state, data, rx.nodes, rx.free, order,
                                 np.random.default_rng(case), 3)
    b = generic_launch_scans(MODEL, state, data, rx, np.random.default_rng(case), 3, order)
    for f in ("indicators", "R", "T", "s_x", "s_yh", "s_yv", "s_T", "y"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=1e-10, err_msg=f)
    assert not np.allclose(a.T[list(pair)], state.T[list(pair)])  # the scans moved
