"""Inference for claims, by hand: Holm's adjustment, bootstrap p-values, the ART slope, the
bootstrap that resamples the normalising reference, the per-task verdicts and the simulated
coverage of an interval."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from test_claims import frame  # the claims tests' report stand-in

from robench.report.claims import Claim, assess_claims, holm_verdict
from robench.stats import inference


def test_holm_by_hand():
    # sorted: 0.01 x 4 = 0.04; 0.03 x 3 = 0.09; 0.04 x 2 = 0.08 -> 0.09 (monotone); 0.5 x 1
    got = inference.holm([0.01, 0.04, 0.03, 0.5])
    assert got == pytest.approx([0.04, 0.09, 0.09, 0.5])
    assert inference.holm([0.6, 0.6]) == pytest.approx([1.0, 1.0])  # capped at 1
    with_nan = inference.holm([0.01, np.nan, 0.02])  # NaN is not in the family: m = 2
    assert with_nan[0] == pytest.approx(0.02) and np.isnan(with_nan[1])
    assert with_nan[2] == pytest.approx(0.02)


def test_bootstrap_p_values_by_hand():
    # 4 replicates, threshold 0: two at or below (-1, 0), three at or above (0, 1, 2)
    assert inference.p_values(np.array([-1.0, 0.0, 1.0, 2.0]), 0.0) == (3 / 5, 4 / 5)
    above, below = inference.p_values(np.full(999, 0.3), 0.0)
    assert above == pytest.approx(1 / 1000) and below == 1.0


def test_a_holm_verdict_survives_only_below_the_level():
    assert holm_verdict("supported", 0.02, 1.0) == "supported"
    assert holm_verdict("supported", 0.03, 1.0) == "inconclusive"
    assert holm_verdict("contradicted", 1.0, 0.01) == "contradicted"
    assert holm_verdict("contradicted", 1.0, 0.2) == "not supported"
    assert holm_verdict("inconclusive", 0.0, 0.0) == "inconclusive"


def test_the_art_slope_by_hand():
    # ten returns, one per group: ART_low = 1..10; ART_high = g (1 + 0.1 (10 - g)), so the
    # normalised difference is 0.1 (10 - g): a slope of exactly -0.1 over the group index
    g = np.arange(1, 11, dtype=float)
    low, high = g.copy(), g * (1 + 0.1 * (10 - g))
    assert inference.art_slope(low, high, 10) == pytest.approx(-0.1)
    assert inference.art_slope(high, high, 10) == pytest.approx(0.0)
    point, boot = inference.art_slope_replicates([low, low], [high, high], 10, reps=50)
    assert point == pytest.approx(-0.1) and np.allclose(boot, -0.1)  # identical seeds


def test_the_per_seed_art_slope_by_hand():
    """Two seeds of two returns each, two groups. A good seed (returns 10, 12) and a poor one
    (0, 2) at the low k; the high k lifts each seed's poorer trajectory by 1. Pooled, the
    low group is the poor seed's two returns (0, 2 → 1, 2): ART 1 → 1.5, +50%; the high group
    the good seed's (10, 12 → 11, 12): 11 → 11.5, +4.5%; slope 0.045 − 0.5 = −0.4545. Per
    seed, group 1 is each seed's poorer return (10 and 0 → mean 5; lifted 11 and 1 → 6),
    +20%; group 2 each seed's better one (12 and 2 → 7, unchanged), 0; slope −0.2."""
    good, poor = np.array([10.0, 12.0]), np.array([0.0, 2.0])
    low = [good, poor]
    high = [good + np.array([1.0, 0.0]), poor + np.array([1.0, 0.0])]
    pooled = inference.art_slope(np.concatenate(low), np.concatenate(high), 2)
    assert pooled == pytest.approx(0.5 / 11 - 0.5)
    assert inference.art_slope_per_seed(low, high, 2) == pytest.approx(-0.2)
    point, boot = inference.art_slope_replicates(low, high, 2, reps=20, per_seed=True)
    assert point == pytest.approx(-0.2) and boot.shape == (20,)
    same, _ = inference.art_slope_replicates(low, high, 2, reps=5)  # pooled, as before
    assert same == pytest.approx(pooled)


def test_the_reference_is_resampled_with_the_comparators_draws():
    x = np.array([2.0, 2.0, 2.0])
    y = np.array([0.5, 1.0, 1.5])  # DR-G: the comparator and the high reference
    fixed = {"t": inference.TaskRuns(x, y, inference.Reference(0.0), inference.Reference(1.0))}
    shared = {
        "t": inference.TaskRuns(
            x, y, inference.Reference(0.0), inference.Reference(1.0, y, shares="y")
        )
    }
    p1, b1 = inference.renormalized_replicates(fixed, inference.mean_difference_of, reps=400)
    p2, b2 = inference.renormalized_replicates(shared, inference.mean_difference_of, reps=400)
    assert p1 == p2 == pytest.approx(2.0 - 1.0)  # the point uses the reference's mean, 1
    # in each replicate the shared reference is the resampled y's own mean, so y scores
    # exactly 1 on average and x scores 2 / mean(y*): by hand on the draws
    # (the same seed gives both the same draws: b1 = 2 - mean(y*), b2 = 2 / mean(y*) - 1)
    assert np.allclose(b2 + 1.0, 2.0 / (2.0 - b1))
    assert np.ptp(b2) > np.ptp(b1)  # the reference's own spread widens the interval


def test_the_per_task_part_counts_tasks_against_every_comparator():
    """Three tasks: the UOR method beats both baselines clearly on a and b, loses on c. Each
    (3 needed) fails and is contradicted by c; most (2 needed) holds."""
    win, lose = [2.0, 2.1, 2.2], [0.0, 0.1, 0.2]
    base = [1.0, 1.1, 1.2]
    report = frame(
        {
            "uor": {"a": win, "b": win, "c": lose},
            "b1": {"a": base, "b": base, "c": base},
            "b2": {"a": base, "b": base, "c": base},
        }
    )
    each = Claim("c", "E1", ("uor",), ("b1", "b2"), select="test", per_task="each")
    most = Claim("m", "E1", ("uor",), ("b1", "b2"), select="test", per_task="most")
    table = assess_claims(report, [each, most], reps=300)
    e, m = table.iloc[0], table.iloc[1]
    assert (e.tasks_holding, e.tasks_needed, e.per_task_verdict) == (2, 3, "contradicted")
    assert (m.tasks_holding, m.tasks_needed, m.per_task_verdict) == (2, 2, "supported")
    assert e.per_task_counts == "b1 2/3; b2 2/3"
    per_task = table.attrs["per_task"]
    assert len(per_task) == 2 * 2 * 3  # two claims x two baselines x three tasks
    c_row = per_task[(per_task.claim == "c") & (per_task.task == "c")].iloc[0]
    assert c_row["diff"] == pytest.approx(-1.0) and c_row.verdict == "contradicted"
    assert set(table.verdict_holm) <= {"supported", "inconclusive", "not supported"}


def test_a_fixed_comparator_stands_beside_the_strongest():
    report = frame(
        {
            "uor": {"a": [2.0, 2.1], "b": [2.0, 2.1]},
            "weak": {"a": [0.0, 0.1], "b": [0.0, 0.1]},
            "strong": {"a": [1.0, 1.1], "b": [1.0, 1.1]},
        }
    )
    claim = Claim("c", "E1", ("uor",), ("weak", "strong"), select="test", fixed="weak")
    table = assess_claims(report, [claim], reps=200)
    assert list(zip(table.comparator, table.role)) == [
        ("strong", "strongest (test)"),
        ("weak", "fixed"),
    ]
    assert table["diff"].tolist() == pytest.approx([1.0, 2.0])


def test_coverage_is_simulated_not_assumed():
    rng = np.random.default_rng(1)
    constant = {"a": np.zeros(10), "b": np.zeros(10)}
    assert inference.interval_coverage(constant, 3, inference.iqm_difference_of, sims=20) == 1.0
    skewed = {"a": rng.exponential(size=400) - 1.0}
    few = inference.interval_coverage(skewed, 2, inference.mean_difference_of, sims=200)
    many = inference.interval_coverage(skewed, 40, inference.mean_difference_of, sims=200)
    assert few < 0.85 < many  # two seeds a side cover far less than the nominal 95%


@pytest.fixture(scope="module")
def committed():
    from pathlib import Path

    from robench.report import build_report

    store = Path(__file__).resolve().parent.parent / "results" / "reference" / "reduced-2"
    return build_report(store, n_resamples=200)


def test_every_k_effect_row_is_the_art_slope_of_the_pooled_eval_files(committed):
    """The k-effect rows by hand: on Half Cheetah, one row per UOR method and consecutive pair
    of the ks its finished trials have (not a fixed list: the store decides), each the ART slope
    of the two ks' in-range eval.csv returns pooled over seeds, inside its interval."""
    planned = committed.planned
    done = planned[(planned.task == "half-cheetah") & (planned.status == "done")]

    def pooled(method: str, k: float) -> np.ndarray:
        paths = done[(done.method == method) & (done.train_k == k)].path
        frames = [pd.read_csv(f"{p}/eval.csv") for p in sorted(paths)]
        return np.concatenate([f[f.test_set == "in-range"]["return"].to_numpy() for f in frames])

    checked = 0
    for method in ("db-uor", "df-uor"):
        rows = committed.claims[
            (committed.claims.kind == "k effect") & (committed.claims.method == method)
        ]
        ks = sorted(done[done.method == method].train_k.unique())
        expected = [f"k {a:g} → {b:g}" for a, b in zip(ks, ks[1:])]
        assert rows.role.tolist() == expected
        for row, (a, b) in zip(rows.itertuples(), zip(ks, ks[1:])):
            assert row.diff == pytest.approx(
                inference.art_slope(pooled(method, a), pooled(method, b), 10)
            )
            assert row.diff_lo <= row.diff <= row.diff_hi
            checked += 1
    assert checked >= 6  # ks 0, 1, 5 and 21 for both methods in the committed store


def test_the_strongest_baseline_is_picked_on_the_held_out_curves(committed):
    """The rule, by hand: the baseline with the highest IQM across tasks of its last held-out
    point's E_1, normalised by the in-range references; no test score enters it."""
    from robench.report.learning_curves import points
    from robench.stats import aggregate

    refs = committed.references
    refs = refs[(refs.test_set == "in-range") & (refs.metric == "E1")]
    iqms = {}
    for method in ("dr-u", "dr-g", "epopt", "mrpo"):
        scores = {}
        for r in refs.itertuples():
            f = points(committed, method, r.task, None, "E1")
            last = f[f.share == f.share.max()]["value"].to_numpy()
            scores[r.task] = (last - r.low) / (r.high - r.low)
        iqms[method] = aggregate.aggregate_iqm(scores)
    chosen = committed.claims[committed.claims.role == "strongest (validation)"]
    e1 = chosen[chosen.metric == "E1"]
    assert set(e1.comparator) == {max(iqms, key=iqms.get)}
