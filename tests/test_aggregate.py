"""Aggregate statistics across tasks (robench.stats.aggregate, issue 15): every number by hand, the
bootstrap against its exact distribution, and the figures that draw them."""

import itertools
import re
from collections import Counter
from pathlib import Path

import matplotlib.image
import numpy as np
import pandas as pd
import pytest
from scipy import stats

from robench import metrics
from robench.report.plots import (
    plot_aggregate_intervals,
    plot_performance_profile,
    plot_probability_of_improvement,
)
from robench.stats import aggregate as ag

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ROOT / "docs" / "aggregate.md"

# ----------------------------------------------------------------------------- normalisation


def test_normalize_scores_by_hand():
    scores = {"hopper": [750.0, 1000.0, 1250.0], "walker2d": [0.0, 5.0]}
    out = ag.normalize_scores(
        scores, {"hopper": 500.0, "walker2d": -5.0}, {"hopper": 1500.0, "walker2d": 5.0}
    )
    assert list(out) == ["hopper", "walker2d"]
    np.testing.assert_allclose(out["hopper"], [0.25, 0.5, 0.75])
    np.testing.assert_allclose(out["walker2d"], [0.5, 1.0])
    # one reference for every task
    np.testing.assert_allclose(ag.normalize_scores({"a": [2.0, 4.0]}, 2.0, 6.0)["a"], [0.0, 0.5])


@pytest.mark.parametrize(
    ("low", "high", "message"),
    [
        (
            {"hopper": 1.0, "walker2d": 1.0},
            {"hopper": 2.0, "walker2d": 1.0},
            "'walker2d'.*equal.*divide by zero",
        ),
        (
            {"hopper": 1.0, "walker2d": 3.0},
            {"hopper": 2.0, "walker2d": 1.0},
            "'walker2d'.*must be above",
        ),
        ({"hopper": 1.0}, {"hopper": 2.0, "walker2d": 2.0}, "no low reference for task 'walker2d'"),
        (
            {"hopper": 1.0, "walker2d": 0.0},
            {"hopper": 2.0, "walker2d": np.nan},
            "high reference of task 'walker2d' is nan",
        ),
        ({"hopper": 1.0, "walker2d": -np.inf}, 2.0, "low reference of task 'walker2d' is -inf"),
        (
            {"hopper": 1.0, "walker2d": "DR-G"},
            2.0,
            "low reference of task 'walker2d' must be a number",
        ),
    ],
)
def test_normalize_scores_names_the_bad_task(low, high, message):
    with pytest.raises(ValueError, match=message):
        ag.normalize_scores({"hopper": [1.0], "walker2d": [1.0]}, low, high)


def test_bad_scores_are_named():
    with pytest.raises(ValueError, match="task 'walker2d' has a non-finite score"):
        ag.normalize_scores({"hopper": [1.0], "walker2d": [np.nan]}, 0.0, 1.0)
    with pytest.raises(ValueError, match="task 'hopper' has no runs"):
        ag.aggregate_mean({"hopper": []})
    with pytest.raises(ValueError, match="task 'hopper' must hold a 1-D array"):
        ag.aggregate_iqm({"hopper": np.ones((2, 2))})
    with pytest.raises(ValueError, match="no tasks"):
        ag.aggregate_iqm({})
    with pytest.raises(TypeError, match="mapping task"):
        ag.aggregate_iqm(np.ones((3, 2)))


# ----------------------------------------------------------------------------- IQM and mean


def test_iqm_of_eight_values():
    x = np.array([9.0, 1.0, 3.0, 100.0, 4.0, 5.0, -50.0, 6.0])
    # sorted: -50 1 | 3 4 5 6 | 9 100: two cut from each end
    assert metrics.iqm(x) == 4.5
    assert ag.aggregate_iqm({"a": x}) == pytest.approx(4.5)
    assert stats.trim_mean(x, 0.25) == 4.5


def test_iqm_of_ten_values_cuts_whole_values_as_scipy():
    # 0.25 * 10 = 2.5: scipy (and rliable) cut int(2.5) = 2 from each end and average the
    # middle 6, with no fractional weight on the 3rd and 8th values
    x = np.array([13.0, 0.0, 1.0, 8.0, 1.0, 2.0, 3.0, 0.0, 5.0, 1.0])
    expected = (1 + 1 + 1 + 2 + 3 + 5) / 6
    assert stats.trim_mean(x, 0.25) == pytest.approx(expected)
    assert metrics.iqm(x) == pytest.approx(expected)
    assert ag.aggregate_iqm({"a": x}) == pytest.approx(expected)
    # the fractional ("middle 50% of the mass") reading would give (0.5·1 + 1+1+2+3 + 0.5·5)/5
    assert expected != pytest.approx(2.0)


def test_iqm_matches_scipy_for_every_size_and_the_matrix():
    rng = np.random.default_rng(0)
    for n in range(1, 41):
        x = rng.normal(size=n)
        assert ag.aggregate_iqm({"a": x}) == pytest.approx(stats.trim_mean(x, 0.25)), n
    m = rng.normal(size=(5, 7))  # runs × tasks
    by_task = {f"t{j}": m[:, j] for j in range(7)}
    assert ag.aggregate_iqm(by_task) == pytest.approx(stats.trim_mean(m, 0.25, axis=None))
    assert ag.aggregate_iqm(by_task) == pytest.approx(metrics.iqm(m))


def test_iqm_over_tasks_by_hand():
    # 2 tasks × 4 runs: pooled 1 2 | 3 4 10 20 | 30 40
    scores = {"a": [1.0, 2.0, 3.0, 4.0], "b": [10.0, 20.0, 30.0, 40.0]}
    assert ag.aggregate_iqm(scores) == pytest.approx((3 + 4 + 10 + 20) / 4)


def test_iqm_weighs_each_task_the_same():
    # a: 4 runs of weight 1/8, b: 2 runs of weight 1/4. Sorted: 0 1 2 3 (1/8 each) 10 20 (1/4).
    # Cut from below while the cut weight stays <= 1/4: 0 and 1; from above: 20.
    # Kept: 2 (1/8), 3 (1/8), 10 (1/4) -> (2/8 + 3/8 + 10/4) / (1/2) = 6.25
    scores = {"a": [3.0, 0.0, 2.0, 1.0], "b": [20.0, 10.0]}
    assert ag.aggregate_iqm(scores) == pytest.approx(6.25)
    # pooling the six runs with equal weights (what trim_mean of the flat list does) gives 4
    assert stats.trim_mean([0, 1, 2, 3, 10, 20], 0.25) == pytest.approx(4.0)


def test_iqm_ties_of_unequal_weight_are_cut_in_a_fixed_order():
    # a: 1, 1 (weight 1/4 each); b: 1, 2, 3, 4 (1/8 each). Ties sort lighter first: the 1 of b
    # (1/8) is cut, the next (a's, 1/4) would bring the cut to 3/8. From above 4 and 3 go.
    # Kept: 1 (1/4), 1 (1/4), 2 (1/8) -> 0.75 / 0.625 = 1.2, whatever the input order.
    assert ag.aggregate_iqm({"a": [1.0, 1.0], "b": [1.0, 2.0, 3.0, 4.0]}) == pytest.approx(1.2)
    assert ag.aggregate_iqm({"b": [4.0, 3.0, 2.0, 1.0], "a": [1.0, 1.0]}) == pytest.approx(1.2)


def test_a_float_cut_at_exactly_a_quarter():
    # 3 tasks × 4 runs: weight 1/12 each, three of them sum to 0.25 only up to rounding;
    # trim_mean cuts int(3) = 3 from each end
    m = np.arange(12.0).reshape(4, 3)
    by_task = {f"t{j}": m[:, j] for j in range(3)}
    assert ag.aggregate_iqm(by_task) == pytest.approx(np.mean(np.arange(3.0, 9.0)))


def test_mean_is_the_mean_of_task_means():
    scores = {"a": [1.0, 2.0, 3.0, 4.0], "b": [10.0, 20.0]}
    assert ag.aggregate_mean(scores) == pytest.approx((2.5 + 15.0) / 2)  # not 40 / 6


# ----------------------------------------------------------------------------- improvement


def test_probability_of_improvement_by_hand():
    x = {"a": [1.0, 2.0, 3.0], "b": [0.0, 0.0]}
    y = {"a": [1.0, 2.0, 4.0], "b": [0.0, 1.0, 0.0]}
    # a: x=1 ties 1 (.5); x=2 beats 1, ties 2 (1.5); x=3 beats 1, 2 (2) -> 4 of 9 pairs
    # b: each 0 of x ties two 0s (.5 + .5) and loses to 1 -> 2 of 6 pairs
    expected = (4 / 9 + 2 / 6) / 2
    assert ag.average_probability_of_improvement(x, y) == pytest.approx(expected)
    # the halves of the ties make P(X > Y) + P(Y > X) = 1
    assert ag.average_probability_of_improvement(y, x) == pytest.approx(1 - expected)
    assert ag.average_probability_of_improvement(x, x) == pytest.approx(0.5)
    # Mann–Whitney U of x over (n · m), per task
    for t in x:
        u = stats.mannwhitneyu(x[t], y[t], alternative="greater").statistic
        assert metrics.probability_of_improvement(x[t], y[t]) == pytest.approx(
            u / (len(x[t]) * len(y[t]))
        )


def test_probability_of_improvement_needs_the_same_tasks():
    with pytest.raises(ValueError, match=r"y and x must cover the same tasks: y lacks \['b'\]"):
        ag.average_probability_of_improvement({"a": [1.0], "b": [1.0]}, {"a": [1.0]})


# ----------------------------------------------------------------------------- profiles


def test_performance_profile_by_hand():
    scores = {"a": [0.0, 0.5, 1.0, 1.5], "b": [0.2, 0.8]}
    taus = [-1.0, 0.0, 0.5, 1.0, 2.0]
    # a: > -1: 4/4, > 0: 3/4, > 0.5: 2/4 (0.5 itself is not above), > 1: 1/4, > 2: 0
    # b: 1, 1, 1/2, 0, 0; each task weighs 1/2
    np.testing.assert_allclose(
        ag.performance_profile(scores, taus), [1.0, 7 / 8, 1 / 2, 1 / 8, 0.0]
    )
    # equal run counts: the fraction of all runs × tasks above τ (rliable's run-score distribution)
    m = np.array([[0.1, 0.9], [0.4, 0.6], [0.7, 0.3]])
    np.testing.assert_allclose(
        ag.performance_profile({"a": m[:, 0], "b": m[:, 1]}, [0.35, 0.5]),
        [np.mean(m > 0.35), np.mean(m > 0.5)],
    )
    with pytest.raises(ValueError, match="taus"):
        ag.performance_profile(scores, [])


# ----------------------------------------------------------------------------- bootstrap


def test_one_run_per_task_collapses_the_interval():
    one = {"a": [3.0], "b": [5.0]}
    assert ag.iqm_interval(one) == (4.0, 4.0, 4.0)
    assert ag.mean_interval(one) == (4.0, 4.0, 4.0)
    assert ag.probability_of_improvement_interval(one, {"a": [3.0], "b": [6.0]}) == (
        0.25,
        0.25,
        0.25,
    )
    p = ag.performance_profile_interval(one, [3.5, 4.0, 5.0])
    for a in p:
        np.testing.assert_array_equal(a, [0.5, 0.5, 0.0])


def _exact(statistic, *scores):
    """The exact bootstrap distribution: every resample of every task, equally likely."""
    tasks = sorted(scores[0])
    axes = [itertools.product(s[t], repeat=len(s[t])) for s in scores for t in tasks]
    values = Counter()
    for combo in itertools.product(*(list(a) for a in axes)):
        parts = iter(combo)
        args = [{t: np.array(next(parts)) for t in tasks} for _ in scores]
        values[round(statistic(*args), 12)] += 1
    total = sum(values.values())
    return {v: c / total for v, c in values.items()}


def _frequencies(replicates):
    counts = Counter(np.round(replicates, 12))
    return {v: c / len(replicates) for v, c in counts.items()}


def _quantile(pmf, p):
    """The exact p-quantile of a discrete distribution (p away from its jumps)."""
    cdf = 0.0
    for v in sorted(pmf):
        cdf += pmf[v]
        if cdf > p:
            return v
    raise AssertionError


def test_bootstrap_of_the_mean_against_its_exact_distribution():
    # 2 tasks × 2 runs: 4 resamples per task, 16 in all, equally likely. Task means: a: 0, .5, 1
    # with probabilities 1/4, 1/2, 1/4; b: 0, 5, 10 likewise; the statistic is their average.
    scores = {"a": [0.0, 1.0], "b": [0.0, 10.0]}
    pa = {0.0: 0.25, 0.5: 0.5, 1.0: 0.25}
    pb = {0.0: 0.25, 5.0: 0.5, 10.0: 0.25}
    by_hand = {round((a + b) / 2, 12): pa[a] * pb[b] for a in pa for b in pb}
    assert _exact(ag.aggregate_mean, scores) == pytest.approx(by_hand)
    reps = ag.bootstrap_replicates(ag.aggregate_mean, scores, reps=20000, seed=1)
    freq = _frequencies(reps)
    assert set(freq) == set(by_hand)
    for v, p in by_hand.items():
        assert freq[v] == pytest.approx(p, abs=0.015)
    # quantiles away from the jumps of the exact CDF (.0625 .1875 .25 .375 .625 .75 ...)
    for p in (0.1, 0.3, 0.5, 0.7, 0.9):
        assert np.quantile(reps, p) == pytest.approx(_quantile(by_hand, p))
    # the 95% interval: P(0) = P(5.5) = 1/16 > 2.5%, so the ends are the extreme values
    est = ag.mean_interval(scores, reps=20000, seed=1)
    assert est == (2.75, 0.0, 5.5)


@pytest.mark.parametrize(
    ("statistic", "scores"),
    [
        (ag.aggregate_iqm, ({"a": [0.0, 3.0], "b": [1.0, 10.0]},)),
        (ag.aggregate_iqm, ({"a": [0.0, 3.0, 4.0], "b": [1.0, 10.0]},)),  # unequal weights
        (ag.average_probability_of_improvement, ({"a": [0.0, 2.0]}, {"a": [1.0, 2.0, 3.0]})),
    ],
)
def test_bootstrap_against_the_enumerated_distribution(statistic, scores):
    exact = _exact(statistic, *scores)
    freq = _frequencies(ag.bootstrap_replicates(statistic, *scores, reps=20000, seed=2))
    assert set(freq) <= set(exact)
    for v, p in exact.items():
        assert freq.get(v, 0.0) == pytest.approx(p, abs=0.015)


def test_bootstrap_is_reproducible_and_order_free():
    rng = np.random.default_rng(5)
    scores = {
        "hopper": rng.normal(size=6),
        "walker2d": rng.normal(size=4),
        "ant": rng.normal(size=5),
    }
    a = ag.iqm_interval(scores, seed=3)
    assert ag.iqm_interval(scores, seed=3) == a
    assert (
        ag.iqm_interval(dict(reversed(scores.items())), seed=3) == a
    )  # tasks drawn in sorted order
    assert ag.iqm_interval(scores, seed=4) != a
    assert a.low <= a.point <= a.high
    assert a.point == ag.aggregate_iqm(scores)


def test_any_statistic_is_bootstrapped_with_the_same_draws():
    rng = np.random.default_rng(6)
    x = {"a": rng.normal(size=5), "b": rng.normal(size=3)}
    y = {"a": rng.normal(size=4), "b": rng.normal(size=6)}
    fast = ag.bootstrap_replicates(ag.aggregate_iqm, x, reps=300, seed=8)
    slow = ag.bootstrap_replicates(lambda s: ag.aggregate_iqm(s), x, reps=300, seed=8)
    np.testing.assert_allclose(slow, fast, rtol=0, atol=1e-12)
    fast = ag.bootstrap_replicates(ag.average_probability_of_improvement, x, y, reps=300, seed=8)
    slow = ag.bootstrap_replicates(
        lambda p, q: ag.average_probability_of_improvement(p, q), x, y, reps=300, seed=8
    )
    np.testing.assert_allclose(slow, fast, rtol=0, atol=1e-12)
    # a vector statistic gives arrays
    both = ag.stratified_bootstrap(
        lambda s: np.array([ag.aggregate_iqm(s), ag.aggregate_mean(s)]), x, reps=200
    )
    assert both.point.shape == both.low.shape == (2,)
    np.testing.assert_array_equal(both.point, [ag.aggregate_iqm(x), ag.aggregate_mean(x)])


def test_bootstrap_arguments_are_checked():
    s = {"a": [1.0, 2.0]}
    with pytest.raises(ValueError, match="reps must be a whole number >= 1"):
        ag.iqm_interval(s, reps=0)
    with pytest.raises(ValueError, match=r"confidence must be in \(0, 1\)"):
        ag.iqm_interval(s, confidence=95)
    with pytest.raises(ValueError, match="same tasks"):
        ag.probability_of_improvement_interval(s, {"b": [1.0]})


def test_coverage_on_synthetic_normal_scores():
    rng = np.random.default_rng(11)
    task_means = np.array([0.0, 1.0, 2.0, 5.0])
    covered_mean = covered_iqm = 0
    for rep in range(200):
        scores = {f"t{j}": rng.normal(mu, 1.0, size=10) for j, mu in enumerate(task_means)}
        est = ag.mean_interval(scores, reps=1000, seed=rep)
        covered_mean += est.low <= task_means.mean() <= est.high
        # every task N(0.5, 1): the population IQM of the pooled runs is 0.5
        same = {f"t{j}": rng.normal(0.5, 1.0, size=10) for j in range(3)}
        est = ag.iqm_interval(same, reps=1000, seed=rep)
        covered_iqm += est.low <= 0.5 <= est.high
    assert covered_mean >= 180, covered_mean
    assert covered_iqm >= 180, covered_iqm


# ----------------------------------------------------------------------------- table

# The worked example of docs/aggregate.md, normalised: hopper (random 200, DR-G mean 1200) and
# walker2d (random 50, DR-G mean 450), where one DB-UOR trial failed.
EXAMPLE = {
    "dr-g": {"hopper": [0.9, 1.0, 1.1], "walker2d": [0.75, 1.0, 1.25]},
    "db-uor": {"hopper": [1.0, 1.2, 1.3], "walker2d": [1.0, 1.5]},
}


def test_aggregate_table_points_by_hand():
    t = ag.aggregate_table(EXAMPLE, "dr-g", reps=500)
    assert list(t.columns) == list(ag.TABLE_COLUMNS)
    assert list(t.method) == ["dr-g", "db-uor"]
    ref, uor = t.iloc[0], t.iloc[1]
    # dr-g: 0.75 | 0.9 1 1 1.1 | 1.25; the reference's mean is 1 by construction
    assert ref.iqm == pytest.approx(1.0) and ref["mean"] == pytest.approx(1.0)
    assert np.isnan(ref.p_improve) and np.isnan(ref.p_lo) and np.isnan(ref.p_hi)
    assert (ref.n_tasks, ref.n_runs) == (2, 6)
    # db-uor: hopper runs weigh 1/6, walker2d runs 1/4. Cut 1.0 (hopper, 1/6) and 1.5 (1/4);
    # kept 1.0 (1/4), 1.2 (1/6), 1.3 (1/6): (1/4 + 1/5 + 13/60) / (7/12) = 8/7
    assert uor.iqm == pytest.approx(8 / 7)
    assert uor["mean"] == pytest.approx((3.5 / 3 + 1.25) / 2)
    # hopper: (1.5 + 3 + 3) / 9; walker2d: (1.5 + 3) / 6
    assert uor.p_improve == pytest.approx((7.5 / 9 + 4.5 / 6) / 2)
    assert (uor.n_tasks, uor.n_runs) == (2, 5)
    for name in ("iqm", "mean", "p"):
        point = t[name if name != "p" else "p_improve"].dropna()
        assert (t[f"{name}_lo"].dropna() <= point).all() and (
            point <= t[f"{name}_hi"].dropna()
        ).all()


def test_aggregate_table_is_the_interval_functions_with_a_stream_per_method():
    t = ag.aggregate_table(EXAMPLE, "dr-g", reps=500, seed=7)
    u = t.set_index("method").loc["db-uor"]
    iqm = ag.iqm_interval(EXAMPLE["db-uor"], reps=500, seed=ag._stream(7, "db-uor"))
    mean = ag.mean_interval(EXAMPLE["db-uor"], reps=500, seed=ag._stream(7, "db-uor"))
    p = ag.probability_of_improvement_interval(
        EXAMPLE["db-uor"], EXAMPLE["dr-g"], reps=500, seed=ag._stream(7, "db-uor", "dr-g")
    )
    assert (u.iqm, u.iqm_lo, u.iqm_hi) == pytest.approx(tuple(iqm))
    assert (u["mean"], u.mean_lo, u.mean_hi) == pytest.approx(tuple(mean))
    assert (u.p_improve, u.p_lo, u.p_hi) == pytest.approx(tuple(p))
    # a row does not change when another method joins, and the call is reproducible
    more = {**EXAMPLE, "epopt": {"hopper": [0.5, 0.7], "walker2d": [0.9]}}
    t2 = ag.aggregate_table(more, "dr-g", reps=500, seed=7)
    pd.testing.assert_frame_equal(t2.iloc[:2], t)
    pd.testing.assert_frame_equal(ag.aggregate_table(EXAMPLE, "dr-g", reps=500, seed=7), t)


def test_aggregate_table_refuses_what_it_cannot_compare():
    with pytest.raises(
        ValueError, match=r"reference 'mrpo' has no scores \(methods: \['dr-g', 'db-uor'\]\)"
    ):
        ag.aggregate_table(EXAMPLE, "mrpo")
    partial = {**EXAMPLE, "epopt": {"hopper": [1.0]}}
    with pytest.raises(
        ValueError,
        match=r"method 'epopt' and reference 'dr-g' must cover the same tasks: "
        r"method 'epopt' lacks \['walker2d'\]",
    ):
        ag.aggregate_table(partial, "dr-g")
    with pytest.raises(ValueError, match="seed must be a whole number >= 0"):
        ag.aggregate_table(EXAMPLE, "dr-g", seed=-1)


# ----------------------------------------------------------------------------- figures

NORMALIZATION = "0 = random policy, 1 = DR-G mean"


def _png(path, shape):
    assert path.exists() and path.stat().st_size > 0
    assert matplotlib.image.imread(path).shape[:2] == shape


def test_performance_profile_figure(tmp_path):
    taus = np.linspace(0.0, 2.0, 41)
    profiles = {m: ag.performance_profile_interval(s, taus, reps=200) for m, s in EXAMPLE.items()}
    out = plot_performance_profile(
        profiles, taus, tmp_path / "profile.png", normalization=NORMALIZATION
    )
    assert out == tmp_path / "profile.png"
    _png(out, (420, 640))


def test_interval_and_improvement_figures(tmp_path):
    table = ag.aggregate_table(EXAMPLE, "dr-g", reps=200)
    out = plot_aggregate_intervals(table, tmp_path / "intervals.png", normalization=NORMALIZATION)
    _png(out, (190, 840))  # 1 + 0.45 inch per method, 100 dpi
    out = plot_probability_of_improvement(table, tmp_path / "poi.png", reference="dr-g")
    _png(out, (185, 720))  # only db-uor: 1.4 + 0.45 inch, 7.2 wide (a whole title, issue 37)


def test_figures_refuse_bad_input(tmp_path):
    taus = np.array([0.0, 1.0])
    good = (np.array([1.0, 0.5]),) * 3
    png = tmp_path / "x.png"
    with pytest.raises(ValueError, match="no profiles"):
        plot_performance_profile({}, taus, png, normalization=NORMALIZATION)
    with pytest.raises(
        ValueError, match=r"profile of 'dr-g' has shapes \[\(3,\), \(2,\), \(2,\)\]"
    ):
        plot_performance_profile({"dr-g": (np.ones(3), *good[1:])}, taus, png, normalization="")
    with pytest.raises(ValueError, match="profile of 'dr-g' must be finite"):
        plot_performance_profile(
            {"dr-g": (np.array([1.0, np.nan]), *good[1:])}, taus, png, normalization=""
        )
    with pytest.raises(ValueError, match="at least 2 thresholds"):
        plot_performance_profile({"dr-g": good}, [0.0], png, normalization="")
    table = ag.aggregate_table(EXAMPLE, "dr-g", reps=50)
    with pytest.raises(ValueError, match=r"lacks the columns \['mean_lo'\]"):
        plot_aggregate_intervals(table.drop(columns="mean_lo"), png, normalization="")
    with pytest.raises(ValueError, match="no rows"):
        plot_aggregate_intervals(table.iloc[:0], png, normalization="")
    with pytest.raises(ValueError, match="reference 'mrpo' is not in the table"):
        plot_probability_of_improvement(table, png, reference="mrpo")
    with pytest.raises(ValueError, match="no method besides the reference"):
        plot_probability_of_improvement(table.iloc[:1], png, reference="dr-g")
    with pytest.raises(ValueError, match=r"column 'p_improve' must be finite"):
        plot_probability_of_improvement(table, png, reference="db-uor")  # dr-g's row is NaN
    assert not png.exists()


# ----------------------------------------------------------------------------- the guide


def _blocks(text):
    return re.findall(r"```(\w+)\n(.*?)```", text, flags=re.S)


def test_guide_example_prints_what_the_guide_says(tmp_path, monkeypatch, capsys):
    blocks = _blocks(GUIDE.read_text())
    code = [b for lang, b in blocks if lang == "python"]
    shown = [b for lang, b in blocks if lang == "text"]
    assert code and shown
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(code[0], str(GUIDE), "exec"), namespace)
    assert capsys.readouterr().out == shown[0]
    # the numbers it prints are the hand-computed ones of test_aggregate_table_points_by_hand
    table = namespace["table"]
    for method in EXAMPLE:
        row = table.set_index("method").loc[method]
        for key, want in EXAMPLE[method].items():
            np.testing.assert_allclose(namespace["normalised"][method][key], want)
        assert row.iqm == pytest.approx(8 / 7 if method == "db-uor" else 1.0)
    for block in code[1:]:  # the figures
        exec(compile(block, str(GUIDE), "exec"), namespace)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "improvement.png",
        "intervals.png",
        "profile.png",
    ]
