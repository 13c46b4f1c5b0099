"""The reporter on a synthetic store whose every number is known by hand."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from robench.cli import app
from robench.report import ReportError, build_report
from robench.report.files import write_report_files
from robench.report.plots import heatmap_values, plot_training_curves, plot_weight_diagnostics
from robench.report.render import render_latex, render_markdown, tidy_csv

# (method, k, seed) -> test returns; None = planned but never run; "failed" = stored failure
TRIALS = {
    ("dr-g", None, 2): [1.0, 2.0, 3.0, 4.0],
    ("dr-g", None, 4): [2.0, 3.0, 4.0, 5.0],
    ("epopt", None, 2): [3.0, 3.0, 3.0, 3.0],
    ("epopt", None, 4): "failed",
    ("db-uor", 0.0, 2): [10.0, 10.0, 10.0, 10.0],
    ("db-uor", 0.0, 4): [20.0, 20.0, 20.0, 20.0],
    ("db-uor", 1.0, 2): [0.0, 0.0, 0.0, 8.0],
    ("db-uor", 1.0, 4): None,
    ("db-uor", 21.0, 2): [5.0, 5.0, 5.0, 5.0],
    ("db-uor", 21.0, 4): [5.0, 6.0, 7.0, 8.0],
}
# grid returns of dr-g: seed -> {(cell_density, cell_friction): returns}
GRID = {
    2: {(0, 0): [1.0, 3.0], (0, 1): [2.0, 2.0], (1, 0): [4.0, 4.0], (1, 1): [0.0, 8.0]},
    4: {(0, 0): [3.0, 3.0], (0, 1): [2.0, 6.0], (1, 0): [4.0, 4.0], (1, 1): [8.0, 8.0]},
}


# curve.csv columns (constant over iterations) that tell the trial they came from: the
# thousands say the column, the tens the trained k (0 for baselines), the tenths the seed.
COLUMN_BASE = {"mean_return": 1000.0, "e1": 2000.0, "e_k": 3000.0, "worst10": 4000.0}
# columns of the weight diagnostics and of E_1, which older stores' curve.csv lack
NEW_CURVE_COLUMNS = ("e1", "kept_fraction", "ess", "max_weight_share")


def curve_values(method, k, seed) -> dict:
    """The fake curve.csv columns of one trial (baselines keep every episode at equal weight)."""
    values = {col: base + 10 * (k or 0) + seed / 10 for col, base in COLUMN_BASE.items()}
    if k is None:
        values.update(kept_fraction=1.0, ess=1.0, max_weight_share=0.1)
    else:
        values.update(kept_fraction=seed / 10, ess=1 / (k + 2), max_weight_share=seed / 20)
    return values


def _tid(method, k, seed):
    return f"{method}-{'b' if k is None else int(k)}-{seed}".replace("-", "")[:12].ljust(12, "0")


def make_store(root: Path, trials=TRIALS, task="hopper", legacy_curves=False) -> Path:
    """A store of ``trials``; ``legacy_curves``: curve.csv without the ``NEW_CURVE_COLUMNS``."""
    sdir = root / "syn"
    sdir.mkdir(parents=True, exist_ok=True)
    manifest = {"suite": "syn", "trials": {}}
    for (method, k, seed), returns in trials.items():
        tid = _tid(method, k, seed) + task[:2]
        spec = {
            "method": method,
            "task": task,
            "seed": seed,
            "method_config": {} if k is None else {"k": k},
        }
        manifest["trials"][tid] = spec
        if returns is None:
            continue
        tdir = sdir / tid
        tdir.mkdir()
        info = {"trial_id": tid, "k": k, "env_steps": 100, "spec": {**spec, "task": f"{task}-v0"}}
        (tdir / "trial.json").write_text(json.dumps(info))
        if returns == "failed":
            (tdir / "error.txt").write_text("Traceback: boom")
            (tdir / "FAILED").write_text("")
            continue
        pd.DataFrame(
            {
                "param_index": range(4),
                "density": 1000.0,
                "friction": 0.8,
                "return": returns,
                "length": 10,
            }
        ).to_csv(tdir / "eval.csv", index=False)
        rows = []
        for (i, j), rs in GRID.get(seed, {}).items():
            for r in rs:
                rows.append(
                    {
                        "cell": i * 2 + j,
                        "cell_density": i,
                        "cell_friction": j,
                        "density": 800 + 250 * i,
                        "friction": 0.6 + 0.3 * j,
                        "return": r,
                    }
                )
        pd.DataFrame(rows).to_csv(tdir / "grid.csv", index=False)
        curve = pd.DataFrame(
            {"iteration": range(5), "env_steps": np.arange(1, 6) * 100, "episodes": 10}
        ).assign(**curve_values(method, k, seed))
        if legacy_curves:
            curve = curve.drop(columns=list(NEW_CURVE_COLUMNS))
        curve.to_csv(tdir / "curve.csv", index=False)
        (tdir / "DONE").write_text("")
    (sdir / "suite.json").write_text(json.dumps(manifest))
    return root


@pytest.fixture
def store(tmp_path):
    return make_store(tmp_path / "results")


def cell(report, metric, method, task="hopper"):
    return report.cell(metric, method, task)


def test_every_cell_by_hand(store):
    r = build_report(store)
    # dr-g: E0 of each seed 2.5, 3.5; E1 (weights 7,5,3,1 /16): 30/16 and 46/16
    c = cell(r, "E0", "dr-g")
    assert (c["mean"], c["std"], c["n"]) == (pytest.approx(3.0), pytest.approx(np.sqrt(0.5)), 2)
    assert cell(r, "E1", "dr-g")["mean"] == pytest.approx((30 / 16 + 46 / 16) / 2)
    # worst 10% of 4 equal masses: 0.4 of the worst return's mass -> the worst return
    assert cell(r, "worst10", "dr-g")["mean"] == pytest.approx(1.5)
    # the k-matching rule: DB-UOR's E0 from its k=0 trials, E1 from k=1, E21/worst10 from k=21
    assert cell(r, "E0", "db-uor")["mean"] == pytest.approx(15.0)
    assert cell(r, "E0", "db-uor")["std"] == pytest.approx(np.std([10, 20], ddof=1))
    e1 = cell(r, "E1", "db-uor")
    assert (e1["mean"], e1["n"], e1["planned"], e1["train_k"]) == (pytest.approx(0.5), 1, 2, 1.0)
    w = (1 - np.arange(4) / 4) ** 22 - (1 - np.arange(1, 5) / 4) ** 22  # rank weights, k = 21
    assert cell(r, "E21", "db-uor")["mean"] == pytest.approx((5 + w @ [5, 6, 7, 8]) / 2)
    assert cell(r, "worst10", "db-uor")["mean"] == pytest.approx(5.0)
    assert cell(r, "worst10", "db-uor")["train_k"] == 21.0
    # baselines, trained once, are scored on every metric from the same trials
    assert cell(r, "E21", "epopt")["mean"] == pytest.approx(3.0)
    # failed and missing trials are counted, never averaged
    ep = cell(r, "E0", "epopt")
    assert (ep["n"], ep["planned"], ep["failed"]) == (1, 2, 1)
    assert any("1 failed and 1 missing" in n for n in r.notes)


def test_bold_marks_the_best_cell(store):
    r = build_report(store)
    md = render_markdown(r)
    e0 = md.split("## E_0")[1].split("##")[0]
    db_row = next(line for line in e0.splitlines() if line.startswith("| DB-UOR"))
    assert "**15.00 ± 7.07**" in db_row
    assert "**" not in next(line for line in e0.splitlines() if line.startswith("| DR-G"))
    e1 = md.split("## E_1")[1].split("##")[0]
    assert "**3.00 (n=1/2)**" in e1  # EPOpt's one seed wins E1; DB-UOR shows its n=1/2
    assert "| DB-UOR | 0.50 (n=1/2) |" in e1
    assert "\\textbf{15.00 $\\pm$ 7.07}" in render_latex(r)


def test_tidy_csv(store):
    df = pd.read_csv(pd.io.common.StringIO(tidy_csv(build_report(store))))
    assert list(df.columns[:7]) == ["task", "method", "train_k", "metric", "mean", "std", "n"]
    row = df[(df.method == "db-uor") & (df.metric == "E1")].iloc[0]
    assert row["train_k"] == 1.0 and row["n"] == 1


def test_extra_k_uses_the_closest_trained_k(store):
    r = build_report(store, ks=(2.0,))
    assert "E2" in r.metrics
    assert cell(r, "E2", "db-uor")["train_k"] == 1.0
    w = (1 - np.arange(4) / 4) ** 3 - (1 - np.arange(1, 5) / 4) ** 3
    assert cell(r, "E2", "dr-g")["mean"] == pytest.approx((w @ [1, 2, 3, 4] + w @ [2, 3, 4, 5]) / 2)


def test_statistics_reproducible_and_probability_of_improvement(store):
    a, b = build_report(store, seed=3), build_report(store, seed=3)
    pd.testing.assert_frame_equal(a.stats, b.stats)
    s = a.stats[(a.stats.metric == "E0") & (a.stats.method == "db-uor")].iloc[0]
    assert s["p_improve"] == 1.0  # both DB-UOR seeds (10, 20) beat both DR-G seeds (2.5, 3.5)
    assert s["iqm"] == pytest.approx(15.0) and s["ci_low"] <= 15 <= s["ci_high"]
    base = a.stats[(a.stats.metric == "E0") & (a.stats.method == "dr-g")].iloc[0]
    assert np.isnan(base["p_improve"])


def test_heatmap_cell_values_by_hand(store):
    grids = [pd.read_csv(p) for p in sorted(Path(store, "syn").glob("drgb*/grid.csv"))]
    v = heatmap_values(grids, ("density", "friction"), k=1.0)
    # E1 of two returns: 3/4 of the worse + 1/4 of the better; then the mean over the seeds
    e1 = lambda lo, hi: 0.75 * lo + 0.25 * hi  # noqa: E731
    np.testing.assert_allclose(
        v, [[(e1(1, 3) + 3) / 2, (2 + e1(2, 6)) / 2], [4.0, (e1(0, 8) + 8) / 2]]
    )


def test_figures_render_with_the_expected_size(store, tmp_path):
    import matplotlib.image

    r = build_report(store)
    written = write_report_files(r, tmp_path / "out")
    names = {p.name for p in written}
    assert {
        "report.md",
        "tables.csv",
        "stats.csv",
        "heatmap-hopper.png",
        "art-hopper.png",
        "curves-hopper.png",
        "weights-hopper.png",
    } <= names
    # heat map: 3 methods in one row of 4.2 × 3.6 inch panels at 100 dpi
    assert matplotlib.image.imread(tmp_path / "out" / "heatmap-hopper.png").shape[:2] == (360, 1260)
    assert matplotlib.image.imread(tmp_path / "out" / "curves-hopper.png").shape[:2] == (400, 1500)
    assert matplotlib.image.imread(tmp_path / "out" / "art-hopper.png").shape[:2] == (380, 1000)
    # weights: 3 methods in one row of 4.2 × 3.4 inch panels
    assert matplotlib.image.imread(tmp_path / "out" / "weights-hopper.png").shape[:2] == (340, 1260)
    md = (tmp_path / "out" / "report.md").read_text()
    assert "![heatmap-hopper](heatmap-hopper.png)" in md
    assert "![weights-hopper](weights-hopper.png)" in md


def test_weight_diagnostics_are_the_means_over_seeds(store, tmp_path):
    v = plot_weight_diagnostics(build_report(store), "hopper", tmp_path / "w.png")
    assert (tmp_path / "w.png").exists()
    assert list(v) == ["dr-g", "epopt", "db-uor"]  # the report's method order
    assert list(v["dr-g"]) == [None] and list(v["db-uor"]) == [0.0, 1.0, 21.0]
    # DB-UOR k = 0: seeds 2 and 4 kept 0.2 and 0.4 of their episodes, max shares 0.1 and 0.2
    np.testing.assert_allclose(v["db-uor"][0.0]["kept_fraction"], np.full(50, 0.3))
    np.testing.assert_allclose(v["db-uor"][0.0]["max_weight_share"], np.full(50, 0.15))
    np.testing.assert_allclose(v["db-uor"][0.0]["ess"], np.full(50, 1 / 2))
    # k = 1: only seed 2 finished; k = 21: its own ESS
    np.testing.assert_allclose(v["db-uor"][1.0]["kept_fraction"], np.full(50, 0.2))
    np.testing.assert_allclose(v["db-uor"][21.0]["ess"], np.full(50, 1 / 23))
    np.testing.assert_allclose(v["dr-g"][None]["kept_fraction"], np.ones(50))


def test_training_curves_draw_each_panel_from_its_own_k(store, tmp_path):
    drawn = plot_training_curves(build_report(store), "hopper", tmp_path / "c.png")
    assert set(drawn["db-uor"]) == {"mean_return", "e1", "worst10"}
    # value = column base + 10 k + seed / 10, averaged over the finished seeds
    np.testing.assert_allclose(drawn["db-uor"]["mean_return"], 1000 + 0 + 0.3)  # k = 0
    np.testing.assert_allclose(drawn["db-uor"]["e1"], 2000 + 10 + 0.2)  # k = 1, seed 2 only
    np.testing.assert_allclose(drawn["db-uor"]["worst10"], 4000 + 210 + 0.3)  # k = 21
    # baselines: the same trials in all three panels
    np.testing.assert_allclose(drawn["dr-g"]["e1"], 2000.3)
    np.testing.assert_allclose(drawn["epopt"]["worst10"], 4000.2)


def test_training_curves_take_the_closest_trained_k(tmp_path):
    trials = {key: v for key, v in TRIALS.items() if key[1] != 21.0}
    drawn = plot_training_curves(
        build_report(make_store(tmp_path, trials)), "hopper", tmp_path / "c"
    )
    np.testing.assert_allclose(drawn["db-uor"]["worst10"], 4000 + 10 + 0.2)  # k = 1 is closest


def test_store_without_the_new_curve_columns(tmp_path):
    store = make_store(tmp_path / "results", legacy_curves=True)
    # a baseline whose training curve scored E_2 has no E_1 to draw
    (epopt_curve,) = Path(store, "syn").glob("epopt*/curve.csv")  # the one finished seed
    info_path = epopt_curve.parent / "trial.json"
    info = json.loads(info_path.read_text())
    info["spec"]["report_k"] = 2.0
    info_path.write_text(json.dumps(info))
    r = build_report(store)
    written = {p.name for p in write_report_files(r, tmp_path / "out")}
    assert "curves-hopper.png" in written and "weights-hopper.png" not in written
    assert plot_weight_diagnostics(r, "hopper", tmp_path / "w.png") == {}
    drawn = plot_training_curves(r, "hopper", tmp_path / "c.png")
    # E_1 falls back to e_k where that is E_1: baselines with report_k 1, UOR trained at k = 1
    np.testing.assert_allclose(drawn["dr-g"]["e1"], 3000.3)
    np.testing.assert_allclose(drawn["db-uor"]["e1"], 3000 + 10 + 0.2)
    assert set(drawn["epopt"]) == {"mean_return", "worst10"}
    # without a k = 1 trial, the closest (k = 0) has no E_1 column: DB-UOR leaves that panel
    trials = {key: v for key, v in TRIALS.items() if key[1] != 1.0}
    old = make_store(tmp_path / "old", trials, legacy_curves=True)
    drawn = plot_training_curves(build_report(old), "hopper", tmp_path / "c2.png")
    assert set(drawn["db-uor"]) == {"mean_return", "worst10"}


def test_paper_values_and_rank_agreement(store):
    r = build_report(store)
    md = render_markdown(r, with_paper=True)
    assert "2.38 ± 0.71 / paper 1557 ± 347" in md  # ours beside the published DR-G E1
    assert "Kendall τ vs paper" in md and "Roboschool" in md


def test_empty_store_and_only_failed_are_explained(tmp_path):
    with pytest.raises(ReportError, match="no results here"):
        build_report(tmp_path / "none")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ReportError, match="holds no trials"):
        build_report(tmp_path / "empty")
    only_failed = make_store(tmp_path / "f", {("dr-g", None, 2): "failed"})
    with pytest.raises(ReportError, match=r"no finished trial.*1 failed.*error\.txt"):
        build_report(only_failed)
    result = CliRunner().invoke(app, ["report", "--results", str(only_failed)])
    assert result.exit_code == 2 and "no finished trial" in result.output  # as every refusal
    assert "Traceback" not in result.output
    empty = CliRunner().invoke(app, ["report", "--results", str(tmp_path / "empty")])
    assert empty.exit_code == 2 and "holds no trials" in empty.output
    running = make_store(tmp_path / "r", {("dr-g", None, 2): None})  # planned, not yet run
    with pytest.raises(ReportError, match="no finished trial") as err:
        build_report(running)
    assert "error.txt" not in str(err.value) and "1 missing" in str(err.value)


def test_cli_report_formats(store, tmp_path):
    runner = CliRunner()
    for fmt in ("rich", "md", "latex", "csv"):
        result = runner.invoke(
            app,
            ["report", "--results", str(store), "--format", fmt, "--paper"],
            env={"COLUMNS": "200"},
        )
        assert result.exit_code == 0, result.output
    out = runner.invoke(app, ["report", "--results", str(store), "--out", str(tmp_path / "o")])
    assert out.exit_code == 0 and (tmp_path / "o" / "report.md").exists()
    bad = runner.invoke(app, ["report", "--results", str(store), "--k", "x"])
    assert bad.exit_code == 2 and "--k" in bad.output


def test_training_diagnostics_by_hand(store, tmp_path):
    """The diagnostics table: kept over the run, the last quarter's kept / ESS / max share
    (iterations with progress >= 0.75), the final return over the last 10% of iterations."""
    from robench.report import training_diagnostics
    from robench.report.render import diagnostics_markdown

    d = build_report(store).diagnostics
    # the fake curves have no progress column: only final return and steps are computable
    row = d[(d.method == "db-uor") & (d.train_k == 0.0)].iloc[0]
    assert row.trials == 2 and np.isnan(row.kept_last)
    assert row.final_return == pytest.approx(1000.3)  # mean of 1000.2 and 1000.4
    # the sample std (ddof 1), as the tables': |1000.4 - 1000.2| / sqrt(2)
    assert row.final_return_std == pytest.approx(0.2 / np.sqrt(2))
    assert row.env_steps == 500
    # one trial with 8 iterations whose diagnostics change over the budget
    (path,) = Path(store, "syn").glob("epopt*/curve.csv")
    curve = pd.DataFrame(
        {
            "iteration": range(8),
            "env_steps": np.arange(1, 9) * 100,
            "mean_return": [0, 0, 0, 0, 0, 0, 0, 40.0],  # the last 10%: one iteration
            "progress": np.arange(8) / 8,  # 0.75 and 0.875 are the last quarter
            "kept_fraction": [1, 1, 1, 1, 1, 1, 0.1, 0.3],
            "ess": [1, 1, 1, 1, 1, 1, 0.1, 0.2],
            "max_weight_share": [0.1] * 6 + [0.5, 0.7],
            "entropy": [4.0, 3.0, 3.0, 3.0, 3.0, 3.0, 5.0, 6.0],  # last quarter: 5.5
        }
    )
    curve.to_csv(path, index=False)
    planned = build_report(store, aggregate=False).planned
    row = training_diagnostics(planned).query("method == 'epopt'").iloc[0]
    assert row.kept == pytest.approx(6.4 / 8)
    assert row.kept_last == pytest.approx(0.2)
    assert row.ess_last == pytest.approx(0.15)
    assert row.max_share_last == pytest.approx(0.6)
    assert row.final_return == 40.0 and row.env_steps == 800
    assert (row.entropy_start, row.entropy_last, row.entropy_rose) == (4.0, 5.5, 1)
    report = build_report(store, aggregate=False)
    text = diagnostics_markdown(report)
    assert "| hopper | EPOpt | 1 | 0.80 | 0.20 | 0.15 | 0.60 | 4.0→5.5! | 40.0 | 800 |" in text
    assert (
        "epopt on hopper: the policy's entropy rose over training in 1 of 1 trial "
        "(4.0 → 5.5 on average): a failed optimisation" in " ".join(report.notes)
    )
    # a policy whose entropy fell gets no note
    curve.assign(entropy=[4.0, 3.0, 3.0, 3.0, 3.0, 3.0, 2.0, 1.0]).to_csv(path, index=False)
    assert not any("entropy rose" in n for n in build_report(store, aggregate=False).notes)


def test_report_restricted_to_tasks(store):
    from robench.report import ReportError

    r = build_report(store, tasks=["hopper"], aggregate=False)
    assert r.tasks == ["hopper"] and set(r.planned.task) == {"hopper"}
    with pytest.raises(ReportError, match="not in this suite; did you mean 'hopper'") as err:
        build_report(store, tasks=["hoppr"], aggregate=False)
    assert err.value.code == 2


def _stamp(store: Path, core_of) -> None:
    """Give each finished trial of ``store`` declared versions (core ``core_of(seed)``), a
    source hash and provenance, as run_trial writes them."""
    for info_path in (store / "syn").glob("*/trial.json"):
        if not (info_path.parent / "DONE").exists():
            continue
        info = json.loads(info_path.read_text())
        seed = info["spec"]["seed"]
        info["format"] = 1
        info["versions"] = {"core": core_of(seed), "method": 0, "task": 0}
        info["provenance"] = {
            "versions": {"robench": "0.1.0"},
            "git_commit": f"{seed:040d}",
            "source_hash": f"{seed:012d}",
            "date": f"2026-12-0{seed}T10:3{seed}:00+01:00",
        }
        info_path.write_text(json.dumps(info))


def test_provenance_says_which_code_computed_the_trials(store):
    """8 of the 10 planned trials are done (epopt seed 4 failed, db-uor k=1 seed 4 was never
    run: seed 2 has 5, seed 4 has 3); the dates are given in UTC."""
    from robench.report import trial_provenance
    from robench.report.render import provenance_text

    report = build_report(store, aggregate=False)
    # format-0 records without a source hash (the first stores) were mapped to core v0
    assert provenance_text(report) == "8 of 10 planned trials done, computed by core v0."
    for info_path in (store / "syn").glob("*/trial.json"):  # a hash nobody mapped: unknown
        info_path.write_text(info_path.read_text().replace('"spec"', '"code_version": "x", "spec"'))
    assert provenance_text(build_report(store, aggregate=False)) == (
        "8 of 10 planned trials done, computed by code whose versions were not recorded, source x."
    )
    _stamp(store, lambda seed: 3 if seed == 2 else 4)
    report = build_report(store, aggregate=False)
    prov = trial_provenance(report.planned)
    assert prov["core_versions"] == {"v3": 5, "v4": 3}
    assert prov["source_hashes"] == {"000000000002": 5, "000000000004": 3}
    assert provenance_text(report) == (
        "8 of 10 planned trials done, computed by 2 core versions: v3 (5 of 8), v4 (3 of 8), "
        "2 sources (robench 0.1.0), finished 2026-12-02 09:32 – 2026-12-04 09:34 UTC, at 2 "
        "git commits (e.g. 000000000000)."
    )
    assert "Provenance: 8 of 10 planned trials done" in render_markdown(report)


def test_cli_report_notes_trials_of_another_core_version(store):
    from robench.versions import CORE_VERSION

    _stamp(store, lambda seed: CORE_VERSION + 1)
    runner = CliRunner()
    other = runner.invoke(app, ["report", "--results", str(store)], env={"COLUMNS": "200"})
    assert other.exit_code == 0
    text = " ".join(other.output.split())
    assert (
        f"the trials ran under core v{CORE_VERSION + 1}; this checkout's core is v{CORE_VERSION}"
        in text
    )
    _stamp(store, lambda seed: CORE_VERSION)
    same = runner.invoke(app, ["report", "--results", str(store)], env={"COLUMNS": "200"})
    assert same.exit_code == 0 and "this checkout's core is" not in same.output
    assert f"computed by core v{CORE_VERSION}, 2 sources (robench 0.1.0)" in " ".join(
        same.output.split()
    )


def test_ess_by_k_figure_by_hand(store, tmp_path):
    """The synthetic UOR trials have ESS 1/(k+2) and 10 episodes per iteration; the rule's
    value for 3 equal-mass episodes at k = 1 is 27/35 (Σw² = 35/81)."""
    from robench.report.plots import plot_ess_by_k, rule_ess

    assert rule_ess(3, 1) == pytest.approx(27 / 35, rel=1e-12)
    for path in Path(store, "syn").glob("*/curve.csv"):  # the last quarter needs progress
        curve = pd.read_csv(path)
        curve.assign(progress=curve["iteration"] / len(curve)).to_csv(path, index=False)
    report = build_report(store, aggregate=False)
    points = plot_ess_by_k(report, tmp_path / "ess.png")
    assert list(points) == [("hopper", "db-uor")]  # dr-g and epopt have no k
    assert points[("hopper", "db-uor")] == [
        (0.0, pytest.approx(1 / 2), 10),
        (1.0, pytest.approx(1 / 3), 10),
        (21.0, pytest.approx(1 / 23), 10),
    ]
    assert (tmp_path / "ess.png").stat().st_size > 10_000
    one_k = {key: v for key, v in TRIALS.items() if key[1] in (None, 1.0)}
    single = build_report(make_store(tmp_path / "one", one_k), aggregate=False)
    assert plot_ess_by_k(single, tmp_path / "none.png") == {}
    assert not (tmp_path / "none.png").exists()


def test_a_per_task_statistic_of_one_seed_prints_no_interval():
    from types import SimpleNamespace

    from robench.report.render import NO_CI, _stats_rows

    stats = pd.DataFrame(
        [
            {
                "task": "hopper",
                "method": "dr-g",
                "metric": "E1",
                "statistic": "mean",
                "n": 1,
                "iqm": 900.0,
                "ci_low": 900.0,
                "ci_high": 900.0,
                "p_improve": np.nan,
            },
            {
                "task": "hopper",
                "method": "db-uor",
                "metric": "E1",
                "statistic": "mean",
                "n": 3,
                "iqm": 800.0,
                "ci_low": 700.0,
                "ci_high": 850.0,
                "p_improve": 0.25,
            },
        ]
    )
    report = SimpleNamespace(stats=stats, methods=["dr-g", "db-uor"], tasks=["hopper"])
    _, body = _stats_rows(report, "E1")
    assert body[0][1] == f"900 ({NO_CI})"
    assert body[1][1].startswith("800 [700, 850]")
