"""How split-merge picks its pair (bnptree.engine.pairs, docs/moves.md): the informed
chooser's distribution, its draws, its independence of units, and bad options. The Geweke
tests of the moves with informed pairs are in test_structure_moves.py."""

import pickle

import numpy as np
import pytest
from scipy import stats

from bnptree import moves
from bnptree.data import articulated_arm, occlude
from bnptree.engine.pairs import InformedPairs, UniformPairs, dissimilarity, pair_choice
from bnptree.models import PointData


def test_dissimilarity_is_zero_for_a_rigid_pair_and_the_spread_of_the_distance():
    # markers 0 and 1 keep their distance (a rigid pair), marker 2 swings about marker 0
    t = np.linspace(0.0, 1.5, 7)
    x = np.zeros((3, 7, 2))
    x[1] = [3.0, 4.0]
    x[2, :, 0], x[2, :, 1] = 2.0 * np.cos(t), np.sin(t)
    data = articulated_arm()[0].__class__(x)
    s = dissimilarity(data)
    np.testing.assert_allclose(s, s.T)
    np.testing.assert_allclose(np.diag(s), 0.0)
    assert s[0, 1] == pytest.approx(0.0, abs=1e-12)
    d02 = np.hypot(2.0 * np.cos(t), np.sin(t))
    assert s[0, 2] == pytest.approx(np.std(d02), rel=1e-12)
    points = PointData(np.array([[0.0, 0.0], [3.0, 4.0]]))
    np.testing.assert_allclose(dissimilarity(points), [[0.0, 5.0], [5.0, 0.0]])


def test_informed_pairs_favour_partners_on_the_same_stick_and_across_sticks():
    data, truth = articulated_arm()
    p = InformedPairs().probabilities(data)
    np.testing.assert_allclose(p.sum(axis=1), 1.0)
    assert np.all(np.diag(p) == 0) and np.all(p >= 0)
    c = truth.indicators
    off = ~np.eye(c.size, dtype=bool)
    same = (c[:, None] == c[None, :]) & off
    uniform = same.sum(axis=1) / (c.size - 1)
    # the mixture puts more mass on a datum's own stick than uniform picks
    assert np.all((p * same).sum(axis=1) > uniform + 0.05)
    # the like-moving component most of it, the unlike-moving one more than uniform on the
    # farthest stick (the base stick's data and the tip's)
    like = InformedPairs(0.0, 0.0, 1.0).probabilities(data)
    on_own = (like * same).sum(axis=1)
    assert np.all(on_own > 0.6) and np.median(on_own) > 0.8  # (less at the joints)
    unlike = InformedPairs(0.0, 1.0, 0.0).probabilities(data)
    far = np.abs(c[:, None] - c[None, :]) == 3
    ends = np.isin(c, (1, 4))
    assert np.all((unlike * far).sum(axis=1)[ends] > 1.3 * far.sum(axis=1)[ends] / (c.size - 1))


def test_informed_pairs_do_not_depend_on_the_units_and_take_gaps():
    data, _ = articulated_arm()
    cls = data.__class__
    p1 = InformedPairs().probabilities(cls(data.positions))
    p2 = InformedPairs().probabilities(cls(1000.0 * data.positions + 7.0))
    np.testing.assert_allclose(p1, p2, rtol=1e-9, atol=1e-12)
    gappy = occlude(data, 0.3)
    p = InformedPairs().probabilities(gappy)
    assert np.all(np.isfinite(p)) and np.allclose(p.sum(axis=1), 1.0)


def test_informed_draws_follow_the_probabilities():
    data, _ = articulated_arm()
    chooser = InformedPairs(uniform=0.2, unlike=0.3, like=0.5)
    p = chooser.probabilities(data)
    rng = np.random.default_rng(1)
    n = 40_000
    counts = np.zeros_like(p)
    for _ in range(n):
        i, j = chooser.draw(data, 32, rng)
        counts[i, j] += 1
    assert np.all(counts[np.eye(32, dtype=bool)] == 0)
    expected = n / 32 * p
    keep = expected > 0
    chi2 = float(np.sum((counts[keep] - expected[keep]) ** 2 / expected[keep]))
    dof = keep.sum() - 32
    assert stats.chi2.sf(chi2, dof) > 1e-3
    # the same check rejects the draws as those of a mixture with a different weight
    wrong = InformedPairs(uniform=0.4, unlike=0.3, like=0.3).probabilities(data)
    chi2_w = float(np.sum((counts[keep] - n / 32 * wrong[keep]) ** 2 / (n / 32 * wrong[keep])))
    assert stats.chi2.sf(chi2_w, dof) < 1e-6


def test_uniform_pairs_are_one_choice_without_replacement():
    a, b = np.random.default_rng(4), np.random.default_rng(4)
    for _ in range(50):
        assert UniformPairs().draw(None, 9, a) == tuple(int(v) for v in
                                                        b.choice(9, 2, replace=False))


def test_pair_options_are_checked_and_the_cache_is_not_pickled():
    with pytest.raises(ValueError, match="pairs must be one of"):
        moves.SplitMerge(pairs="nearest")
    with pytest.raises(ValueError, match="pairs must be one of"):
        moves.NeighbourSplitMerge(pairs=3)
    with pytest.raises(ValueError, match="mixture weights"):
        InformedPairs(uniform=-1.0)
    with pytest.raises(ValueError, match="mixture weights"):
        InformedPairs(0.0, 0.0, 0.0)
    assert isinstance(pair_choice("informed"), InformedPairs)
    move = moves.SplitMerge(pairs="informed")
    assert "InformedPairs" in repr(move) and "pairs" not in repr(moves.SplitMerge())
    data, _ = articulated_arm()
    move.pairs.draw(data, 32, np.random.default_rng(0))
    again = pickle.loads(pickle.dumps(move))
    assert again.pairs._cdf is None
    np.testing.assert_allclose(again.pairs.weights, move.pairs.weights)
    with pytest.raises(ValueError, match="the data hold 32 points, the state 5"):
        InformedPairs().draw(data, 5, np.random.default_rng(0))
