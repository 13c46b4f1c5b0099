"""The claims table: the IQM difference and P(improvement) by hand on crafted scores, the
comparator it picks, and the verdict rule at its edges."""

from __future__ import annotations

from types import SimpleNamespace

import pandas as pd
import pytest

from robench.report.claims import Claim, assess_claims, verdict
from robench.stats import aggregate


def frame(scores: dict[str, dict[str, list[float]]], metric: str = "E1") -> SimpleNamespace:
    """A report stand-in whose normalised scores are ``{method: {task: [scores]}}``."""
    rows = [
        {"test_set": "in-range", "metric": metric, "task": t, "method": m, "score": s}
        for m, tasks in scores.items()
        for t, values in tasks.items()
        for s in values
    ]
    return SimpleNamespace(normalized=pd.DataFrame(rows), test_sets=["in-range"])


def test_iqm_difference_by_hand():
    # x pooled over two tasks of 4 runs: 0, 1, 2, 3 | 4, 5, 6, 7 -> the middle half 2..5 -> 3.5
    # y: all 1 -> 1; difference 2.5
    x = {"a": [0, 1, 2, 3], "b": [4, 5, 6, 7]}
    y = {"a": [1, 1, 1, 1], "b": [1, 1, 1, 1]}
    assert aggregate.iqm_difference(x, y) == pytest.approx(2.5)
    est = aggregate.iqm_difference_interval(y, y, reps=200)
    assert (est.point, est.low, est.high) == (0.0, 0.0, 0.0)


def test_a_clear_win_is_supported_and_names_the_strongest_comparator():
    report = frame(
        {
            "uor": {"a": [2.0, 2.0, 2.0], "b": [2.0, 2.0, 2.0]},
            "weak": {"a": [0.0, 0.0, 0.0], "b": [0.0, 0.0, 0.0]},
            "strong": {"a": [1.0, 1.0, 1.0], "b": [1.0, 1.0, 1.0]},
        }
    )
    claim = Claim("uor best", "E1", ("uor",), ("weak", "strong"))
    row = assess_claims(report, [claim], reps=200).iloc[0]
    assert row.comparator == "strong"
    assert (row["diff"], row.diff_lo, row.diff_hi) == (1.0, 1.0, 1.0)
    assert (row.p_improve, row.p_lo, row.p_hi) == (1.0, 1.0, 1.0)
    assert row.n_tasks == 2 and row.verdict == "supported"


def test_a_clear_loss_is_contradicted_and_a_mixed_result_is_not():
    lose = frame({"uor": {"a": [0.0, 0.1, 0.2]}, "base": {"a": [1.0, 1.1, 1.2]}})
    row = assess_claims(lose, [Claim("c", "E1", ("uor",), ("base",))], reps=200).iloc[0]
    assert row["diff"] == pytest.approx(-1.0) and row.p_improve == 0.0
    assert row.verdict == "contradicted"
    # interleaved runs: P(improvement) = (#{x > y} + ties / 2) / 9 = 5 / 9 by hand
    mixed = frame({"uor": {"a": [0.0, 0.5, 1.0]}, "base": {"a": [0.1, 0.4, 0.9]}})
    row = assess_claims(mixed, [Claim("c", "E1", ("uor",), ("base",))], reps=200).iloc[0]
    assert row.p_improve == pytest.approx(5 / 9)
    assert row["diff"] == pytest.approx(0.5 - 1.4 / 3)  # 3 runs: the IQM cuts none
    assert row.diff_lo < 0 < row.diff_hi
    assert row.verdict == "inconclusive"  # the point favours the claim, the interval does not


def test_not_worse_within_the_margin_is_supported():
    report = frame({"uor": {"a": [0.95] * 4}, "base": {"a": [1.0] * 4}}, metric="E0")
    close = Claim("competitive", "E0", ("uor",), ("base",), kind="not worse", margin=0.1)
    assert assess_claims(report, [close], reps=100).iloc[0].verdict == "supported"
    strict = Claim("competitive", "E0", ("uor",), ("base",), kind="not worse", margin=0.01)
    assert assess_claims(report, [strict], reps=100).iloc[0].verdict == "contradicted"


@pytest.mark.parametrize(
    "args, expected",
    [
        (("better", 0.2, 0.01, 0.4, 0.51, 0.9), "supported"),
        (("better", 0.2, 0.01, 0.4, 0.5, 0.9), "inconclusive"),  # P's CI reaches 0.5
        (("better", 0.2, 0.0, 0.4, 0.6, 0.9), "inconclusive"),  # the difference's reaches 0
        (("better", -0.2, -0.4, 0.1, 0.1, 0.6), "not supported"),
        (("better", 0.0, -0.1, 0.1, 0.3, 0.7), "not supported"),
        (("better", -0.2, -0.4, -0.01, 0.1, 0.49), "contradicted"),
        (("better", -0.2, -0.4, -0.01, 0.1, 0.5), "not supported"),
        (("not worse", -0.05, -0.09, 0.0, 0.3, 0.6, 0.1), "supported"),
        (("not worse", -0.05, -0.2, 0.0, 0.3, 0.6, 0.1), "inconclusive"),
        (("not worse", -0.15, -0.2, 0.0, 0.3, 0.6, 0.1), "not supported"),
        (("not worse", -0.3, -0.4, -0.11, 0.0, 0.2, 0.1), "contradicted"),
    ],
)
def test_the_verdict_rule_at_its_edges(args, expected):
    assert verdict(*args) == expected


def test_a_claim_without_scores_gives_no_row_and_bad_claims_say_why():
    report = frame({"base": {"a": [1.0]}})
    assert assess_claims(report, [Claim("c", "E1", ("uor",), ("base",))]).empty


def test_a_task_with_one_run_on_either_side_is_left_out():
    """One seed has no spread: its bootstrap interval would have zero width."""
    report = frame(
        {
            "uor": {"a": [2.0, 2.5], "b": [0.0]},
            "base": {"a": [1.0, 1.5], "b": [1.0, 1.1]},
        }
    )
    row = assess_claims(report, [Claim("c", "E1", ("uor",), ("base",))], reps=100).iloc[0]
    assert row.n_tasks == 1 and row["diff"] == pytest.approx(1.0)
    single = frame({"uor": {"a": [2.0]}, "base": {"a": [1.0]}})
    assert assess_claims(single, [Claim("c", "E1", ("uor",), ("base",))]).empty
    one = assess_claims(single, [Claim("c", "E1", ("uor",), ("base",))], min_runs=1)
    assert one.iloc[0].diff_lo == one.iloc[0].diff_hi == 1.0
    with pytest.raises(ValueError, match="its own comparator"):
        Claim("c", "E1", ("uor",), ("uor", "base"))
    with pytest.raises(ValueError, match="kind"):
        Claim("c", "E1", ("uor",), ("base",), kind="best")  # type: ignore[arg-type]


def test_the_claims_figure_draws_every_row(tmp_path):
    from robench.report.claims_render import plot_claims

    report = frame(
        {"uor": {"a": [2.0, 2.1], "b": [0.5, 0.6]}, "base": {"a": [1.0, 1.1], "b": [1.0, 1.1]}}
    )
    table = assess_claims(report, [Claim("best", "E1", ("uor",), ("base",))], reps=100)
    path = plot_claims(table, tmp_path / "claims.png", labels={"uor": "UOR"})
    assert path.stat().st_size > 0
    assert plot_claims(table.iloc[0:0], tmp_path / "none.png") is None
    assert not (tmp_path / "none.png").exists()


def test_the_guide_example_runs_on_the_committed_store(tmp_path, monkeypatch):
    """docs/aggregate.md's claims example (a ``py`` block: the guide's ``python`` blocks run
    on its own toy scores) runs as written on the second edition's store."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    text = (root / "docs" / "aggregate.md").read_text()
    (code,) = re.findall(r"```py\n(.*?)```", text, re.S)
    store = root / "results" / "reference" / "reduced-2"
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(
        compile(code.replace('"results/reference/reduced-2"', repr(str(store))), "guide", "exec"),
        namespace,
    )
    table = namespace["table"]
    assert set(table.columns) >= {"claim", "method", "comparator", "verdict"}
    assert (tmp_path / "claims.png").exists() or table.empty


def test_a_row_at_the_bootstraps_floor_is_drawn_again_with_20000_replicates():
    """At 2,000 replicates the smallest p-value is 1/2001; a row there is drawn again with
    FINE_REPS (here a stand-in draw that says how many it was given), the others stay."""
    from robench.report.claims import FINE_REPS, _resolve

    def redraw(n):
        return {"p_for": 1 / (n + 1), "p_against": 1.0, "diff": float(n)}

    floor = {"p_for": 1 / 2001, "p_against": 1.0, "diff": 0.0, "_refine": redraw}
    inside = {"p_for": 0.3, "p_against": 0.7, "diff": 0.0, "_refine": redraw}
    rows = [dict(floor), dict(inside)]
    _resolve(rows, 2000)
    assert rows[0]["reps"] == FINE_REPS == 20_000 and rows[0]["diff"] == 20_000
    assert rows[0]["p_for"] == pytest.approx(1 / 20_001)
    assert rows[1]["reps"] == 2000 and rows[1]["diff"] == 0.0 and "_refine" not in rows[1]
    kept = [dict(floor)]
    _resolve(kept, 2000, redraw=False)
    assert kept[0]["reps"] == 2000 and kept[0]["p_for"] == pytest.approx(1 / 2001)
    more = [dict(floor, p_for=1 / 5001)]
    _resolve(more, 5000)
    assert more[0]["reps"] == 50_000  # ten times a larger first draw


def test_one_task_is_named_in_the_singular():
    """A claim over one task (a finished task's interim look) reads "of 1 task", not "1 tasks",
    in its per-task cell and in the coverage sentence."""
    from robench.report.claims_render import claims_rows, coverage_sentence

    report = frame({"uor": {"a": [2.0, 2.1, 2.2]}, "base": {"a": [1.0, 1.1, 1.2]}})
    claim = Claim("best", "E1", ("uor",), ("base",), per_task="each")
    table = assess_claims(report, [claim], reps=100)
    _, body = claims_rows(SimpleNamespace(claims=table))
    cells = " ".join(str(c) for row in body for c in row)
    assert "holds on 1 of 1 task (needs 1)" in cells, cells
    one = coverage_sentence({"seeds": 6, "tasks": 1, "across": 0.96, "per_task": 0.86})
    assert "across 1 task held the truth in 96%" in one
    two = coverage_sentence({"seeds": 6, "tasks": 2, "across": 0.9, "per_task": 0.8})
    assert "across 2 tasks held" in two
