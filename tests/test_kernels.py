"""Compiled kernels against their oracles: the von Mises sampler against scipy's
distribution (with a planted mutant it must reject), the stick model's theta chain and
parameter scan against the numpy code they replace (the same draws from the same seed, to
rounding), and the special functions against scipy."""

import math

import numpy as np
import pytest
from numba import njit
from scipy import special, stats

import bnptree
from bnptree.core import backend
from bnptree.core import special as nbspecial
from bnptree.core.rng_handle import as_generator, handle
from bnptree.core.vonmises import vonmises_sample
from bnptree.data import articulated_arm, occlude
from bnptree.models.stick2d import base, scan
from bnptree.models.stick2d.fits import fit_sticks
from bnptree.models.stick2d.hyper import VAGUE_ANCHOR_SD, VAGUE_SCALE_PRIOR


# -- the von Mises sampler ---------------------------------------------------------------
def _ks_pvalue(draws, mu, kappa):
    d = np.mod(draws - mu + np.pi, 2 * np.pi) - np.pi
    if kappa > 1e4:  # the normal limit, O(1/kappa) away at these kappas
        return stats.kstest(np.sqrt(kappa) * d, "norm").pvalue
    return stats.kstest(d, stats.vonmises(kappa).cdf).pvalue


@pytest.mark.parametrize("kappa", [0.0, 1e-9, 1e-3, 0.5, 2.0, 40.0, 1e4, 1e8, 1e12])
def test_vonmises_kernel_matches_the_distribution(kappa):
    rng = np.random.default_rng(11)
    draws = vonmises_sample(-2.9, kappa, rng, size=40_000)
    assert np.all((draws >= -np.pi) & (draws < np.pi))
    assert _ks_pvalue(draws, -2.9, kappa) > 1e-4


@njit
def _squeeze_only(rng, kappa, n):
    """A planted mutant: Best & Fisher's sampler accepting on the quick squeeze test only."""
    out = np.empty(n)
    r = 1.0 + math.sqrt(1.0 + 4.0 * kappa * kappa)
    rho = (r - math.sqrt(2.0 * r)) / (2.0 * kappa)
    s = (1.0 + rho * rho) / (2.0 * rho)
    for j in range(n):
        while True:
            Z = math.cos(math.pi * rng.random())
            W = (1.0 + s * Z) / (s + Z)
            Y = kappa * (s - W)
            if Y * (2.0 - Y) - rng.random() >= 0.0:
                break
        out[j] = -math.acos(W) if rng.random() < 0.5 else math.acos(W)
    return out


@pytest.mark.parametrize("kappa", [0.5, 2.0, 40.0])
def test_vonmises_test_rejects_a_planted_mutant(kappa):
    draws = _squeeze_only(np.random.default_rng(11), kappa, 40_000)
    assert _ks_pvalue(draws, 0.0, kappa) < 1e-6


def test_vonmises_broadcasts_and_draws_in_index_order():
    mu = np.array([[0.0, 1.0, -3.0], [2.0, 0.5, 3.1]])
    kappa = np.array([0.0, 3.0, 1e7])
    a = vonmises_sample(mu, kappa, np.random.default_rng(4))
    rng = np.random.default_rng(4)
    k = np.broadcast_to(kappa, mu.shape).ravel()
    flat = [vonmises_sample(m, kk, rng) for m, kk in zip(mu.ravel(), k, strict=True)]
    assert a.shape == mu.shape
    np.testing.assert_array_equal(a.ravel(), flat)
    assert vonmises_sample(0.0, 1.0, np.random.default_rng(0), size=(2, 5)).shape == (2, 5)


def test_special_functions_are_scipys():
    @njit
    def values(x):
        out = np.empty((4, x.size))
        for n in range(x.size):
            out[0, n] = nbspecial.i0e1(x[n])
            out[1, n] = nbspecial.gammaln1(x[n] + 0.5)
            out[2, n] = nbspecial.log_i0_1(x[n])
            out[3, n] = nbspecial.gamma_logpdf1(x[n] + 0.1, 2.5, 3.0)
        return out

    x = np.array([0.0, 1e-6, 0.3, 2.0, 50.0, 1e5, 1e9])
    got = values(x)
    np.testing.assert_array_equal(got[0], special.i0e(x))
    np.testing.assert_array_equal(got[1], special.gammaln(x + 0.5))
    np.testing.assert_allclose(got[2], np.log(special.i0e(x)) + x, rtol=1e-15)
    np.testing.assert_allclose(got[3], stats.gamma.logpdf(x + 0.1, 2.5, scale=1 / 3.0),
                               rtol=1e-12)


# -- the stick model's kernels against their numpy oracles -------------------------------
def _both(fn, *args, **kw):
    """``fn`` under the compiled backend, then under the numpy one."""
    out = fn(*args, **kw)
    with backend.use("numpy"):
        return out, fn(*args, **kw)


@njit
def _draws_through(rng, n):
    g = as_generator(rng)
    out = np.empty(3 * n)
    for i in range(n):
        out[3 * i] = g.random()
        out[3 * i + 1] = g.standard_normal()
        out[3 * i + 2] = g.gamma(1.5, 2.0)
    return out


def test_a_generators_handle_draws_numpys_own_stream_and_moves_it_on():
    a, b = np.random.default_rng(11), np.random.default_rng(11)
    got = _draws_through(handle(a), 200)
    want = np.array([[b.random(), b.standard_normal(), b.gamma(1.5, 2.0)] for _ in range(200)])
    np.testing.assert_array_equal(got, want.ravel())
    assert a.random() == b.random()  # the Generator is where the kernel left it
    np.testing.assert_array_equal(_draws_through(a, 5), _draws_through(b, 5))  # or passed itself
    assert handle(a) == handle(a) and handle(a) != handle(b)
    assert as_generator(a) is a  # in Python, as it is
    for _ in range(100):  # the cache holds recent Generators, so ids are not reused in it
        c = np.random.default_rng(3)
        assert handle(c)[0] == c.bit_generator.ctypes.state_address


def test_where_numba_lays_generators_out_otherwise_kernels_get_the_generator(monkeypatch):
    from bnptree.core import rng_handle

    monkeypatch.setattr(rng_handle, "HANDLES", False)
    a, b = np.random.default_rng(4), np.random.default_rng(4)
    assert handle(a) is a
    np.testing.assert_array_equal(_draws_through(handle(a), 5), _draws_through(handle(b), 5))


def test_theta_chain_kernel_is_its_oracle():
    model = bnptree.StickFigureModel.paper(kappa_nd=3.0, kappa_rho=0.7)
    parent = np.random.default_rng(0).uniform(-np.pi, np.pi, (6, 25))
    a, b = _both(lambda: base.sample_theta_chain(model, parent, np.random.default_rng(5)))
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_base_draw_kernel_is_its_oracle():
    # learned scales away from 1 (the Gamma rates carry them) and a learned anchor (the
    # root's joint off the origin); children under the root, under leaves and repeated
    model = bnptree.StickFigureModel(kappa_nd=3.0, kappa_rho=0.7)
    tree = (np.array([-1, 0, 1, 1]), np.array([1, 1, 2, 2, 3, 3]))
    state, _ = model.sample_prior(6, 7, np.random.default_rng(4), tree=tree, scales=(2.5, 0.3),
                                  anchor=np.array([0.4, -1.2]))
    under = np.array([0, 3, 3, 1, 0, 2])
    a, b = _both(lambda: model.sample_base(state, under, np.random.default_rng(6)))
    assert list(a) == list(b)
    for f in a:
        assert a[f].shape == b[f].shape
        np.testing.assert_allclose(a[f], b[f], rtol=1e-13, atol=1e-12)
    assert np.all(a["s_x"] > 0) and np.unique(a["s_yh"]).size == under.size


def _scan_cases():
    """(model, state, data, nodes): the arm at its rigid fit, the occluded arm (gaps
    integrated out, and imputed), a prior draw of a branching tree with a learned anchor,
    an odd number of frames and a one-marker node, and one with more markers per node than
    frames."""
    data, truth = articulated_arm(seed=0)
    cases = []
    for missing, d in (("marginalize", data), ("marginalize", occlude(data, 0.2)),
                       ("impute", occlude(data, 0.2))):
        model = bnptree.StickFigureModel.paper(missing=missing)
        state = fit_sticks(model, d, truth.parents, truth.indicators)
        if missing == "impute":
            state = state.replace(x_missing=model.initial_imputation(d))
        cases.append((model, state, d, np.array([1, 2, 3, 4])))
    # (with a learned anchor: the root's children attach away from the origin)
    model = bnptree.StickFigureModel.paper(anchor_sd=2.0)
    rng = np.random.default_rng(3)
    tree = (np.array([-1, 0, 1, 1, 0, 4]), np.array([1, 1, 2, 2, 2, 3, 3, 4, 5, 5, 5, 5]))
    state, d = model.sample_prior(12, 9, rng, tree=tree)  # node 4: one marker, one child
    cases.append((model, state, d, np.array([4, 1, 5, 3, 2])))
    # more markers per node than frames: T's precision in its dense form
    state, d = model.sample_prior(14, 4, rng, tree=(np.array([-1, 0, 1]), np.repeat([1, 2], 7)))
    cases.append((model, state, d, np.array([1, 2])))
    return cases


@pytest.mark.parametrize("case", range(5))
def test_param_scan_kernel_is_its_oracle(case):
    model, state, data, nodes = _scan_cases()[case]
    (a, la), (b, lb) = _both(lambda: scan.param_scan(model, state, data, nodes, None,
                                                     np.random.default_rng(case)))
    assert la == pytest.approx(lb, rel=1e-11, abs=1e-9)
    for f in ("theta", "T", "s_x", "s_yh", "s_yv", "s_T", "y"):
        x, y = getattr(a, f)[1:] if f != "y" else a.y, getattr(b, f)[1:] if f != "y" else b.y
        np.testing.assert_allclose(x, y, rtol=1e-11, atol=1e-11, err_msg=f)
    # with a target: nothing drawn, the same density of reaching it
    ta, tb = _both(lambda: scan.param_scan(model, state, data, nodes, None, None,
                                           target=a)[1])
    assert ta == pytest.approx(la, rel=1e-11)
    assert tb == pytest.approx(la, rel=1e-11)
    # the input state is left as it was
    c = scan.param_scan(model, state, data, nodes, None, np.random.default_rng(case))[0]
    np.testing.assert_array_equal(c.theta, a.theta)


def test_backend_is_checked_and_restored():
    with pytest.raises(ValueError, match="backend must be one of"):
        with backend.use("cuda"):
            pass
    with backend.use("numpy"):
        assert not backend.compiled()
    assert backend.get() == "numba"


@pytest.mark.parametrize("case", range(5))
def test_align_rotations_kernel_is_its_oracle(case):
    from bnptree.models.stick2d.fits import align_rotations

    model, state, data, nodes = _scan_cases()[case]
    # from a scanned state (y off its conditional mean, angles off their best turn)
    state = scan.param_scan(model, state, data, nodes, None, np.random.default_rng(case))[0]
    a, b = _both(align_rotations, model, state, data, nodes)
    np.testing.assert_allclose(a.theta, b.theta, rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.y, b.y, rtol=0, atol=1e-10)
    assert np.abs(a.theta - state.theta).max() > 1e-6  # it did turn something


def _fit_cases():
    """The scan cases, plus the occluded arm with every marker of stick 2 hidden in the first
    frame and frames 10-14 (filled from the nearest frame) and the branching prior draw with
    node 5 emptied (a fit from no markers)."""
    cases = _scan_cases()
    model, state, data, nodes = cases[1]
    x = np.array(data.positions)
    x[np.ix_(np.flatnonzero(state.indicators == 2), [0, 10, 11, 12, 13, 14])] = np.nan
    cases.append((model, state, bnptree.MarkerData(x), nodes))
    model, state, data, nodes = cases[3]
    c = np.where(state.indicators == 5, 4, state.indicators)
    cases.append((model, state.replace(indicators=c), data, nodes[nodes != 5].tolist() + [5]))
    return cases


@pytest.mark.parametrize("case", range(7))
def test_rigid_fit_kernel_is_its_oracle(case):
    from bnptree.models.stick2d.fits import fit_nodes

    model, state, data, nodes = _fit_cases()[case]
    # re-partition a third of the markers so that the fits move
    rng = np.random.default_rng(case)
    c = np.array(state.indicators)
    pick = rng.random(c.size) < 0.3
    c[pick] = rng.choice(np.unique(c), pick.sum())
    state = state.replace(indicators=c)
    nodes = [k for k in np.atleast_1d(nodes) if k > 0]
    nodes = sorted(nodes, key=lambda k: bnptree.core.tree.path_to_root(state.parents, k).size)
    a, b = _both(fit_nodes, model, state, data, nodes)
    for f in ("theta", "T", "s_yh", "s_x", "s_yv", "s_T"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=1e-12, atol=1e-12,
                                   err_msg=f)
    assert np.abs(a.theta - state.theta).max() > 1e-3  # the fit moved the sticks


def test_mask_pattern_kernel_is_its_oracle():
    from bnptree.core.mask_patterns import mask_patterns, mask_patterns_numpy

    rng = np.random.default_rng(4)
    rows = (rng.random((5, 9)) > 0.4).astype(float)
    M = rows[rng.integers(0, 5, 40)]  # 40 markers sharing at most 5 mask rows
    for members in (np.arange(40), rng.permutation(40)[:17], np.array([3]),
                    np.zeros(0, dtype=np.int64)):
        group, first = mask_patterns(M, members)
        g2, f2 = mask_patterns_numpy(M, members)
        np.testing.assert_array_equal(group, g2)
        np.testing.assert_array_equal(first, f2)
        if members.size:  # groups in order of first appearance, each its members' mask
            assert first[0] == members[0] and group[0] == 0
            np.testing.assert_array_equal(M[first[group]], M[members])
            assert len({tuple(r) for r in M[first]}) == first.size


# -- the engine's kernels ----------------------------------------------------------------
@pytest.mark.parametrize("seed", range(3))
def test_allocation_kernel_is_its_oracle(seed):
    from bnptree.engine.restricted import Restriction, restricted_scan

    rng = np.random.default_rng(seed)
    model = bnptree.StickFigureModel.paper()
    tree = (np.array([-1, 0, 1, 1, 3]), rng.permutation(np.arange(20) % 4 + 1))
    state, data = model.sample_prior(20, 6, rng, tree=tree)
    c = state.indicators
    anchors = np.array([np.flatnonzero(c == k)[0] for k in (2, 3, 4)])
    free = np.setdiff1d(np.flatnonzero(np.isin(c, (2, 3, 4))), anchors)
    rx = Restriction(nodes=(2, 3, 4), free=free, anchors=anchors)
    scrambled = np.array(c)
    scrambled[free] = rng.permutation(c[free])  # start the free data off their nodes
    state = state.replace(indicators=scrambled)
    (a, la), (b, lb) = _both(lambda: restricted_scan(model, state, data, rx,
                                                     np.random.default_rng(seed)))
    np.testing.assert_array_equal(a.indicators, b.indicators)
    assert la == pytest.approx(lb, rel=1e-11)
    assert np.any(a.indicators != state.indicators)
    ta, tb = _both(lambda: restricted_scan(model, state, data, rx, None, target=a)[1])
    assert ta == pytest.approx(la, rel=1e-11) and tb == pytest.approx(la, rel=1e-11)


def _fused_cases():
    """(model, state, data, rx): the scan cases with their first two nodes' data free (the
    anchors their first markers), a one-node restriction, and a tempered model with learned
    scales."""
    from bnptree.engine.restricted import Restriction

    def pair_of(model, state, data, pair):
        c = state.indicators
        anchors = np.array([np.flatnonzero(c == k)[0] for k in pair])
        free = np.setdiff1d(np.flatnonzero(np.isin(c, pair)), anchors)
        rng = np.random.default_rng(len(free))
        scrambled = np.array(c)
        scrambled[free] = rng.permutation(c[free])  # the free data off their nodes
        return model, state.replace(indicators=scrambled), data, Restriction(
            nodes=pair, free=free, anchors=anchors)

    cases = [pair_of(m, st, d, tuple(int(k) for k in nodes[:2]))
             for m, st, d, nodes in _scan_cases()]
    m, st, d, nodes = _scan_cases()[3]
    cases.append((m, st, d, Restriction(nodes=(4,), free=np.array([], dtype=int),
                                        anchors=np.flatnonzero(st.indicators == 4))))
    state, data = bnptree.StickFigureModel().sample_prior(12, 5, np.random.default_rng(4), tree=(
        np.array([-1, 0, 1, 0]), np.arange(12) % 3 + 1))  # (a tempered prior is for tiny data)
    cases.append(pair_of(bnptree.StickFigureModel(likelihood_power=0.6), state, data, (1, 2)))
    return cases


@pytest.mark.parametrize("case", range(7))
def test_fused_restricted_scan_is_the_generic_scan(case):
    from bnptree.engine.restricted import generic_restricted_scan, restricted_scan

    model, state, data, rx = _fused_cases()[case]
    a, la = restricted_scan(model, state, data, rx, np.random.default_rng(case))
    b, lb = generic_restricted_scan(model, state, data, rx, np.random.default_rng(case))
    # the same kernels in the same order: bit for bit (a tempered factor to rounding: math.log,
    # not numpy's)
    exact = model.hyper.likelihood_power == 1.0
    assert la == lb if exact else la == pytest.approx(lb, rel=1e-13)
    for f in ("indicators", "theta", "T", "s_x", "s_yh", "s_yv", "s_T", "y"):
        if exact:
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
        else:
            np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=1e-12, err_msg=f)
    if rx.free.size:
        assert np.any(a.indicators != state.indicators)
    # with a target: its density, and nothing drawn
    ta = restricted_scan(model, state, data, rx, None, target=a)[1]
    assert ta == pytest.approx(la, rel=1e-13) and ta == pytest.approx(
        generic_restricted_scan(model, state, data, rx, None, target=a)[1], rel=1e-13)
    np.testing.assert_array_equal(  # the input state is left as it was
        restricted_scan(model, state, data, rx, np.random.default_rng(case))[0].theta,
        a.theta)


@pytest.mark.parametrize("case", range(7))
def test_fused_launch_scans_are_the_generic_scans(case):
    from bnptree.engine.restricted import generic_launch_scans, parent_first

    model, state, data, rx = _fused_cases()[case]
    order = parent_first(state.parents, rx.nodes)
    a = model.fused_launch_scans(state, data, rx.nodes, rx.free, order,
                                 np.random.default_rng(case), 3)
    b = generic_launch_scans(model, state, data, rx, np.random.default_rng(case), 3, order)
    exact = model.hyper.likelihood_power == 1.0  # (a tempered factor: math.log, not numpy's)
    for f in ("indicators", "theta", "T", "s_x", "s_yh", "s_yv", "s_T", "y"):
        if exact:
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
        else:
            np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=1e-12, err_msg=f)
    assert np.abs(a.theta - state.theta)[1:].max() > 1e-6


def _proposal_cases():
    """The fused cases, and two whose nodes hang below the root's children (one launch
    each): the arm's last two sticks, and a lone deep node of the branching draw."""
    from bnptree.engine.restricted import Restriction

    cases = _fused_cases()
    for (model, state, data, _), nodes in ((cases[0], (2, 3)), (cases[3], (5,))):
        c = state.indicators
        anchors = np.array([np.flatnonzero(c == k)[0] for k in nodes])
        free = np.setdiff1d(np.flatnonzero(np.isin(c, nodes)), anchors)
        cases.append((model, state, data, Restriction(nodes, free if len(nodes) > 1
                                                      else free[:0], anchors)))
    return cases


@pytest.mark.parametrize("case", range(9))
def test_fused_proposal_is_the_generic_proposal(case, monkeypatch):
    """The whole proposal in one call (launch scans, the launch drawn, the final scan, the
    mixture's terms) against the engine's steps one call each: the same proposal and
    density bit for bit, forward and with a target."""
    from bnptree.engine.restricted import propose

    model, state, data, rx = _proposal_cases()[case]
    assert model.fuses_proposals
    a, la = propose(model, state, data, rx, np.random.default_rng(case), 3)
    ta = propose(model, state, data, rx, np.random.default_rng(case + 1), 3, target=state)[1]
    layout = type(model).fused_layout
    monkeypatch.setattr(type(model), "fused_layout", layout._replace(proposal=None))
    assert not model.fuses_proposals
    b, lb = propose(model, state, data, rx, np.random.default_rng(case), 3)
    tb = propose(model, state, data, rx, np.random.default_rng(case + 1), 3, target=state)[1]
    assert la == lb and ta == tb and np.isfinite(la) and np.isfinite(ta)
    for f in ("indicators", "theta", "T", "s_x", "s_yh", "s_yv", "s_T", "y", "parents"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


def test_fused_proposal_cases_have_one_and_two_launches():
    from bnptree.engine.restricted import launch_starts

    counts = [len(launch_starts(m, s, d, rx, np.random.default_rng(0))[0])
              for m, s, d, rx in _proposal_cases()]
    assert set(counts) == {1, 2}


def test_a_subclass_that_replaces_a_fused_step_runs_its_own():
    from bnptree.engine.restricted import restricted_scan

    calls = []

    class Counted(bnptree.StickFigureModel):
        def param_scan(self, state, data, nodes, markers, rng, *, target=None):
            calls.append(tuple(nodes))
            return super().param_scan(state, data, nodes, markers, rng, target=target)

    model, state, data, rx = _fused_cases()[0]
    assert model.fuses_restricted_scans
    counted = Counted(model.hyper, missing=model.missing)
    assert not counted.fuses_restricted_scans and not counted.fuses_proposals
    restricted_scan(counted, state, data, rx, np.random.default_rng(0))
    assert calls == [rx.nodes]


def _random_parents(rng, K):
    """A random tree of K nodes in tree order (each node's parent drawn among those before)."""
    return np.array([-1] + [int(rng.integers(k)) for k in range(1, K + 1)])


def test_reduced_weights_kernel_is_its_oracle():
    from bnptree.core.prior import TreePrior

    rng = np.random.default_rng(0)
    prior = TreePrior(1.7)
    for _ in range(20):
        K = int(rng.integers(1, 9))
        parents = _random_parents(rng, K)
        perm = np.concatenate([[0], 1 + rng.permutation(K)])  # labels not in tree order
        inv = np.argsort(perm)
        parents = np.where(parents[inv] < 0, -1, perm[np.maximum(parents[inv], 0)])
        counts = rng.integers(1, 5, K + 1)
        alive = rng.random(K + 1) < 0.8
        alive[0] = True
        leaves = np.setdiff1d(np.arange(1, K + 1), parents)
        alive[np.setdiff1d(np.arange(1, K + 1), leaves)] = True  # only leaves may be dead
        counts[~alive] = 0
        a, b = _both(prior.reduced_weights, parents, counts, alive)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-13, atol=0)


@pytest.mark.parametrize("case", range(5))
def test_rotations_kernel_is_its_oracle(case):
    from bnptree.models.stick2d.moves import Rotations

    model, state, data, nodes = _scan_cases()[case]
    state = scan.param_scan(model, state, data, nodes, None, np.random.default_rng(case))[0]
    (a, ia), (b, ib) = _both(lambda: Rotations().step(state, model, data,
                                                      np.random.default_rng(case)))
    np.testing.assert_allclose(a.theta, b.theta, rtol=0, atol=1e-12)
    assert ia.counts == ib.counts
    proposed, accepted = ia.counts["rotations"]
    assert 0 < accepted <= proposed


@pytest.mark.parametrize("case", range(5))
def test_woodbury_kernels_are_their_oracles(case):
    model, state, data, nodes = _scan_cases()[case]
    a, b = _both(model.log_lik_table, state, data)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9)
    rng = np.random.default_rng(case)
    I = state.indicators.size
    drawn = model.sample_base(state, rng.integers(0, state.parents.size, I * 3), rng)
    paired = {f: v.reshape((I, 3) + v.shape[1:]) for f, v in drawn.items()}
    a, b = _both(model.log_lik_table, state, data, paired, paired=True)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9)
    markers = np.arange(0, I, 2)
    sub = {f: v[markers] for f, v in paired.items()}
    a, b = _both(model.log_lik_table, state, data, sub, markers=markers, paired=True)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("case", range(5))
@pytest.mark.parametrize("beta", [1.0, 0.4])
def test_block_tables_are_the_tables_block_by_block(case, beta):
    # the indicator sweep's blocks in one call: the same numbers as one log_lik_table call
    # per block (exactly, compiled; to rounding, numpy), tempered or not
    model, state, data, _ = _scan_cases()[case]
    model = model.tempered(beta) if beta != 1.0 else model
    rng = np.random.default_rng(case)
    I, width, n_blocks = state.indicators.size, 6, 3
    order = rng.permutation(I)
    ends = np.cumsum([0] + [b.size for b in np.array_split(order, n_blocks)])
    pre = model.sample_base(state, rng.integers(0, state.parents.size, width * n_blocks), rng)
    per_block = [model.log_lik_table(
        state, data, {f: v[b * width:(b + 1) * width] for f, v in pre.items()},
        markers=order[ends[b]:ends[b + 1]]) for b in range(n_blocks)]
    a, b = _both(model.log_lik_blocks, state, data, pre, order, ends)
    assert a.shape == (I, width)
    np.testing.assert_array_equal(a, np.concatenate(per_block))
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9)


def test_a_subclass_that_replaces_the_table_scores_the_blocks_with_it():
    calls = []

    class Counted(bnptree.StickFigureModel):
        def log_lik_table(self, state, data, params=None, markers=None, paired=False):
            calls.append(None if markers is None else len(markers))
            return super().log_lik_table(state, data, params, markers, paired)

    model, state, data, _ = _scan_cases()[0]
    counted = Counted(model.hyper, missing=model.missing)
    pre = model.sample_base(state, np.zeros(8, dtype=int), np.random.default_rng(0))
    order, ends = np.arange(state.indicators.size), np.array([0, 10, 32])
    np.testing.assert_array_equal(counted.log_lik_blocks(state, data, pre, order, ends),
                                  model.log_lik_blocks(state, data, pre, order, ends))
    assert calls == [10, 22]


def _dispatchers():
    from numba.core.registry import CPUDispatcher

    import bnptree.core.prior
    import bnptree.core.vonmises
    import bnptree.engine.allocation
    import bnptree.engine.moves.indicator_loop
    import bnptree.models.stick2d.fit_kernels
    import bnptree.models.stick2d.kernels
    import bnptree.models.stick2d.restricted_scan
    import bnptree.models.stick2d.update_kernels

    mods = (bnptree.core.prior, bnptree.core.vonmises, bnptree.engine.allocation,
            bnptree.engine.moves.indicator_loop, bnptree.models.stick2d.fit_kernels,
            bnptree.models.stick2d.kernels, bnptree.models.stick2d.restricted_scan,
            bnptree.models.stick2d.update_kernels)
    return {f"{m.__name__}.{k}": f for m in mods for k, f in vars(m).items()
            if isinstance(f, CPUDispatcher)}


@pytest.mark.parametrize("options", [dict(missing="marginalize"), dict(missing="impute"),
                                     dict(scale_prior=VAGUE_SCALE_PRIOR,
                                          anchor_sd=VAGUE_ANCHOR_SD)])
def test_warm_up_compiles_what_a_run_uses(options):
    # (the last: vague scale and anchor priors, whose draws the warm-up must not use)
    model = bnptree.StickFigureModel.paper(**options)
    model.warm_up()
    before = {k: len(f.signatures) for k, f in _dispatchers().items()}
    assert before["bnptree.models.stick2d.fit_kernels.fit_nodes_kernel"] >= 1
    assert before["bnptree.models.stick2d.update_kernels.length_slice"] >= 1
    assert before["bnptree.models.stick2d.restricted_scan.launch_scans_kernel"] == 1
    assert before["bnptree.models.stick2d.restricted_scan.proposal_kernel"] >= 1
    data, _ = articulated_arm(seed=0)
    bnptree.sample(model, occlude(data, 0.2), draws=4, tune=2, chains=1, seed=3,
                   progress=False)
    after = {k: len(f.signatures) for k, f in _dispatchers().items()}
    assert after == before  # no kernel compiled a new variant during the run


@pytest.mark.parametrize("case", range(5))
def test_log_joint_kernels_are_their_oracles(case):
    model, state, data, nodes = _scan_cases()[case]
    state = scan.param_scan(model, state, data, nodes, None, np.random.default_rng(case))[0]
    a, b = _both(model.log_lik_data, state, data)
    np.testing.assert_allclose(a, b, rtol=1e-12)
    a, b = _both(base.log_base, model, state, nodes[::-1][:2])
    np.testing.assert_allclose(a, b, rtol=1e-12)
    a, b = _both(model.log_joint, state, data)
    assert np.isfinite(a) and a == pytest.approx(b, rel=1e-12)


def test_tree_prior_kernel_is_its_oracle_and_still_validates():
    from bnptree.core.prior import TreePrior

    rng = np.random.default_rng(1)
    prior = TreePrior(0.8)
    for _ in range(20):
        K = int(rng.integers(0, 7))
        parents = _random_parents(rng, K)
        c = rng.integers(1, K + 1, 12) if K else np.zeros(0, dtype=np.int64)
        c[:K] = np.arange(1, K + 1)  # every node holds a datum
        a, b = _both(prior.log_prob, parents, c)
        assert a == pytest.approx(b, rel=1e-13, abs=1e-12)
    for parents, c, message in [([-1, 2, 1], [1, 2], "cycle"), ([0, 0], [1], "root"),
                                ([-1, 0], [2], "1..1"), ([-1, 0, 0], [1, 1], "no data"),
                                ([-1, 1], [1], "own parent")]:
        with pytest.raises(ValueError, match=message):
            prior.log_prob(parents, c)


def test_draw_index_is_the_python_draw():
    from bnptree.engine.moves.indicator_loop import draw_index
    from bnptree.engine.moves.indicators import _draw

    rng = np.random.default_rng(4)
    for n in (1, 2, 7, 40):
        for _ in range(50):
            logits = rng.normal(0, 30, n)
            logits[rng.random(n) < 0.3] = -np.inf
            logits[rng.integers(n)] = rng.normal()  # at least one finite weight
            u = rng.random()
            assert draw_index(logits, u) == _draw(logits, _Fixed(u))


class _Fixed:
    """A stand-in Generator whose one uniform is given."""

    def __init__(self, u):
        self.u = u

    def random(self):
        return self.u


class _PythonLoop(bnptree.moves.GibbsIndicators):
    """The indicator sweep with its Python datum loop only (the compiled loop's oracle)."""

    def _compiled_loop(self) -> bool:
        return False


def _sweeps(move, model, data, state, seed, n):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        state, _ = move.step(state, model, data, rng)
        out.append((state.indicators.tolist(), state.parents.tolist(),
                    model.log_joint(state, data)))
    return out, rng.random()


@pytest.mark.parametrize("start, refresh", [("single", 32), ("truth", 32), ("gauss", 32),
                                            ("single", 5), ("truth", 5), ("gauss", 3)])
def test_indicator_loop_kernel_is_its_python_loop(start, refresh, monkeypatch):
    # refresh 32: a pool per datum on the arm (I = 32); 5 and 3: pools shared by blocks
    from bnptree.models.gaussian import GaussianTreeModel

    if start == "gauss":
        model = GaussianTreeModel(growth=2.0)
        state, data = model.sample_prior(20, 2, np.random.default_rng(2))
    else:
        data, truth = articulated_arm(seed=0)
        model = bnptree.StickFigureModel.paper()
        state = (model.init_state(data, np.random.default_rng(1)) if start == "single"
                 else fit_sticks(model, data, truth.parents, truth.indicators))
    visits = []  # the data the Python loop visits: whether each is a birth or death
    real = bnptree.moves.GibbsIndicators._datum

    def datum(self, i, model, sweep, pool, log_m, choice=None):
        k = sweep.c[i]
        alone = sweep.counts[k] == 1 and not np.any(sweep.parents[sweep.alive] == k)
        visits.append(choice is not None or alone)
        return real(self, i, model, sweep, pool, log_m, choice)

    monkeypatch.setattr(bnptree.moves.GibbsIndicators, "_datum", datum)
    fast = _sweeps(bnptree.moves.GibbsIndicators(refresh=refresh), model, data, state, 5, 8)
    fast_visits, visits[:] = list(visits), []
    slow = _sweeps(_PythonLoop(refresh=refresh), model, data, state, 5, 8)
    assert fast == slow  # the same states and the Generator left in the same place
    assert len(fast_visits) < len(visits)  # and the compiled loop did visit data
    # the compiled loop hands Python only the data whose update makes or removes a node
    assert all(fast_visits)
    # and is always called with arrays of one layout: compiled once, as warm-up compiles it
    from bnptree.engine.moves.indicator_loop import visit_data

    assert len(visit_data.signatures) == 1, visit_data.signatures
    if start == "truth":
        assert not fast_visits  # no birth or death: the whole sweep in the kernel


@pytest.mark.parametrize("refresh", [16, 20])
def test_pools_scored_in_one_call_are_the_pools_scored_per_block(refresh, monkeypatch):
    # every datum paired with its block's pool in one likelihood call, against one call
    # per block (what a sweep falls back to when the paired copy would be large)
    from bnptree.engine.moves import indicators

    data, _ = articulated_arm(seed=0)
    model = bnptree.StickFigureModel.paper()
    state = model.init_state(data, np.random.default_rng(1))
    calls = []
    real = type(model).log_lik_table
    monkeypatch.setattr(type(model), "log_lik_table",
                        lambda self, *a, **k: calls.append(k.get("paired")) or real(self, *a, **k))
    move = bnptree.moves.GibbsIndicators(refresh=refresh)
    one = _sweeps(move, model, data, state, 4, 6)
    n_one, calls[:] = calls.count(True), []
    monkeypatch.setattr(indicators, "_PAIRED_MAX", 0)
    assert _sweeps(move, model, data, state, 4, 6) == one
    assert n_one >= 6 and calls.count(True) < n_one  # the paired call, then per block


@pytest.mark.parametrize("n_cols", [2, 5])
def test_gaussian_draw_kernels_are_their_oracles(n_cols):
    """core/mvn_kernels.py against the scipy LAPACK draws of the 2-D scan: the same draws from the
    same seed, the same log densities, dense and low-rank, drawn and at a given value."""
    from bnptree.core.mvn_kernels import mvn_draw, mvn_draw_lowrank
    from bnptree.models.stick2d.scan import mvn_draw_logpdf, mvn_draw_logpdf_lowrank

    rng = np.random.default_rng(n_cols)
    n = 9
    W = 0.15 * rng.normal(size=(n, n_cols))
    D = rng.uniform(1.0, 2.0, n)  # diag(D) - W W^T positive definite
    h = rng.normal(size=n)
    Lam = np.diag(D) - W @ W.T
    for has_target in (False, True):
        value = rng.normal(size=n)
        a, la = mvn_draw(h, Lam, np.random.default_rng(1), has_target, value)
        b, lb = mvn_draw_logpdf(h, Lam, np.random.default_rng(1),
                                value if has_target else None, n_dims=1)
        np.testing.assert_allclose(a, b.ravel(), rtol=1e-12, atol=1e-12)
        assert la == pytest.approx(lb, rel=1e-12)
        a, la = mvn_draw_lowrank(h, D, W, np.random.default_rng(2), has_target, value)
        b, lb = mvn_draw_logpdf_lowrank(h, D, W, np.random.default_rng(2),
                                        value if has_target else None, n_dims=1)
        np.testing.assert_allclose(a, b.ravel(), rtol=1e-12, atol=1e-12)
        assert la == pytest.approx(lb, rel=1e-12)
    with pytest.raises(np.linalg.LinAlgError):
        mvn_draw(h, -Lam, np.random.default_rng(1), False, h)


@pytest.mark.parametrize("case", range(6))
@pytest.mark.parametrize("move, field", [(bnptree.moves.LocalPositions, "y"),
                                         (bnptree.moves.Translations, "T"),
                                         (bnptree.moves.NoisePrecisions, "s_x"),
                                         (bnptree.moves.VerticalPrecisions, "s_yv"),
                                         (bnptree.moves.JointPrecisions, "s_T"),
                                         (bnptree.moves.LengthPrecisions, "s_yh")])
def test_parameter_update_kernels_are_their_oracles(case, move, field):
    """The compiled moves of y, T, s_x, s_yv and s_T and the compiled slice update of log s_yh
    give the numpy code's draws from the same seed (the last case: a node with no markers,
    only a child)."""
    model, state, data, _ = _scan_cases()[min(case, 3)]
    if case == 5:
        state = state.replace(indicators=np.where(np.arange(12) == 7, 5, state.indicators))
    m = move()

    def run():
        new, info = m.step(state, model, data, np.random.default_rng(case))
        return new, info.counts, getattr(m, "last_evaluations", None)

    (a, ca, ea), (b, cb, eb) = _both(run)
    for f in ("y", "T", "s_x", "s_yv", "s_T", "s_yh"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=1e-10, atol=1e-12)
    assert ca == cb and ea == eb
    assert not np.allclose(getattr(a, field), getattr(state, field))  # the move moved it
