"""The metric registry: each metric registered once, by hand-computed values, and one entry
(CVaR 5%) that reaches the report's tables, CSVs and figures with nothing else changed."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from robench.cli import app
from robench.stats import registry

ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent
MINI = ROOT / "results" / "reference"


def test_each_metric_by_hand():
    r = np.arange(100.0)  # 0, 1, ..., 99
    assert registry.metric("worst10")(r) == pytest.approx(4.5)  # the mean of 0..9
    assert registry.metric("cvar5")(r) == pytest.approx(2.0)  # the mean of 0..4
    assert registry.metric("E0")(r) == pytest.approx(49.5)
    # E_1 of four returns: weights (1 - (j-1)/4)^2 - (1 - j/4)^2 = 7/16, 5/16, 3/16, 1/16
    assert registry.metric("E1")([4.0, 1.0, 3.0, 2.0]) == pytest.approx(
        (7 * 1 + 5 * 2 + 3 * 3 + 1 * 4) / 16
    )


def test_evaluate_names_its_metrics_as_the_registry_does():
    from robench.study.scoring import score_summary

    r = np.arange(100.0)
    summary = score_summary(r, ks=(0, 1), cvar=0.05)
    assert set(summary) == {"E0", "E1", "worst10", "cvar5", "min"}
    for name in ("E0", "E1", "worst10", "cvar5"):
        assert summary[name] == registry.metric(name)(r), name
    assert summary["cvar5"] == pytest.approx(2.0) and summary["min"] == 0.0
    assert "cvar2.5" in score_summary(r, cvar=0.025)


def test_a_family_name_resolves_and_an_unknown_one_is_named():
    e = registry.metric("E2.5")
    assert (e.label, e.k, e.train_k) == ("E_2.5", 2.5, 2.5)
    assert registry.metric("E21").title.startswith("E_21: expected worst of 22")
    with pytest.raises(KeyError, match="worst10, cvar5"):
        registry.metric("cvar7")
    assert registry.full_metrics() == ("cvar5",)
    assert registry.PAPER == ("E0", "E1", "E21", "worst10")
    with pytest.raises(ValueError, match="registered already"):
        registry.register(registry.metric("worst10"))


def test_a_claim_takes_any_registered_metric():
    from robench.study.report_block import parse_claims

    base = {"name": "x", "methods": ["db-uor"], "against": ["dr-g"], "kind": "better"}
    assert parse_claims([{**base, "metric": "cvar5"}])[0].metric == "cvar5"
    with pytest.raises(ValueError, match="worst10, cvar5, got 'cvar7'"):
        parse_claims([{**base, "metric": "cvar7"}])


def test_one_entry_reaches_the_full_report_its_csvs_and_figures(tmp_path):
    if not (MINI / "mini").is_dir():
        pytest.skip("the mini reference store is not in this checkout")
    plain = CliRunner().invoke(app, ["report", "--results", str(MINI), "--suite", "mini"])
    assert plain.exit_code == 0 and "CVaR" not in plain.output
    out = tmp_path / "full"
    full = CliRunner().invoke(app, ["report", "--results", str(MINI), "--suite", "mini",
                                    "--full", "--out", str(out)])  # fmt: skip
    assert full.exit_code == 0, full.output
    assert "CVaR 5%: mean of the worst 5% of test returns" in full.output
    import pandas as pd

    assert "cvar5" in set(pd.read_csv(out / "tables.csv")["metric"])
    assert (out / "aggregate-cvar5.png").stat().st_size > 10_000
