"""Exact maths of the UOR metric on arrays small enough to check by eye."""

import itertools

import numpy as np
import pytest
from scipy import stats

from robench import metrics


def test_preference_values():
    assert metrics.preference(0.0, 0) == 1.0
    assert metrics.preference(0.5, 1) == pytest.approx(1.0)  # 2 * 0.5
    assert metrics.preference(0.5, 3) == pytest.approx(4 * 0.125)
    assert metrics.preference(1.0, 2) == 0.0
    with pytest.raises(ValueError, match="k must be"):
        metrics.preference(0.5, -1)


def test_rank_weights_by_hand():
    # Equal masses, k = 1: w_j = (2(n - j) + 1) / n^2  ->  n = 3: 5/9, 3/9, 1/9
    np.testing.assert_allclose(metrics.rank_weights(np.ones(3), 1), [5 / 9, 3 / 9, 1 / 9])
    # k = 0: the weights are the (normalised) masses.
    np.testing.assert_allclose(metrics.rank_weights(np.array([1, 3]), 0), [0.25, 0.75])
    # Unequal masses, k = 2: (1 - M_{j-1})^3 - (1 - M_j)^3 with M = 0.5, 0.75, 1.
    np.testing.assert_allclose(
        metrics.rank_weights(np.array([0.5, 0.25, 0.25]), 2), [1 - 0.125, 0.125 - 1 / 64, 1 / 64]
    )


def test_ess_of_rank_weights_by_hand_and_in_the_limit():
    """The concentration the UOR diagnostics report is the rule's own: with n equal masses
    the weights 5/9, 3/9, 1/9 (n = 3, k = 1) have Σw² = 35/81, an ESS of 81/35 episodes, a
    fraction 27/35. As n grows the fraction tends to 1/∫W_k² = (2k+1)/(k+1)², whatever the
    round size: 3/4 at k = 1, 43/484 ≈ 0.089 at k = 21 (about 9 episodes of 100)."""
    d = metrics.weight_diagnostics(metrics.rank_weights(np.ones(3), 1))
    assert d["ess"] == pytest.approx(27 / 35, rel=1e-12)
    assert d["max_weight_share"] == pytest.approx(5 / 9, rel=1e-12)
    for k in (1, 3, 21):
        d = metrics.weight_diagnostics(metrics.rank_weights(np.ones(20_000), k))
        assert d["ess"] == pytest.approx((2 * k + 1) / (k + 1) ** 2, rel=1e-3)


def test_uor_k0_is_mean_and_k1_by_hand():
    r = np.array([3.0, 1.0, 2.0])
    assert metrics.uor(r, 0) == pytest.approx(2.0)
    # sorted 1, 2, 3 with weights 5/9, 3/9, 1/9
    assert metrics.uor(r, 1) == pytest.approx((5 + 6 + 3) / 9)


def test_uor_masses_respected():
    r = np.array([10.0, 0.0])
    assert metrics.uor(r, 0, masses=np.array([0.9, 0.1])) == pytest.approx(9.0)
    # k = 1: worst (0.0, mass 0.1) gets 1 - 0.9^2 = 0.19; best gets 0.81.
    assert metrics.uor(r, 1, masses=np.array([0.9, 0.1])) == pytest.approx(8.1)
    # masses need not be normalised
    assert metrics.uor(r, 1, masses=np.array([9.0, 1.0])) == pytest.approx(8.1)


def test_uor_large_k_tends_to_minimum():
    r = np.array([5.0, -2.0, 7.0, 3.0])
    assert metrics.uor(r, 2000) == pytest.approx(-2.0, abs=1e-6)
    values = [metrics.uor(r, k) for k in (0, 1, 5, 21, 100)]
    assert all(a >= b for a, b in itertools.pairwise(values))  # more cautious, never higher


def test_uor_does_not_depend_on_order_of_ties():
    r = np.array([1.0, 1.0, 4.0, 2.0])
    m = np.array([0.1, 0.4, 0.3, 0.2])
    base = metrics.uor(r, 3, masses=m)
    for perm in ([1, 0, 2, 3], [3, 2, 1, 0], [2, 1, 3, 0]):
        assert metrics.uor(r[perm], 3, masses=m[perm]) == base  # exactly, not approximately
    # by hand: ties {1.0} mass 0.5 -> 1 - 0.5^4; 2.0 (mass .2): 0.5^4 - 0.3^4; 4.0: 0.3^4
    expected = 1.0 * (1 - 0.5**4) + 2.0 * (0.5**4 - 0.3**4) + 4.0 * 0.3**4
    assert base == pytest.approx(expected)


@pytest.mark.parametrize("k", [1, 3])
def test_uor_is_expected_minimum_of_k_plus_1_draws(k):
    rng = np.random.default_rng(0)
    returns = rng.normal(size=50)
    draws = rng.integers(0, 50, size=(200_000, k + 1))
    mc = returns[draws].min(axis=1).mean()
    assert metrics.uor(returns, k) == pytest.approx(mc, abs=0.01)


def test_worst_fraction():
    r = np.arange(100.0)[::-1]
    assert metrics.worst_fraction(r, 0.1) == pytest.approx(4.5)  # mean of 0..9
    assert metrics.worst_fraction(np.array([4.0, 1.0, 3.0, 2.0]), 0.5) == pytest.approx(1.5)
    # 0.3 of 4 equal masses: all of the worst (0.25) and a fifth of the next (0.05/0.3)
    v = metrics.worst_fraction(np.array([4.0, 1.0, 3.0, 2.0]), 0.3)
    assert v == pytest.approx((0.25 * 1 + 0.05 * 2) / 0.3)
    assert metrics.worst_fraction(r, 1.0) == pytest.approx(r.mean())


def test_iqm_matches_scipy():
    x = np.array([9.0, 1.0, 3.0, 100.0, 4.0, 5.0, -50.0, 6.0])
    assert metrics.iqm(x) == pytest.approx(stats.trim_mean(x, 0.25))
    assert metrics.iqm(x) == pytest.approx(np.mean([3.0, 4.0, 5.0, 6.0]))


def test_bootstrap_ci_reproducible_and_covers():
    scores = np.random.default_rng(1).normal(10, 1, size=(6, 3))
    a = metrics.bootstrap_ci(scores, rng=np.random.default_rng(7), n_resamples=500)
    b = metrics.bootstrap_ci(scores, rng=np.random.default_rng(7), n_resamples=500)
    assert a == b
    point, low, high = a
    assert low <= point <= high
    assert point == pytest.approx(metrics.iqm(scores))
    # constant scores give a degenerate interval
    assert metrics.bootstrap_ci(np.ones(5), rng=np.random.default_rng(0)) == (1.0, 1.0, 1.0)


def test_probability_of_improvement_by_hand():
    # pairs (x > y): 3>1, 3>2, 2>1, 2=2 (half), 1=1 (half) -> (4 + 1) / 9 ... count precisely:
    x, y = np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.0, 4.0])
    # x=1: vs 1 tie(.5); x=2: >1, tie 2 (.5); x=3: >1, >2  -> 0.5 + 1.5 + 2 = 4 of 9
    assert metrics.probability_of_improvement(x, y) == pytest.approx(4 / 9)
    assert metrics.probability_of_improvement(y, y) == pytest.approx(0.5)


def test_weight_diagnostics_by_hand():
    d = metrics.weight_diagnostics([1.0, 1.0, 1.0, 1.0])
    assert d == {"kept_fraction": 1.0, "ess": 1.0, "max_weight_share": 0.25}
    # EPOpt-like: 2 of 8 kept with equal weight -> ESS (2)²/2 / 8 = 1/4, share 1/2
    d = metrics.weight_diagnostics([0, 1, 0, 0, 1, 0, 0, 0])
    assert d == {"kept_fraction": 0.25, "ess": 0.25, "max_weight_share": 0.5}
    # weights 3, 1: ESS (4)² / 10 / 2 = 0.8, share 3/4
    d = metrics.weight_diagnostics([3.0, 1.0])
    assert d["ess"] == pytest.approx(0.8) and d["max_weight_share"] == 0.75
    with pytest.raises(ValueError, match="not all zero"):
        metrics.weight_diagnostics([0.0, 0.0])
