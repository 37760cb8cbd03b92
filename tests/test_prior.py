"""The tree prior: exact enumeration, sampler frequencies, Gibbs weights, growth update."""

import itertools
import math
from collections import defaultdict
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate, stats

from bnptree import TreePrior
from bnptree.core.prior import growth_log_posterior
from bnptree.core.tree import canonical_form, validate
from bnptree.diagnostics import batch_means_se


def enumerate_sequential(n: int, lam: Fraction) -> dict:
    """Exact distribution of the paper's sequential process (section 2.2.1), up to labels.

    Every generation path (node choice for each datum, parent choice for each new node) is
    followed with rational probabilities, then every permutation of the data (prob 1/n!).
    """
    paths = []

    def rec(i, parents, c, counts, prob):
        if i == n:
            paths.append((tuple(parents), tuple(c), prob))
            return
        denom = lam + i
        for k in range(1, len(parents)):
            counts[k] += 1
            rec(i + 1, parents, c + [k], counts, prob * Fraction(counts[k] - 1) / denom)
            counts[k] -= 1
        K = len(parents) - 1
        for p in range(K + 1):
            rec(i + 1, parents + [p], c + [K + 1], counts + [1],
                prob * lam / denom / (K + 1))

    rec(0, [-1], [], [0], Fraction(1))
    perms = list(itertools.permutations(range(n)))
    out = defaultdict(Fraction)
    for parents, c, prob in paths:
        share = prob / len(perms)
        for perm in perms:
            out[canonical_form(parents, [c[j] for j in perm])] += share
    return out


def state_from_canonical(form):
    """Build (parents, indicators) from a canonical form."""
    of_datum, parent_names = form
    names = sorted(set(of_datum))
    label = {-1: 0, **{nm: j + 1 for j, nm in enumerate(names)}}
    parents = [-1] + [label[pn] for pn in parent_names]
    return np.array(parents), np.array([label[v] for v in of_datum])


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("lam", [Fraction(1), Fraction(3, 2)])
def test_log_prob_matches_exact_enumeration(n, lam):
    exact = enumerate_sequential(n, lam)
    assert sum(exact.values()) == 1
    prior = TreePrior(float(lam))
    total = 0.0
    for form, prob in exact.items():
        parents, c = state_from_canonical(form)
        assert canonical_form(parents, c) == form
        p = math.exp(prior.log_prob(parents, c))
        assert p == pytest.approx(float(prob), rel=1e-12, abs=0)
        total += p
    assert total == pytest.approx(1.0, abs=1e-12)
    if n == 3:
        assert len(exact) == 26
    if n == 5:
        assert len(exact) == 2992


def test_log_prob_is_label_invariant(rng):
    prior = TreePrior(0.7)
    for _ in range(20):
        parents, c = prior.sample(12, rng)
        K = parents.size - 1
        perm = np.concatenate([[0], rng.permutation(K) + 1])  # new label of old node
        newp = np.full(K + 1, -1)
        newp[perm[1:]] = perm[parents[1:]]
        assert prior.log_prob(newp, perm[c]) == pytest.approx(prior.log_prob(parents, c))


def test_sampler_frequencies_match_log_prob_for_three_data():
    prior = TreePrior(1.3)
    exact = enumerate_sequential(3, Fraction(13, 10))
    forms = sorted(exact)
    index = {f: j for j, f in enumerate(forms)}
    rng = np.random.default_rng(2024)
    n_draws = 100_000
    counts = np.zeros(len(forms))
    for _ in range(n_draws):
        parents, c = prior.sample(3, rng)
        counts[index[canonical_form(parents, c)]] += 1
    expected = np.array(
        [math.exp(prior.log_prob(*state_from_canonical(f))) for f in forms]
    ) * n_draws
    chi2, pval = stats.chisquare(counts, expected)
    assert len(forms) == 26
    assert pval > 1e-3, (chi2, pval)


def test_expected_number_of_nodes_for_fifty_data():
    lam, n = 2.0, 50
    prior = TreePrior(lam)
    rng = np.random.default_rng(7)
    K = np.array([prior.sample(n, rng)[0].size - 1 for _ in range(4000)])
    i = np.arange(n)
    mean = np.sum(lam / (lam + i))
    var = np.sum(lam * i / (lam + i) ** 2)
    z = (K.mean() - mean) / np.sqrt(var / K.size)
    assert abs(z) < 4, z


def test_sampler_output_is_a_valid_tree_in_creation_order(rng):
    prior = TreePrior(3.0)
    for n in [1, 2, 10, 100]:
        parents, c = prior.sample(n, rng)
        validate(parents, c)
        assert np.all(parents[1:] < np.arange(1, parents.size))
        assert c.size == n


def _options(gw, c, i):
    """All states reachable by moving datum i, with their prior weights."""
    K = gw.parents.size - 1
    c = c.copy()
    if gw.removed is not None:
        c[c > gw.removed] -= 1
    out = []
    for k in range(1, K + 1):
        if np.isfinite(gw.existing[k]):
            ck = c.copy()
            ck[i] = k
            out.append((gw.parents, ck, gw.existing[k]))
    for p in range(K + 1):
        if np.isfinite(gw.new[p]):
            ck = c.copy()
            ck[i] = K + 1
            out.append((np.append(gw.parents, p), ck, gw.new[p]))
    return out


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 14),
       lam=st.floats(0.05, 20.0), frac=st.floats(0, 1, exclude_max=True))
def test_gibbs_weights_are_ratios_of_log_prob(seed, n, lam, frac):
    rng = np.random.default_rng(seed)
    prior = TreePrior(lam)
    parents, c = prior.sample(n, rng)
    i = int(frac * n)
    gw = prior.gibbs_weights(parents, c, i)
    k = c[i]
    internal_singleton = np.sum(c == k) == 1 and np.any(parents == k)
    assert gw.fixed == internal_singleton
    if gw.fixed:
        # every other assignment would leave an empty internal node: not a valid state
        assert np.isfinite(gw.existing).sum() == 1 and gw.existing[k] == 0
        assert not np.isfinite(gw.new).any()
        for other in range(1, parents.size):
            if other != k:
                bad = c.copy()
                bad[i] = other
                with pytest.raises(ValueError):
                    prior.log_prob(parents, bad)
        return
    options = _options(gw, c, i)
    offsets = [prior.log_prob(p, ck) - w for p, ck, w in options]
    np.testing.assert_allclose(offsets, offsets[0], rtol=0, atol=1e-9)
    # the current state is among the options
    current = canonical_form(parents, c)
    assert any(canonical_form(p, ck) == current for p, ck, _ in options)


def test_gibbs_weights_closed_forms_on_a_chain():
    # root - 1 - 2, with counts n1 = 2, n2 = 1 (datum 0 is removed from node 1)
    prior = TreePrior(0.5)
    parents = np.array([-1, 0, 1])
    c = np.array([1, 1, 1, 2])
    gw = prior.gibbs_weights(parents, c, 0)
    # counts without datum 0: n1 = 2, n2 = 1; N1 = 3, N2 = 1
    np.testing.assert_allclose(np.exp(gw.existing[1:]), [3 * 3 / 4, 2 * 1 / 2 * 3 / 4])
    np.testing.assert_allclose(np.exp(gw.new), [0.5 / 3, 0.5 / 3 * 3 / 4, 0.5 / 3 * 3 / 4 * 1 / 2])


def growth_posterior_expectations(K, n, a, b):
    """E[lambda], E[lambda^2] and P(lambda < 2) under p(lambda | K), by quadrature."""
    ref = growth_log_posterior(3.0, K, n, a, b)

    def dens(x):
        return np.exp(growth_log_posterior(x, K, n, a, b) - ref)

    Z = integrate.quad(dens, 0, np.inf, limit=200)[0]
    mean = integrate.quad(lambda x: x * dens(x), 0, np.inf, limit=200)[0] / Z
    second = integrate.quad(lambda x: x * x * dens(x), 0, np.inf, limit=200)[0] / Z
    below_two = integrate.quad(dens, 0, 2.0, limit=200)[0] / Z
    return mean, second, below_two


def test_escobar_west_leaves_growth_posterior_invariant():
    a, b, K, n = 2.0, 0.5, 5, 40
    prior = TreePrior(1.0)
    rng = np.random.default_rng(11)
    lam = 1.0
    draws = np.empty(40_000)
    for t in range(draws.size):
        lam = prior.update_growth(K, n, rng, a, b, growth=lam)
        draws[t] = lam
    mean, second, median_cdf = growth_posterior_expectations(K, n, a, b)
    stats_ = np.column_stack([draws, draws**2, draws < 2.0])
    se = batch_means_se(stats_)
    z = (stats_.mean(axis=0) - [mean, second, median_cdf]) / se
    assert np.all(np.abs(z) < 4), z


def test_escobar_west_mutant_is_caught():
    # dropping the mixture (always shape a + K) biases lambda upwards: the check must see it
    a, b, K, n = 2.0, 0.5, 5, 40
    rng = np.random.default_rng(11)
    lam = 1.0
    draws = np.empty(20_000)
    for t in range(draws.size):
        eta = rng.beta(lam + 1.0, n)
        lam = rng.gamma(a + K, 1.0 / (b - np.log(eta)))
        draws[t] = lam
    mean = growth_posterior_expectations(K, n, a, b)[0]
    z = (draws.mean() - mean) / batch_means_se(draws)
    assert abs(z) > 4


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="growth"):
        TreePrior(0.0)
    with pytest.raises(ValueError, match="growth"):
        TreePrior(float("nan"))
    prior = TreePrior(1.0)
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="n_data"):
        prior.sample(0, rng)
    with pytest.raises(ValueError, match="Generator"):
        prior.sample(3, 42)
    with pytest.raises(ValueError, match="holds no data"):
        prior.log_prob([-1, 0, 0], [1, 1])
    with pytest.raises(ValueError, match="cycle"):
        prior.log_prob([-1, 2, 1], [1, 2])
    with pytest.raises(ValueError, match="a > 0"):
        prior.update_growth(2, 5, rng, -1.0, 1.0)
    with pytest.raises(ValueError, match="K must"):
        prior.update_growth(6, 5, rng, 1.0, 1.0)
    with pytest.raises(ValueError, match="datum"):
        prior.gibbs_weights([-1, 0], [1, 1], 5)


def test_reduced_weights_fast_path_equals_the_path_factor_definition():
    # the vectorised (ancestor-matrix) weights against the definition of docs/model.md section 1
    from bnptree.core import tree as T

    rng = np.random.default_rng(5)
    prior = TreePrior(1.7)
    for _ in range(200):
        parents, c = prior.sample(int(rng.integers(1, 15)), rng)
        counts = T.node_counts(c, parents.size)
        alive = np.ones(parents.size, dtype=bool)
        leaves = [k for k in range(1, parents.size) if not np.any(parents == k)]
        if leaves and rng.random() < 0.3:  # an empty leaf, as during a Gibbs sweep
            dead = int(rng.choice(leaves))
            counts[dead], alive[dead] = 0, False
        existing, new = prior.reduced_weights(parents, counts, alive)
        N = T.subtree_sizes(parents, counts)
        logA = prior.path_factors(parents, N)
        K = alive.sum() - 1
        for k in range(parents.size):
            if not alive[k]:
                assert existing[k] == -np.inf and new[k] == -np.inf
                continue
            assert new[k] == pytest.approx(np.log(1.7) - np.log(K + 1) + logA[k], abs=1e-12)
            if k:
                want = np.log(counts[k] + 1) + np.log(N[k] / (N[k] + 1)) + logA[parents[k]]
                assert existing[k] == pytest.approx(want, abs=1e-12)
