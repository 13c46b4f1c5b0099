"""The budget-effect claim (``kind: budget effect``): its declaration, and its two measurements
by hand on the committed stores, the budget arm (Half Cheetah, seeds 2 and 4, 8 x 10^6 env
steps, held-out curve at every 1/16) against the reduced study's 10^6 trials of the same seeds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from robench.study.report_block import References, ReportError, parse_claims

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "results" / "reference"

CLAIM = {
    "name": "gap rises",
    "metric": "worst10",
    "methods": ["db-uor", "df-uor"],
    "against": ["dr-g"],
    "kind": "budget effect",
    "early": 0.125,
    "early_suite": "reduced-2",
}


@pytest.mark.parametrize(
    ("change", "says"),
    [
        ({"early": None}, "needs early"),
        ({"early": 1.5}, "between 0 and 1"),
        ({"early": "1/8"}, "early: must be a number"),
        ({"early_suite": None}, "needs early_suite"),
        ({"margin": 0.1}, "takes no margin"),
        ({"kind": "better"}, "go with kind: budget effect"),
    ],
)
def test_a_bad_budget_effect_is_refused_in_one_line(change, says):
    entry = {k: v for k, v in {**CLAIM, **change}.items() if v is not None}
    with pytest.raises(ReportError, match=says) as err:
        parse_claims([entry])
    assert "\n" not in str(err.value) and err.value.code == 2


@pytest.fixture(scope="module")
def assessed():
    from robench.report.build import build_report

    claims = parse_claims([CLAIM])
    report = build_report(RESULTS, "reduced-budget", references=References(claims=claims))
    early = build_report(RESULTS, "reduced-2", tasks=["half-cheetah"])
    return report, early


def _values(frame: pd.DataFrame, method: str, test_set: str, seeds=None) -> np.ndarray:
    sel = frame[(frame.method == method) & (frame.test_set == test_set)]
    sel = sel[(sel.metric == "worst10") & (sel.task == "half-cheetah")]
    if seeds is not None:
        sel = sel[sel.seed.isin(seeds)]
    return sel.sort_values("seed")["value"].to_numpy(float)


def _gap(report, method: str, test_set: str, seeds=None) -> float:
    """(mean method − mean DR-G) / (mean DR-G − random): DR-G's mean over the same seeds."""
    refs = report.references
    low = refs[(refs.test_set == test_set) & (refs.metric == "worst10")].iloc[0].low
    x = _values(report.normalized, method, test_set, seeds).mean()
    y = _values(report.normalized, "dr-g", test_set, seeds).mean()
    return (x - y) / (y - low)


def test_against_the_early_store_the_change_is_the_difference_of_two_gaps(assessed):
    """On a test set: the gap at 10^6 (the reduced study's trials of seeds 2 and 4, normalised
    by its DR-G runs of the same seeds) and at 8 x 10^6, each the difference of means of two
    seeds (the IQM of two runs is their mean), and the change is the second minus the first."""
    report, early = assessed
    rows = report.claims[report.claims.role == "vs reduced-2"]
    assert set(rows.test_set) == {"in-range", "out-of-range"}
    assert set(rows.method) == {"db-uor", "df-uor"} and set(rows.comparator) == {"dr-g"}
    for r in rows.itertuples():
        late = _gap(report, r.method, r.test_set)
        then = _gap(early, r.method, r.test_set, {2, 4})
        assert r.diff == pytest.approx(late - then, abs=1e-12)
        assert r.per_task_counts == f"at {then:+.2f}, then {late:+.2f}"
        assert r.diff_lo <= r.diff <= r.diff_hi
        want = "supported" if r.diff_lo > 0 else "contradicted" if r.diff_hi < 0 else None
        if want:
            assert r.verdict == want


def test_on_the_held_out_curve_the_change_is_its_end_against_its_eighth(assessed):
    """Within the same trials: the curve's worst 10% at 1/8 of the budget (10^6 env steps)
    against its last point, both normalised by the in-range references."""
    from robench.report.learning_curves import points

    report, _ = assessed
    refs = report.references
    ref = refs[(refs.test_set == "in-range") & (refs.metric == "worst10")].iloc[0]
    rows = report.claims[report.claims.test_set == "held-out"]
    assert set(rows.method) == {"db-uor", "df-uor"}
    assert set(rows.role) == {"held-out 1/8 → end"}

    def gap(method: str, k, share: float) -> float:
        def at(name, kk):
            f = points(report, name, "half-cheetah", kk, "worst10")
            target = f.share.unique()[np.argmin(np.abs(f.share.unique() - share))]
            v = f[f.share == target].sort_values("trial_id")["value"].to_numpy(float)
            return ((v - ref.low) / (ref.high - ref.low)).mean()

        return at(method, k) - at("dr-g", None)

    for r in rows.itertuples():
        change = gap(r.method, 21.0, 1.0) - gap(r.method, 21.0, 0.125)
        assert r.diff == pytest.approx(change, abs=1e-12)
        assert r.n_tasks == 1
