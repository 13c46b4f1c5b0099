"""The figures show every point (issue 37, point 2): x limits with room beyond the extreme
values, P = 0 and P = 1 off the frame, no interval promised where none can be drawn, env-step
ticks that do not run together, and one legend entry for the ESS rule. And what a look at the
page at 1280 and 420 px found: legends that covered data or read at 6 px, a hidden marker, a
dashed legend line too thin to see, a tick that read as an error bar, a title promising a band
over one seed, no y label on the weights, and a colour bar off a phone's screen."""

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
                    for legend in [ax.get_legend() for ax in self.axes] + list(self.legends)
                    if legend
                    for t in legend.texts
                ],
                "ticklabels": [[t.get_text() for t in ax.get_xticklabels()] for ax in self.axes],
                "figure": self,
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
    plots.plot_aggregate_intervals(table(min_runs), tmp_path / "a.png", normalization="0 = x")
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


def _ess_report(tmp_path):
    import dataclasses

    from robench.report import build_report
    from tests.test_report import TRIALS, make_store

    report = build_report(make_store(tmp_path / "r", TRIALS), aggregate=False)
    diagnostics = pd.DataFrame(
        {
            "task": ["hopper"] * 6,
            "method": ["db-uor"] * 3 + ["df-uor"] * 3,
            "train_k": [0.0, 1.0, 21.0] * 2,
            "ess_last": 0.5,  # both methods at the same points
            "episodes": 16,
        }
    )
    return dataclasses.replace(report, diagnostics=diagnostics)


def test_the_ess_figure_keeps_its_legend_off_the_data_and_every_marker_visible(tmp_path, drawn):
    assert plots.plot_ess_by_k(_ess_report(tmp_path), tmp_path / "ess.png")
    (seen,) = drawn
    fig = seen["figure"]
    (ax,) = fig.axes
    assert ax.get_legend() is None and len(fig.legends) == 1  # below the axes, not on them
    markers = [line for line in ax.get_lines() if line.get_linestyle() == "None"]
    assert len(markers) == 2
    assert all(line.get_markerfacecolor() == "none" for line in markers)  # hollow
    assert markers[0].get_markersize() != markers[1].get_markersize()  # one inside the other
    fig.canvas.draw()
    box = fig.legends[0].get_window_extent()
    assert box.x0 >= 0 and box.x1 <= fig.bbox.width  # the whole legend on the figure
    dashed = [line for line in ax.get_lines() if line.get_linestyle() == "--"]
    assert dashed and min(line.get_linewidth() for line in dashed) >= 1.2


def test_p_of_improvement_marks_its_points_with_dots_not_ticks(tmp_path, drawn):
    from matplotlib.collections import LineCollection

    plots.plot_probability_of_improvement(table(1), tmp_path / "p.png", reference="dr-g")
    (seen,) = drawn
    (ax,) = seen["figure"].axes
    ticks = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert not ticks, "a vertical tick through a point reads as an error bar"


def test_training_curves_read_at_page_size_and_say_when_there_is_one_seed(tmp_path, drawn):
    from robench.report import build_report
    from tests.test_report import make_store

    one_seed = {("dr-g", None, 2): [1.0, 2.0, 3.0, 4.0], ("db-uor", 1.0, 2): [2.0, 3.0, 4.0, 5.0]}
    report = build_report(make_store(tmp_path / "r", one_seed), aggregate=False)
    plots.plot_training_curves(report, "hopper", tmp_path / "curves.png")
    (seen,) = drawn
    fig = seen["figure"]
    assert fig._suptitle.get_text().endswith("(one seed, no band)")
    sizes = [t.get_fontsize() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts]
    assert sizes and min(sizes) >= 10


def test_the_weights_figure_has_a_y_label_and_room_for_its_legend(tmp_path, drawn):
    from robench.report import build_report
    from tests.test_report import TRIALS, make_store

    report = build_report(make_store(tmp_path / "r", TRIALS), aggregate=False)
    # the crafted store's curves carry the weight columns, so the figure must be drawn
    assert plots.plot_weight_diagnostics(report, "hopper", tmp_path / "w.png")
    (seen,) = drawn
    axes = [ax for ax in seen["figure"].axes if ax.axison]
    assert axes[0].get_ylabel()
    for ax in axes:
        assert ax.get_ylim()[1] > 1.2  # the ks' legend sits above the lines' range [0, 1]


def test_the_heat_map_colour_bar_lies_below_the_panels(tmp_path, drawn):
    from robench.report import build_report
    from tests.test_report import TRIALS, make_store

    report = build_report(make_store(tmp_path / "r", TRIALS), aggregate=False)
    assert plots.plot_heatmaps(report, "hopper", tmp_path / "h.png")  # the store has a grid
    (seen,) = drawn
    fig = seen["figure"]
    fig.canvas.draw()
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>" and ax.axison]
    (bar,) = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert bar.get_position().y1 < min(ax.get_position().y0 for ax in panels)
