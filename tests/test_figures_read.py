"""The figures show every point (issue 37, point 2): x limits with room beyond the extreme
values, P = 0 and P = 1 off the frame, no interval promised where none can be drawn, env-step
ticks that do not run together, and one legend entry for the ESS rule."""

from __future__ import annotations

import matplotlib.figure
import pandas as pd
import pytest

from robench.report import plots


@pytest.fixture
def drawn(monkeypatch):
    """Every figure saved: its axes' x limits, bars, x labels and legend texts."""
    seen: list[dict] = []
    save = matplotlib.figure.Figure.savefig

    def savefig(self, *args, **kwargs):
        seen.append(
            {
                "xlim": [ax.get_xlim() for ax in self.axes],
                "bars": sum(len(ax.patches) for ax in self.axes),
                "xlabels": [ax.get_xlabel() for ax in self.axes],
                "supxlabel": self._supxlabel.get_text() if self._supxlabel else "",
                "legend": [
                    t.get_text()
                    for ax in self.axes
                    if ax.get_legend()
                    for t in ax.get_legend().texts
                ],
                "ticklabels": [[t.get_text() for t in ax.get_xticklabels()] for ax in self.axes],
            }
        )
        return save(self, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", savefig)
    return seen


def table(min_runs: int) -> pd.DataFrame:
    rows = []
    for method, score, p in (("dr-g", 1.0, 0.5), ("epopt", 0.7, 0.0), ("db-uor", 2.9, 1.0)):
        spread = 0.0 if min_runs < 2 else 0.1
        rows.append(
            {
                "method": method,
                "iqm": score,
                "iqm_lo": score - spread,
                "iqm_hi": score + spread,
                "mean": score,
                "mean_lo": score - spread,
                "mean_hi": score + spread,
                "p_improve": p,
                "p_lo": max(0.0, p - spread),
                "p_hi": min(1.0, p + spread),
                "min_runs": min_runs,
            }
        )
    return pd.DataFrame(rows)


@pytest.mark.parametrize("min_runs", [1, 3])
def test_no_marker_sits_on_the_frame_of_the_aggregate_figure(tmp_path, drawn, min_runs):
    plots.plot_aggregate_intervals(table(min_runs), tmp_path / "a.png", normalisation="0 = x")
    (fig,) = drawn
    # the lowest (EPOpt at 0.7, its CI from 0.6) and the highest (DB-UOR at 2.9, to 3.0)
    lowest, highest = (0.7, 2.9) if min_runs < 2 else (0.6, 3.0)
    for low, high in fig["xlim"]:
        assert low < lowest - 0.05 and high > highest + 0.05, fig["xlim"]
    if min_runs < 2:  # one run: no bar, and the figure says why
        assert fig["bars"] == 0
        assert "no CIs: a task with a single run adds no spread" in fig["supxlabel"]
    else:
        assert fig["bars"] == 6 and "no CI" not in fig["supxlabel"]


def test_p_of_zero_and_one_are_inside_the_frame(tmp_path, drawn):
    plots.plot_probability_of_improvement(table(1), tmp_path / "p.png", reference="dr-g")
    (fig,) = drawn
    ((low, high),) = fig["xlim"]
    assert low < 0 and high > 1
    assert "no CIs: a task with a single run" in fig["xlabels"][0] and fig["bars"] == 0


def test_env_step_ticks_are_few_and_short():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.2, 3.4))
    ax.plot([0, 14_000], [0, 1])
    plots.steps_axis(ax)
    fig.canvas.draw()
    labels = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
    plt.close(fig)
    assert len(labels) <= 6 and "10k" in labels and all(len(s) <= 4 for s in labels), labels


def test_the_ess_rule_has_one_legend_entry(tmp_path, drawn):
    from robench.report import build_report
    from tests.test_report import TRIALS, make_store

    store = make_store(tmp_path / "r", TRIALS)
    report = build_report(store, aggregate=False)
    diagnostics = pd.DataFrame(
        {
            "task": ["hopper"] * 3 + ["walker2d"] * 3,
            "method": "db-uor",
            "train_k": [0.0, 1.0, 21.0] * 2,
            "ess_last": 0.5,
            "episodes": [80, 88, 104, 112, 120, 144],
        }
    )
    import dataclasses

    report = dataclasses.replace(report, diagnostics=diagnostics)
    assert plots.plot_ess_by_k(report, tmp_path / "ess.png")
    (fig,) = drawn
    rules = [t for t in fig["legend"] if t.startswith("rule")]
    assert rules == [
        "rule, n → ∞: (2k+1)/(k+1)²",
        "rule at each round's n equal-mass episodes (80, 88, 104, 112, 120, 144)",
    ]


def test_the_html_caption_says_why_there_is_no_ci(tmp_path):
    from robench.report import build_report
    from robench.report.html import _caption
    from tests.test_report_tables_read import BASELINES, two_task_store

    report = build_report(two_task_store(tmp_path, BASELINES))  # one seed each
    assert not report.aggregate.empty
    caption = _caption("aggregate-E0.png", report)
    assert "without CIs (a task with a single run adds no spread)" in caption
    assert "with 95% CIs" not in caption
