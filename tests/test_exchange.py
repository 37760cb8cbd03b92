"""Replica exchange: the swap's ratio is the tempering identity, and the cold chain with
swaps targets the untempered posterior."""

import numpy as np
import pytest
from scipy.stats import norm
from trace_checks import same

import bnptree
from bnptree import StickFigureModel
from bnptree.engine.exchange import geometric_ladder, swap_log_ratio, swap_step
from bnptree.models.stick2d import stick_lengths

MODEL = StickFigureModel.paper(growth=2.0, scale_prior=(20.0, 20.0), anchor_sd=1.5)


def _untempered(model, state, beta):
    """log p(x | y, phi) of the state in untempered coordinates (s = s_x / beta): the
    untempered per-marker terms without the local positions' prior p(y | phi)."""
    s, _ = model.retemper(state, 1.0 / beta)
    k = s.indicators
    L = stick_lengths(s.s_yh)
    ly = (norm.logpdf(s.y[:, 0], 0.5 * L[k], 1 / np.sqrt(s.s_yh[k]))
          + norm.logpdf(s.y[:, 1], 0.0, 1 / np.sqrt(s.s_yv[k])))
    return float(np.sum(MODEL.log_lik_data(s, DATA) - ly))


STATE, DATA = MODEL.sample_prior(5, 3, np.random.default_rng(0))


def test_the_swap_ratio_is_the_tempering_identity():
    ladder = geometric_ladder(MODEL, 3, 0.3)
    rng = np.random.default_rng(1)
    for _ in range(5):
        a = MODEL.sample_prior(5, 3, rng)[0]
        b = MODEL.sample_prior(5, 3, rng)[0]
        ai, _ = MODEL.retemper(a, ladder.betas[1])
        bj, _ = MODEL.retemper(b, ladder.betas[2])
        log_r, a2, b2 = swap_log_ratio(ladder, 1, 2, ai, bj, DATA)
        la = _untempered(MODEL, ai, ladder.betas[1])
        lb = _untempered(MODEL, bj, ladder.betas[2])
        want = (ladder.betas[1] - ladder.betas[2]) * (lb - la)
        assert log_r == pytest.approx(want, abs=1e-8)
        np.testing.assert_allclose(a2.s_x[1:], ai.s_x[1:] * ladder.betas[2] / ladder.betas[1])


def test_swap_step_counts_and_bad_ladders():
    ladder = geometric_ladder(MODEL, 4, 0.5)
    states = [MODEL.retemper(STATE, b)[0] for b in ladder.betas]
    new, info = swap_step(ladder, states, DATA, np.random.default_rng(0), parity=1)
    assert info.proposed.tolist() == [0, 1, 0] and len(new) == 4
    with pytest.raises(ValueError, match="2 rungs"):
        geometric_ladder(MODEL, 1, 0.5)
    with pytest.raises(ValueError, match="beta_min"):
        geometric_ladder(MODEL, 3, 1.5)


class WithoutJacobian(type(MODEL)):
    """A mutant: the re-tempering map's Jacobian left out."""

    def retemper(self, state, factor):
        return super().retemper(state, factor)[0], 0.0

    def tempered(self, beta):
        m = super().tempered(beta)
        return WithoutJacobian(m.hyper, missing=m.missing)


def test_the_identity_catches_a_swap_without_the_jacobian():
    mutant = WithoutJacobian(MODEL.hyper)
    ladder = geometric_ladder(mutant, 3, 0.3)
    rng = np.random.default_rng(2)
    off = []
    for _ in range(6):
        a, b = MODEL.sample_prior(5, 3, rng)[0], MODEL.sample_prior(5, 3, rng)[0]
        ai, bj = MODEL.retemper(a, ladder.betas[1])[0], MODEL.retemper(b, ladder.betas[2])[0]
        log_r = swap_log_ratio(ladder, 1, 2, ai, bj, DATA)[0]
        want = (ladder.betas[1] - ladder.betas[2]) * (
            _untempered(MODEL, bj, ladder.betas[2]) - _untempered(MODEL, ai, ladder.betas[1]))
        off.append((a.n_nodes != b.n_nodes, abs(log_r - want) > 1e-6))
    # wrong exactly when the two states have different numbers of sticks
    assert any(k for k, _ in off) and all(k == w for k, w in off), off


def _trace_run(ladder, **kw):
    args = dict(draws=12, tune=4, chains=2, seed=3, progress=False, ladder=ladder)
    args.update(kw)
    return bnptree.sample(MODEL, DATA, **args)


def test_sampling_with_a_ladder_records_the_cold_rung_and_resumes_exactly(tmp_path):
    ladder = geometric_ladder(MODEL, 3, 0.4)
    full = _trace_run(ladder)
    rates = full.acceptance_rates()
    assert {"exchange.0-1", "exchange.1-2"} <= set(rates), rates
    # the cold rung is the model's own: its states have untempered noise precisions
    plain = _trace_run(None)
    assert full.n_draws == plain.n_draws == 12
    store = str(tmp_path / "run")
    part = _trace_run(ladder, draws=5, checkpoint=store, checkpoint_every=2)
    assert part.n_draws == 5
    resumed = bnptree.resume(store, draws=12, progress=False)
    same(full, resumed)
    with pytest.raises(ValueError, match="Ladder built for this model"):
        _trace_run(geometric_ladder(StickFigureModel.paper(), 3, 0.4))


def _batch_mean(x, n_batches=20):
    """Mean of (chains, draws) values and its standard error by batch means."""
    c, d = x.shape
    b = x[:, : d // n_batches * n_batches].reshape(c, n_batches, -1).mean(-1).ravel()
    return b.mean(), b.std(ddof=1) / np.sqrt(b.size)


def _cold_marginals(model, ladder, kernel, seed):
    tr = bnptree.sample(model, DATA, kernel=kernel, draws=3000, tune=200, chains=4,
                        seed=seed, progress=False, ladder=ladder)
    K = np.asarray(tr.posterior["n_sticks"]).astype(float)
    return {f"P(K = {k})": (K == k).astype(float) for k in (1, 2, 3)} | {"E K": K}


@pytest.mark.slow
def test_the_cold_rung_samples_the_posterior_and_a_swap_without_jacobian_does_not():
    # the number of sticks under plain chains against the cold rung of a three-rung ladder
    # (batch-means z-scores); the mutant's swaps are biased toward moving states with more
    # sticks to the hot rungs, and its cold rung keeps too few
    kernel = bnptree.Sequence(bnptree.moves.GibbsIndicators(), *MODEL.parameter_moves())
    plain = _cold_marginals(MODEL, None, kernel, 0)

    def worst(model):
        cold = _cold_marginals(model, geometric_ladder(model, 3, 0.3), kernel, 1)
        z = []
        for k in plain:
            (m1, e1), (m2, e2) = _batch_mean(plain[k]), _batch_mean(cold[k])
            z.append(abs(m2 - m1) / np.hypot(e1, e2))
        return max(z)

    assert worst(MODEL) < 3.0
    assert worst(WithoutJacobian(MODEL.hyper)) > 4.0
